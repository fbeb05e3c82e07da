#pragma once
/// @file rt_run.hpp
/// `pamctl rt SCENARIO --hardware sim|udp|comedi`: the scenario's controller on a hardware backend in the
/// real-time loop (hw/rt_loop.hpp), with the output safety of `pamctl run` (study/output.hpp:
/// checked and locked target, staging folder, atomic swap). Writes DIR/{log.csv (streamed by
/// the loop's writer thread), metrics.json (as `pamctl run`), config.yaml, timing.json}. An
/// interrupted run keeps its result (the log up to the interrupt, timing.json "stop":
/// "interrupted"): on hardware that log is worth keeping.
///
/// The rig room (rig/) holds the jobs that read a scenario and drive hardware (this one and
/// the plant server's session, plant_server.hpp), above io/ and study/; hw/ below them keeps
/// the loop, the backends and the plant server's socket loop, none of which reads a scenario.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "pamctl/analysis/metrics.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/rig/backends.hpp"

namespace pamctl::rig {

struct RtRunOptions {
  std::string hardware = "sim";  ///< sim | udp | comedi (when built)
  bool lockstep = false;         ///< sim, udp: one period per cycle, free-running (no wall clock)
  int port = -1;                 ///< udp: the plant server's port (-1: hardware.udp.port)
  std::string host;              ///< udp: the plant server's address ("": hardware.udp.host)
  bool force = false;            ///< replace a previous pamctl result at the target
  bool mat = false;              ///< log.mat beside log.csv (after the loop; io/mat.hpp)
  hw::RtOptions loop;
  /// `--live`: a live scope with these options for the run (live/scope.hpp), built once the
  /// plant and controller are, told to on_live (its URL) before the loop starts, and finished
  /// with the loop's stop ("completed", "interrupted", ...) after it.
  std::optional<live::ScopeOptions> live;
  std::function<void(const std::string& url)> on_live;
};

struct RtRunOutcome {
  hw::RtResult rt;
  Metrics metrics;  ///< empty joints when the run stopped early or the window is not covered
  std::string controller;
  std::filesystem::path dir;
};

/// Runs and writes the result (see the file comment). Throws InputError for an unknown or
/// unbuilt backend or a refused target; Interrupted is not thrown (see RtResult::stop).
RtRunOutcome run_rt_scenario(const Scenario& s, const std::filesystem::path& dir, const RtRunOptions& opt);

}  // namespace pamctl::rig
