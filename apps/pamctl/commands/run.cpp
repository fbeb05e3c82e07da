/// @file run.cpp
/// `pamctl run [SCENARIO]`: one scenario's run (study/run.hpp), optionally paced and watched in a
/// live scope (--live, --pace: live/feed.hpp), with its summary on stdout.

#include "pamctl/study/run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/live/fdi_meta.hpp"
#include "pamctl/live/feed.hpp"

namespace pamctl::cli {

namespace {

struct RunArgs {
  std::string file, controller, warm_start, out;
  bool quiet = false;
  std::vector<std::string> fuzzy_snapshot_text;  ///< --fuzzy-snapshots T1,T2,…
  RunOptions options;
  LiveOptions live;
  double pace = -1.0;  ///< -1 = not given (1 with --live, else as fast as it goes)
};

/// The scenario the command line asks for: --controller and --warm-start applied.
Scenario run_scenario_of(const RunArgs& a) {
  Scenario s = a.controller.empty() ? scenario_from(a.file) : with_controller(scenario_from(a.file), a.controller);
  if (!a.warm_start.empty()) {  // as controller.warm_start, the folder taken from the working folder
    const std::string dir = std::filesystem::absolute(a.warm_start).lexically_normal().string();
    s = with_settings(s, {{"controller.warm_start", nlohmann::json(dir).dump()}}, "--warm-start " + a.warm_start);
  }
  return s;
}

/// --live: the scope the run feeds, its URL on stderr.
std::unique_ptr<live::Scope> open_scope(const Scenario& s, const LiveOptions& a) {
  const auto plant = make_plant(s);
  const auto ctrl = make_controller(s);
  live::ScopeMeta meta;
  meta.scenario = s.name;
  meta.controller = std::string(ctrl->name());
  meta.dof = plant->dof();
  meta.period = s.simulation.period;
  meta.signals = signal_names(*plant, *ctrl, s.simulation);
  meta.fdi = live::scope_fdi(s.simulation.fdi);  // the residual panel's thresholds
  // SimFeed publishes every sample: after the last, the page says "finishing: writing results".
  meta.samples = static_cast<std::uint64_t>(std::llround(s.simulation.duration / s.simulation.period)) + 1;
  warn_if_open(a.scope.bind);
  auto scope = std::make_unique<live::Scope>(std::move(meta), a.scope);
  std::fprintf(stderr, "live scope: %s\n", scope->url().c_str());
  return scope;
}

/// The run's summary on stdout (after the timing line): safe state, saturation, rules, Lyapunov, metrics.
void print_run_details(const RunOutcome& r, const std::filesystem::path& dir) {
  if (r.sim.safe_state)
    std::printf("SAFE STATE at t = %.4f s (actuators neutral, controller stopped): %s\n", r.sim.safe_state_time,
                r.sim.fault_reason.c_str());
  else if (!r.sim.fault_reason.empty())
    std::printf("fault detected (safe state disabled): %s\n", r.sim.fault_reason.c_str());
  if (const auto& f = r.sim.fdi; f.enabled) {
    if (!f.component.empty() && r.sim.fault_reason.find(f.detail) == std::string::npos)
      std::printf("fault diagnosis at t = %.4f s: %s\n", f.isolation_time, f.detail.c_str());
    else if (f.component.empty())
      std::printf(
          "fault diagnosis: no fault isolated%s (largest CUSUM statistic / threshold: encoder %.1f/%.1f, "
          "chambers %.1f/%.1f, torque %.1f/%.1f)\n",
          f.detected ? " (an alarm cleared within the isolation window)" : "", f.peak_encoder, f.threshold_encoder,
          f.peak_chamber, f.threshold_chamber, f.peak_torque, f.threshold_torque);
  }
  // "adaptation frozen" only for a law that adapts (PID, CTC and the fixed-table FSMC do not).
  const bool adapts = introspect(*r.final_controller).adapts().rfind("nothing", 0) != 0;
  if (adapts && (r.sim.saturated_samples > 0 || r.sim.frozen_samples > 0))
    std::printf("command saturated in %zu samples, adaptation frozen in %zu samples\n", r.sim.saturated_samples,
                r.sim.frozen_samples);
  else if (r.sim.saturated_samples > 0)
    std::printf("command saturated in %zu samples\n", r.sim.saturated_samples);
  if (const std::string rules = introspect(*r.final_controller).rule_breakdown(); !rules.empty())
    std::printf("fuzzy rules per joint: %zu = %s\n", introspect(*r.final_controller).rule_count(), rules.c_str());
  if (r.lyapunov.available) {
    std::printf("Lyapunov check (eq 38, theta* = final theta): V_j increases with |s_j| > %.3g on", r.lyapunov.s_bound);
    for (std::size_t j = 0; j < r.lyapunov.violation_fraction.size(); ++j)
      std::printf("%s %.2f %%", j ? "," : "", 100.0 * r.lyapunov.violation_fraction[j]);
    std::printf(" of samples\n");
  }
  std::printf("metrics over [%.3g, %.3g] s:\n", r.metrics.window_from, r.metrics.window_to);
  std::printf("  joint   RMSE[rad]   max|e|[rad]  IAE[rad s]   TV(u)      HFR     energy\n");
  for (std::size_t j = 0; j < r.metrics.joints.size(); ++j) {
    const auto& m = r.metrics.joints[j];
    std::printf("  %5zu  %10.3e  %11.3e  %10.3e  %9.3e  %6.4f  %9.3e\n", j + 1, m.rmse, m.max_abs_e, m.iae,
                m.total_variation, m.hf_ratio, m.energy);
  }
  std::printf("results in %s\n", dir.c_str());
}

/// The timing line: the wall time is the pace's when paced (say so, and what the computing took).
void print_run_timing(const Scenario& s, const RunOutcome& r, double pace, double wall) {
  if (pace > 0) {
    std::printf(
        "scenario %s, controller %s: %zu samples, %.3f s simulated in %.1f s wall, paced at %gx real time "
        "(computing took %.3f s: it could run at %.0fx), controller median %.0f ns/step\n",
        s.name.c_str(), r.controller.c_str(), r.sim.steps, s.simulation.duration, wall, pace, r.sim.wall_time_s,
        s.simulation.duration / r.sim.wall_time_s, r.sim.controller_median_ns);
  } else {
    std::printf(
        "scenario %s, controller %s: %zu samples, %.3f s simulated in %.3f s wall (%.0fx real time), "
        "controller median %.0f ns/step\n",
        s.name.c_str(), r.controller.c_str(), r.sim.steps, s.simulation.duration, r.sim.wall_time_s,
        s.simulation.duration / r.sim.wall_time_s, r.sim.controller_median_ns);
  }
}

int run(const RunArgs& a) {
  RunOptions opt = a.options;
  opt.fuzzy_snapshots = parse_snapshot_times(a.fuzzy_snapshot_text);
  check_live_options(a.live);
  const Scenario s = run_scenario_of(a);
  const std::filesystem::path dir = output_dir(a.out, std::filesystem::path("results") / s.name);
  if (!opt.fuzzy_snapshots.empty()) {
    const auto systems = introspect(*make_controller(s)).fuzzy_systems();
    if (systems.empty())
      throw InputError("--fuzzy-snapshots: controller '" + s.controller.type +
                       "' has no fuzzy systems to write (eafsmc, fsmc, sofsmc and asofsmc have)");
    if (std::string why; !fuzzy::exportable(systems, &why)) throw InputError("--fuzzy-snapshots: " + why);
  }
  // --live / --pace: a paced run feeding a live scope (live/feed.hpp).
  const double pace = a.pace >= 0 ? a.pace : (a.live.live ? 1.0 : 0.0);
  std::unique_ptr<live::Scope> scope;
  std::unique_ptr<live::SimFeed> feed;
  if (a.live.live) scope = open_scope(s, a.live);
  if (scope || pace > 0) {
    feed = std::make_unique<live::SimFeed>(scope.get(), pace, s.simulation.period);
    opt.live = feed.get();
  }
  RunOutcome r;
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    r = run_scenario(s, dir, opt);
  } catch (...) {
    if (scope) scope->finish("error");
    throw;
  }
  if (scope) scope->finish(r.sim.aborted ? "aborted" : r.sim.safe_state ? "safe state" : "ok");
  if (feed && pace > 0 && feed->latency().count() > 0)
    std::printf("paced at %gx: wake-up lateness p99 %.0f us, max %.0f us, %llu late samples\n", pace,
                feed->latency().quantile_us(0.99), feed->latency().max_us(),
                static_cast<unsigned long long>(feed->overruns()));
  if (r.sim.aborted) {
    std::fprintf(stderr, "pamctl: run '%s' ABORTED: %s\n", s.name.c_str(), r.sim.abort_reason.c_str());
    std::fprintf(stderr, "pamctl: partial log kept as %s (not a result)\n", (dir / "log.aborted.csv").c_str());
    return kExitAborted;
  }
  print_run_timing(s, r, pace, std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
  print_run_details(r, dir);
  return kExitOk;
}

}  // namespace

Command add_run(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand("run", "run one scenario (default: built-in paper-steps)");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("scenario", a->file, "scenario YAML file or built-in name (paper-steps)");
  add_output_options(*sub, "results/<scenario name>", a->out, a->options.force, a->quiet);
  add_off_flag(*sub, "--no-plots", a->options.plots, "skip figures");
  sub->add_flag("--svg", a->options.svg, "also write SVG figures");
  sub->add_flag("--mat", a->options.mat, "also write log.mat (MATLAB/Simulink structures with time, metrics, config)");
  sub->add_option("--fuzzy-snapshots", a->fuzzy_snapshot_text,
                  "also write the fuzzy systems (FLL, FIS) at these times [s], comma-separated, to fuzzy/at-<T>s/");
  add_live_options(*sub, a->live, "--port,--live-port");
  sub->add_option("--pace", a->pace,
                  "run simulated time at this factor of wall-clock time (1: real time; default 1 with --live, "
                  "otherwise as fast as it goes), in (0, 1000]")
      ->check(finite_in(0.0, 1000.0, true));
  sub->add_option("--warm-start", a->warm_start,
                  "EAFSMC: start from the fuzzy systems an earlier run wrote (its folder or fuzzy/ folder; "
                  "controller.warm_start)");
  sub->add_option("--controller", a->controller,
                  "run with this controller type instead of the scenario's (its "
                  "controllers.<type> entry or the plant's defaults)");
  return with_plugin_option({sub, [a] { return run(*a); }});
}

}  // namespace pamctl::cli
