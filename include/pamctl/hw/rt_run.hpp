#pragma once
/// @file rt_run.hpp
/// `pamctl rt SCENARIO --hardware sim|udp|comedi`: the scenario's controller on a hardware backend in the
/// real-time loop (rt_loop.hpp), with the output safety of `pamctl run` (study/output.hpp:
/// checked and locked target, staging folder, atomic swap). Writes DIR/{log.csv (streamed by
/// the loop's writer thread), metrics.json (as `pamctl run`), config.yaml, timing.json}. An
/// interrupted run keeps its result (the log up to the interrupt, timing.json "stop":
/// "interrupted"): on hardware that log is worth keeping.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "pamctl/analysis/metrics.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/live/scope.hpp"

namespace pamctl::hw {

struct RtRunOptions {
  std::string hardware = "sim";  ///< sim | udp | comedi (when built)
  bool lockstep = false;         ///< sim, udp: one period per cycle, free-running (no wall clock)
  int port = -1;                 ///< udp: the plant server's port (-1: hardware.udp.port)
  std::string host;              ///< udp: the plant server's address ("": hardware.udp.host)
  bool force = false;            ///< replace a previous pamctl result at the target
  bool mat = false;              ///< log.mat beside log.csv (after the loop; io/mat.hpp)
  RtOptions loop;
  /// `--live`: a live scope with these options for the run (live/scope.hpp), built once the
  /// plant and controller are, told to on_live (its URL) before the loop starts, and finished
  /// with the loop's stop ("completed", "interrupted", ...) after it.
  std::optional<live::ScopeOptions> live;
  std::function<void(const std::string& url)> on_live;
};

struct RtRunOutcome {
  RtResult rt;
  Metrics metrics;  ///< empty joints when the run stopped early or the window is not covered
  std::string controller;
  std::filesystem::path dir;
};

/// The backends `--hardware` accepts, and whether each is built.
[[nodiscard]] bool hardware_backend_known(const std::string& name) noexcept;
[[nodiscard]] bool hardware_backend_built(const std::string& name) noexcept;

/// Runs and writes the result (see the file comment). Throws InputError for an unknown or
/// unbuilt backend or a refused target; Interrupted is not thrown (see RtResult::stop).
RtRunOutcome run_rt_scenario(const Scenario& s, const std::filesystem::path& dir, const RtRunOptions& opt);

}  // namespace pamctl::hw
