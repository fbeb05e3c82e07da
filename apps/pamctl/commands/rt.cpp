/// @file rt.cpp
/// `pamctl rt [SCENARIO] --hardware sim|udp|comedi`: the scenario's controller in the real-time
/// loop against a hardware backend (rig/rt_run.hpp, docs/realtime.md), its timing on stdout.

#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/rig/rt_run.hpp"

namespace pamctl::cli {

namespace {

struct RtArgs {
  std::string file, out;
  double duration = 0.0;  ///< --duration; 0: the scenario's
  bool quiet = false;
  std::string overrun = hw::to_string(hw::RtOptions{}.overrun);  ///< --overrun, as spelled (the loop's default)
  LiveOptions live;
  rig::RtRunOptions options;
};

/// The loop's timing, what the scheduler granted, the link and the metrics.
void print_rt(const Scenario& s, const rig::RtRunOptions& opt, const std::string& overrun, const rig::RtRunOutcome& o) {
  const hw::RtTiming& t = o.rt.timing;
  std::printf("rt %s, controller %s, hardware %s%s: %zu cycles at %.0f Hz, %s\n", s.name.c_str(), o.controller.c_str(),
              opt.hardware.c_str(), opt.lockstep ? " (lockstep)" : "", t.cycles, 1.0 / s.simulation.period,
              hw::to_string(o.rt.stop));
  std::printf("wake-up latency [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n", t.latency.p50 * 1e6,
              t.latency.p99 * 1e6, t.latency.p999 * 1e6, t.latency.max * 1e6);
  std::printf(
      "compute [us]: p50 %.1f  p99 %.1f  max %.1f; overruns %zu (%s, %zu periods skipped), dropped log rows %zu\n",
      t.compute.p50 * 1e6, t.compute.p99 * 1e6, t.compute.max * 1e6, t.overruns, overrun.c_str(), t.skipped_periods,
      t.dropped_rows);
  // What was asked for: --lockstep asks for neither SCHED_FIFO nor mlockall, --priority 0 not for SCHED_FIFO.
  const bool fifo_asked = !opt.lockstep && opt.loop.priority > 0, mlock_asked = !opt.lockstep;
  std::printf("SCHED_FIFO %s, mlockall %s, CPU affinity %s\n",
              !fifo_asked ? "not requested" : (t.fifo_granted ? "granted" : "not granted"),
              !mlock_asked ? "not requested" : (t.mlock_granted ? "granted" : "not granted"),
              opt.loop.cpu < 0 ? "not requested" : (t.affinity_granted ? "granted" : "not granted"));
  if (o.rt.safe_state) std::printf("SAFE STATE at t = %.4f s: %s\n", o.rt.safe_state_time, o.rt.fault_reason.c_str());
  if (opt.hardware == "udp") {
    std::printf("link:");
    for (const auto& h : o.rt.hardware) std::printf(" %s %g", h.name.c_str(), h.value);
    std::printf("\n");
  }
  for (std::size_t j = 0; j < o.metrics.joints.size(); ++j)
    std::printf("joint %zu: RMSE %.4g rad, max|e| %.4g rad\n", j + 1, o.metrics.joints[j].rmse,
                o.metrics.joints[j].max_abs_e);
}

int rt(const RtArgs& a) {
  check_live_options(a.live);
  rig::RtRunOptions opt = a.options;
  if (opt.hardware != "udp" && (opt.port > 0 || !opt.host.empty()))
    throw InputError(std::string(opt.port > 0 ? "--port" : "--host") +
                     ": the plant server's address, only with --hardware udp (this is --hardware " + opt.hardware +
                     (a.live.live ? "; the live scope's port is --live-port)" : ")"));
  const Scenario s = with_duration(scenario_from(a.file), a.duration);
  const std::filesystem::path dir = output_dir(a.out, std::filesystem::path("results") / (s.name + "-rt"));
  opt.loop.overrun = a.overrun == "catch-up" ? hw::OverrunPolicy::CatchUp : hw::OverrunPolicy::Skip;
  if (a.live.live) {
    warn_if_open(a.live.scope.bind);
    opt.live = a.live.scope;
    opt.live->port_option = "--live-port";  // rt's scope port is --live-port (--port is the plant server's)
    opt.on_live = [](const std::string& url) { std::fprintf(stderr, "live scope: %s\n", url.c_str()); };
  }
  const rig::RtRunOutcome o = rig::run_rt_scenario(s, dir, opt);
  print_rt(s, opt, a.overrun, o);
  std::printf("results in %s (log.csv, metrics.json, config.yaml, timing.json)\n", dir.c_str());
  if (o.rt.stop == hw::RtStop::Interrupted) {
    std::fprintf(stderr, "pamctl: rt interrupted: safe command written, hardware deactivated, log closed\n");
    return kExitInterrupted;
  }
  if (o.rt.stop != hw::RtStop::Completed) {
    std::fprintf(stderr, "pamctl: rt stopped: %s (safe command written)\n", o.rt.stop_reason.c_str());
    return kExitAborted;
  }
  return kExitOk;
}

}  // namespace

Command add_rt(CLI::App& app) {
  auto a = std::make_shared<RtArgs>();
  auto& o = a->options;
  auto* sub = app.add_subcommand(
      "rt", "run a scenario's controller in the real-time loop against a hardware backend (docs/realtime.md)");
  sub->footer(
      exit_footer("the loop writes the safe command, deactivates the hardware and keeps the log so far (log.csv, "
                  "metrics.json, config.yaml, timing.json) as the result; a second Ctrl-C still waits for the safe "
                  "command, a third exits at once and keeps nothing."));
  sub->add_option("scenario", a->file, "scenario YAML file or built-in name (default paper-steps)");
  sub->add_option("--hardware", o.hardware, "hardware backend: sim, udp (a plant-server), comedi (a D/A card)")
      ->check(CLI::IsMember({"sim", "udp", "comedi"}));
  sub->add_option("--duration", a->duration, "override simulation.duration [s], in (0, 1e7]")
      ->check(finite_in(0.0, 1e7, true));
  sub->add_option("--priority", o.loop.priority, "SCHED_FIFO priority, 1-99; 0: normal scheduling (default 80)")
      ->check(CLI::Range(0, 99));
  sub->add_option("--cpu", o.loop.cpu, "pin the loop to this CPU (default: no affinity)")->check(CLI::Range(0, 1023));
  sub->add_option("--overrun", a->overrun, "overrun policy: skip (default) or catch-up")
      ->check(CLI::IsMember({"skip", "catch-up"}));
  sub->add_flag("--lockstep", o.lockstep,
                "sim, udp: one plant period per cycle, free-running (no wall clock): the offline simulation");
  sub->add_option("--port", o.port, "udp: the plant server's port (default hardware.udp.port, 47100)")
      ->check(CLI::Range(1, 65535));
  sub->add_option("--host", o.host, "udp: the plant server's IPv4 address (default hardware.udp.host, 127.0.0.1)");
  sub->add_flag("--mat", o.mat, "also write log.mat after the run (MATLAB/Simulink)");
  add_live_options(*sub, a->live, "--live-port");
  add_output_options(*sub, "results/<scenario name>-rt", a->out, o.force, a->quiet);
  return with_plugin_option({sub, [a] { return rt(*a); }});
}

}  // namespace pamctl::cli
