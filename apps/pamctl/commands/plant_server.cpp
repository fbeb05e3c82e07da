/// @file plant_server.cpp
/// `pamctl plant-server [SCENARIO]`: the scenario's plant served over UDP to `pamctl rt --hardware
/// udp` (rig/plant_server.hpp: software in the loop), the session's account on stderr (and --summary).

#include "pamctl/rig/plant_server.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::cli {

namespace {

struct ServerArgs {
  std::string file, summary;
  double duration = 0.0;  ///< --duration; 0: the scenario's
  bool force = false;     ///< --force: replace an existing --summary file
  hw::PlantServerOptions options;
};

/// --summary FILE: checked before the session, so a bad path costs no run; an existing file is
/// replaced only with --force (it is written next to it and renamed: complete or absent).
void check_summary_path(const std::string& path, bool force) {
  namespace fs = std::filesystem;
  if (path.empty()) return;
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec))
    throw InputError("--summary " + path + ": is a folder (give a file name, e.g. " + (p / "server.json").string() +
                     ")");
  if (fs::exists(p, ec) && !force)
    throw InputError("--summary " + path + ": the file exists (pass --force to replace it)");
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    throw InputError("--summary " + path + ": the folder " + parent.string() + " does not exist");
}

int plant_server(const ServerArgs& a) {
  check_summary_path(a.summary, a.force);
  const Scenario s = with_duration(scenario_from(a.file), a.duration);
  const hw::PlantServerOptions& o = a.options;
  rig::PlantServer server(s, o);
  std::fprintf(stderr, "pamctl plant-server: %s (%s) listening on %s:%d, %s, period %g s\n", s.name.c_str(),
               s.plant.type.c_str(), o.bind.c_str(), server.port(), o.lockstep ? "lockstep" : "wall clock",
               s.simulation.period);
  const hw::PlantServerReport r = server.serve();
  const std::string json = hw::plant_server_json(r);
  if (!a.summary.empty()) {  // complete or absent: written next to it, then renamed
    const std::filesystem::path tmp = a.summary + ".partial";
    write_text_file(tmp, json);
    std::filesystem::rename(tmp, a.summary);
  }
  std::fprintf(stderr,
               "pamctl plant-server: session ended (%s%s%s): %llu steps, %llu commands, %llu periods without one "
               "(longest run %llu)%s\n",
               r.end.c_str(), r.detail.empty() ? "" : ": ", r.detail.c_str(), static_cast<unsigned long long>(r.steps),
               static_cast<unsigned long long>(r.commands), static_cast<unsigned long long>(r.missed_periods),
               static_cast<unsigned long long>(r.max_missed_run), r.safe_state ? ", WATCHDOG SAFE STATE applied" : "");
  if (r.end == "bye") return kExitOk;
  if (r.end == "interrupted") return kExitInterrupted;
  return r.end == "no client" && !r.detail.empty() ? kExitInput : kExitAborted;
}

}  // namespace

Command add_plant_server(CLI::App& app) {
  auto a = std::make_shared<ServerArgs>();
  auto& o = a->options;
  auto* sub = app.add_subcommand(
      "plant-server", "serve a scenario's plant over UDP to `pamctl rt --hardware udp` (software in the loop)");
  sub->footer(exit_footer("the session ends (the client sees the server gone); --summary is still written."));
  sub->add_option("scenario", a->file, "scenario YAML file or built-in name (default paper-steps)");
  sub->add_option("--port", o.port, "UDP port (default hardware.udp.port, 47100; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  sub->add_option("--bind", o.bind, "address to listen on (default 127.0.0.1, loopback only)");
  sub->add_flag("--lockstep", o.lockstep, "step the plant once per command, no wall clock (pair with rt --lockstep)");
  sub->add_option("--idle-timeout", o.idle_timeout, "end the session after this long without a command [s] (default 2)")
      ->check(finite_in(0.0, 3600.0, true));
  sub->add_option("--duration", a->duration, "override simulation.duration [s] (as pamctl rt)")
      ->check(finite_in(0.0, 1e7, true));
  sub->add_option("--summary", a->summary,
                  "write the session's account (JSON) to this file (an existing file only with --force)");
  sub->add_flag("--force", a->force, "replace an existing --summary file");
  sub->add_option("--priority", o.priority,
                  "wall clock: SCHED_FIFO priority, 1-99; 0: normal scheduling (default 70, below the loop's)")
      ->check(CLI::Range(0, 99));
  return {sub, [a] { return plant_server(*a); }};
}

}  // namespace pamctl::cli
