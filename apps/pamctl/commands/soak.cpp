/// @file soak.cpp
/// `pamctl soak [SCENARIO]`: a long run (default an hour on the PAM rig) checking that adaptation
/// stays bounded and memory does not grow: peak RSS before and after, the adaptive signals' range
/// over the first and last tenth of the run.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/error.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::cli {

namespace {

struct SoakArgs {
  std::string file, out;
  double duration = 0.0;  ///< --duration; 0: the scenario's
  bool force = false, quiet = false;
};

/// Peak and current resident memory of this process [kB] (/proc/self/status; 0 if unknown).
std::pair<long, long> memory_kb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  long hwm = 0, rss = 0;
  if (!f) return {0, 0};
  char line[256];
  while (std::fgets(line, sizeof line, f)) {
    std::sscanf(line, "VmHWM: %ld", &hwm);
    std::sscanf(line, "VmRSS: %ld", &rss);
  }
  std::fclose(f);
  return {hwm, rss};
}

/// Boundedness of the adaptive parameters: every ctrl.* signal, max |.| over the first and the
/// last tenth of the run; the adapted state's summary; the metrics.
void print_adaptation(const RunOutcome& r) {
  const auto& log = r.sim.log;
  const std::size_t rows = log.rows(), tenth = std::max<std::size_t>(1, rows / 10);
  std::printf("adaptive signals, max |.| over the first / last tenth of the run:\n");
  for (std::size_t c = 0; c < log.cols(); ++c) {
    const std::string& name = log.names()[c];
    if (name.rfind("ctrl.", 0) != 0 || name.rfind("ctrl.drive.", 0) == 0) continue;
    double a = 0.0, b = 0.0;
    for (std::size_t k = 0; k < tenth; ++k) a = std::max(a, std::abs(log.at(k, c)));
    for (std::size_t k = rows - tenth; k < rows; ++k) b = std::max(b, std::abs(log.at(k, c)));
    std::printf("  %-12s %10.4g  %10.4g\n", name.c_str(), a, b);
  }
  if (const auto summary = introspect(*r.final_controller).adapted_state_summary(); !summary.values.empty()) {
    std::printf("%s:", summary.what.c_str());
    for (std::size_t i = 0; i < summary.values.size(); ++i)
      std::printf("%s %s = %.4g", i ? "," : "", summary.values[i].first.c_str(), summary.values[i].second);
    std::printf("\n");
  }
  for (std::size_t j = 0; j < r.metrics.joints.size(); ++j)
    std::printf("joint %zu: RMSE %.4g rad, max|e| %.4g rad over [%.3g, %.3g] s\n", j + 1, r.metrics.joints[j].rmse,
                r.metrics.joints[j].max_abs_e, r.metrics.window_from, r.metrics.window_to);
}

int soak(const SoakArgs& a) {
  Scenario s = scenario_from(a.file.empty() ? "scenarios/soak/eafsmc-rig-1h.yaml" : a.file);
  if (a.duration > 0) {
    const std::string v = number_text(a.duration);  // 0.2, not 0.20000000000000001
    if (!(a.duration > s.metrics.t_from))
      throw InputError("--duration " + v + ": must be longer than the scenario's metrics.from (" +
                       std::to_string(s.metrics.t_from) + " s, " + s.source + ")");
    s = with_settings(s, {{"simulation.duration", v}, {"metrics.to", v}}, "--duration " + v);
  }
  const std::filesystem::path dir = output_dir(a.out, std::filesystem::path("results") / s.name);
  const auto mem0 = memory_kb();
  Progress progress = Progress::for_stderr(a.quiet);
  RunOptions opt;
  opt.plots = false;
  opt.lyapunov = false;
  opt.force = a.force;
  opt.command = "soak";
  opt.progress = &progress;
  progress.begin("soak " + s.name, s.simulation.duration, "s simulated");
  const RunOutcome r = run_scenario(s, dir, opt);
  progress.end();
  const auto mem1 = memory_kb();
  std::printf("soak %s: %.0f s simulated in %.1f s wall (%.0fx real time), %zu samples, %zu log rows\n", s.name.c_str(),
              s.simulation.duration, r.sim.wall_time_s, s.simulation.duration / r.sim.wall_time_s, r.sim.steps,
              r.sim.log.rows());
  std::printf("memory: peak RSS %ld kB before the run, %ld kB after (current %ld kB)\n", mem0.first, mem1.first,
              mem1.second);
  if (r.sim.aborted) {
    std::fprintf(stderr, "pamctl: soak ABORTED: %s\n", r.sim.abort_reason.c_str());
    return kExitAborted;
  }
  if (r.sim.safe_state)
    std::printf("SAFE STATE at t = %.3f s: %s\n", r.sim.safe_state_time, r.sim.fault_reason.c_str());
  print_adaptation(r);
  std::printf("results in %s\n", dir.c_str());
  return kExitOk;
}

}  // namespace

Command add_soak(CLI::App& app) {
  auto a = std::make_shared<SoakArgs>();
  auto* sub =
      app.add_subcommand("soak", "long run (default scenarios/soak/eafsmc-rig-1h.yaml): bounded adaptation, memory");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("scenario", a->file, "scenario YAML file (default scenarios/soak/eafsmc-rig-1h.yaml)");
  sub->add_option("--duration", a->duration, "override simulation.duration [s], in (0, 1e7]")
      ->check(finite_in(0.0, 1e7, true));
  add_output_options(*sub, "results/<scenario name>", a->out, a->force, a->quiet);
  return {sub, [a] { return soak(*a); }};
}

}  // namespace pamctl::cli
