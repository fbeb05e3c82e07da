// pamctl — command-line tool. Subcommands: run, compare, reproduce, soak, select-k, controllers, rt,
// plant-server, identify (src/identify/report.cpp), tune (src/tune/), campaign (src/study/campaign*.cpp; built as
// pamctl-mpi with PAMCTL_MPI, the campaign's runs are handed out over MPI: campaign_mpi.cpp).
//
// Exit status (one table, applied to every subcommand and to command-line parse errors):
//   0 ok; 1 internal error; 2 bad input or usage (scenario, CSV, command-line value, refused
//   output folder); 3 a run diverged or aborted; 130 interrupted (SIGINT / SIGTERM).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>

#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/identify/identify.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/live/feed.hpp"
#include "pamctl/live/run_files.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/params.hpp"
#include "pamctl/rig/plant_server.hpp"
#include "pamctl/rig/rt_run.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/compare.hpp"
#include "pamctl/study/k_selection.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/reproduce.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/tune/tuning.hpp"
#include "pamctl/version.hpp"
#ifdef PAMCTL_MPI
#include "campaign_mpi.hpp"
#endif

using namespace pamctl;

namespace {

/// `pamctl controllers`: one line per registered type; `pamctl controllers TYPE`: every
/// parameter with its default on `plant`, unit, allowed values and help (control/registry.hpp).
int cmd_controllers(const std::string& type, const std::string& plant, bool markdown) {
  if (markdown) {  // the README's table (tests/test_readme.cpp checks that they agree)
    if (!type.empty()) throw InputError("controllers --markdown: lists every type; drop '" + type + "'");
    std::printf("| `controller.type` | what it is | plants |\n|---|---|---|\n");
    for (const auto& r : controller_registry())
      std::printf("| `%s` | %s | %s |\n", r.name.c_str(), r.summary.c_str(),
                  r.needs_two_link_model ? "two-link, pam-rig" : "every plant");
    return 0;
  }
  if (type.empty()) {
    std::size_t w = 0;
    for (const auto& r : controller_registry()) w = std::max(w, r.name.size());
    for (const auto& r : controller_registry())
      std::printf("%-*s  %s%s\n", static_cast<int>(w), r.name.c_str(), r.summary.c_str(),
                  r.needs_two_link_model ? " [two-link and pam-rig plants]" : "");
    std::printf("\n'pamctl controllers TYPE' lists a type's parameters (scenario keys under controller:).\n");
    return 0;
  }
  const ControllerType& row = controller_type(type);
  const auto rows = controller_parameters(type, plant);
  std::printf("%s: %s\nparameters under 'controller:' (type: %s), defaults for plant type %s", row.name.c_str(),
              row.summary.c_str(), row.name.c_str(), plant.c_str());
  std::printf(
      " (per-joint values are for two joints; an n-joint plant repeats joint 1's; one number instead of a list is "
      "every joint's value)\n\n");
  for (const auto& p : rows) {
    std::printf("%s = %s", p.key.c_str(), p.value.c_str());
    if (!p.unit.empty()) std::printf(" [%s]", p.unit.c_str());
    std::printf("\n    %s\n    %s: %s\n", p.help.c_str(), p.kind.c_str(), p.allowed.c_str());
  }
  return 0;
}

constexpr int kExitOk = 0, kExitInternal = 1, kExitInput = 2, kExitAborted = 3, kExitInterrupted = 130;
constexpr const char* kExitTable =
    "Exit status: 0 ok, 2 bad input or usage (the message names the file, key or option), 3 a run diverged "
    "or aborted, 130 interrupted (SIGINT/SIGTERM; what an interrupt keeps: each subcommand's --help), 1 internal "
    "error.\n";

/// A subcommand's footer: the exit table with what an interrupt (Ctrl-C, SIGTERM) keeps.
std::string exit_footer(const std::string& interrupt_keeps) {
  return "Exit status: 0 ok, 2 bad input or usage (the message names the file, key or option), 3 a run diverged "
         "or aborted, 1 internal error, 130 interrupted (SIGINT/SIGTERM): " +
         interrupt_keeps + "\n";
}
constexpr const char* kKeepsNothing =
    "nothing is written (the staging folder is removed; a second Ctrl-C exits at once and removes it too).";

/// First SIGINT/SIGTERM: ask the work to stop (it unwinds, removes its staging folder or keeps
/// a resumable result, exits 130). A second one: the signal-safe fast path (staging folders
/// removed or, for campaign and tune, kept as resumable results; lock files removed), then exit.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "counted in the signal handler");

extern "C" void on_signal(int) {
  const int n = g_signals.fetch_add(1) + 1;
  if (n == 2 && pamctl::hardware_guarded()) {
    constexpr char msg[] =
        "pamctl: stopping: the real-time loop writes the safe command and deactivates the hardware first; "
        "interrupt once more to exit at once without that\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    return;
  }
  if (pamctl::interrupt_requested()) {
    constexpr char msg[] = "pamctl: interrupted again, exiting now\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    pamctl::on_fatal_signal_cleanup();
    ::_exit(kExitInterrupted);
  }
  pamctl::request_interrupt();
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

/// A command-line number checked like a file value: finite, in range, named in the message.
CLI::Validator finite_in(double lo, double hi, bool lo_open) {
  return CLI::Validator(
      [lo, hi, lo_open](std::string& in) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(in, &used);
          if (used != in.size()) throw std::invalid_argument(in);
        } catch (const std::exception&) {
          return "expected a number (got '" + in + "')";
        }
        const std::string range =
            std::string(lo_open ? "(" : "[") + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]";
        if (!std::isfinite(v)) return "expected a finite number in " + range + " (got '" + in + "')";
        if ((lo_open ? v <= lo : v < lo) || v > hi) return "expected a number in " + range + " (got '" + in + "')";
        return "";
      },
      "NUMBER", "finite number");
}

Scenario scenario_from(const std::string& arg) {
  if (arg.empty()) return builtin_scenario("paper-steps");
  for (const auto& n : builtin_scenario_names())
    if (arg == n) return builtin_scenario(n);
  return load_scenario(arg);
}

struct Common {
  std::string out;
  bool force = false, quiet = false;
  bool mat = false;                     ///< --mat: log.mat beside log.csv
  std::vector<double> fuzzy_snapshots;  ///< --fuzzy-snapshots T1,T2,… (parsed from fuzzy_snapshot_text)
  std::vector<std::string> fuzzy_snapshot_text;
  std::string warm_start;  ///< --warm-start DIR (run): controller.warm_start
};

/// --live and its options (run, rt), --pace (run).
struct LiveArgs {
  bool live = false;
  std::vector<const CLI::Option*> scope_options;  ///< --port/--live-port, --bind, --live-rate: only with --live
  int port = 8080;
  std::string bind = "127.0.0.1";
  double rate = 60.0;
  double pace = -1.0;                  ///< run: -1 = not given (1 with --live, else as fast as it goes)
  std::string port_option = "--port";  ///< how this subcommand spells the scope's port (rt: --live-port)
  [[nodiscard]] live::ScopeOptions options() const {
    live::ScopeOptions o;
    o.bind = bind;
    o.port = port;
    o.rate_hz = rate;
    o.port_option = port_option;
    return o;
  }
};

void warn_if_open(const std::string& bind) {
  if (bind != "127.0.0.1" && bind != "localhost" && bind != "::1")
    std::fprintf(stderr,
                 "pamctl: warning: the live scope listens on %s, not only on this machine (127.0.0.1): anyone who "
                 "can reach it can watch the loop\n",
                 bind.c_str());
}

void add_live_options(CLI::App* sub, LiveArgs& a, const char* port_names) {
  sub->add_flag("--live", a.live,
                "serve a live scope of the loop in the browser (docs/live.md): prints its URL on stderr");
  a.scope_options.push_back(
      sub->add_option(port_names, a.port, "--live: the scope's TCP port (default 8080; 0: any free port)")
          ->check(CLI::Range(0, 65535)));
  a.scope_options.push_back(
      sub->add_option("--bind", a.bind, "--live: the address to listen on (default 127.0.0.1, this machine only)"));
  a.scope_options.push_back(
      sub->add_option("--live-rate", a.rate, "--live: rows per second sent to the browser (default 60), in [1, 10000]")
          ->check(finite_in(1.0, 10000.0, false)));
}

/// The scope's options without --live would be silently ignored: refused instead.
void check_live_options(const LiveArgs& a) {
  if (a.live) return;
  for (const auto* o : a.scope_options)
    if (o->count() > 0)
      throw InputError(o->get_name() +
                       ": an option of the live scope, which runs only with --live (add --live, or "
                       "drop " +
                       o->get_name() + ")");
}

/// --fuzzy-snapshots T1,T2,…: numbers, no empty items (the range is checked against the scenario).
std::vector<double> parse_snapshot_times(const std::vector<std::string>& given) {
  std::vector<double> out;
  std::vector<std::string> items;
  std::string all;
  for (const auto& g : given) {
    all += (all.empty() ? "" : ",") + g;
    for (std::size_t from = 0;;) {
      const std::size_t comma = g.find(',', from);
      items.push_back(g.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
  }
  for (const auto& i : items) {
    if (i.empty()) throw InputError("--fuzzy-snapshots '" + all + "': an empty item (write e.g. 5,10)");
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(i, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != i.size() || !std::isfinite(v))
      throw InputError("--fuzzy-snapshots: expected times in seconds, e.g. 5,10 (got '" + i + "')");
    out.push_back(v);
  }
  return out;
}

int cmd_run(const std::string& file, const std::string& controller, const Common& c, bool plots, bool svg,
            const LiveArgs& live_args) {
  check_live_options(live_args);
  Scenario s = controller.empty() ? scenario_from(file) : with_controller(scenario_from(file), controller);
  if (!c.warm_start.empty()) {  // as controller.warm_start, the folder taken from the working folder
    const std::string dir = std::filesystem::absolute(c.warm_start).lexically_normal().string();
    s = with_settings(s, {{"controller.warm_start", nlohmann::json(dir).dump()}}, "--warm-start " + c.warm_start);
  }
  const std::filesystem::path dir =
      c.out.empty() ? std::filesystem::path("results") / s.name : std::filesystem::path(c.out);
  RunOptions opt;
  opt.plots = plots;
  opt.svg = svg;
  opt.mat = c.mat;
  opt.force = c.force;
  opt.fuzzy_snapshots = c.fuzzy_snapshots;
  if (!c.fuzzy_snapshots.empty()) {
    const auto systems = make_controller(s)->fuzzy_systems();
    if (systems.empty())
      throw InputError("--fuzzy-snapshots: controller '" + s.controller.type +
                       "' has no fuzzy systems to write (eafsmc, fsmc, sofsmc and asofsmc have)");
    if (std::string why; !fuzzy::exportable(systems, &why)) throw InputError("--fuzzy-snapshots: " + why);
  }
  // --live / --pace: a paced run feeding a live scope (live/feed.hpp).
  const double pace = live_args.pace >= 0 ? live_args.pace : (live_args.live ? 1.0 : 0.0);
  std::unique_ptr<live::Scope> scope;
  std::unique_ptr<live::SimFeed> feed;
  if (live_args.live) {
    const auto plant = make_plant(s);
    const auto ctrl = make_controller(s);
    live::ScopeMeta meta;
    meta.scenario = s.name;
    meta.controller = std::string(ctrl->name());
    meta.dof = plant->dof();
    meta.period = s.simulation.period;
    meta.signals = signal_names(*plant, *ctrl, s.simulation);
    // SimFeed publishes every sample: after the last, the page says "finishing: writing results".
    meta.samples = static_cast<std::uint64_t>(std::llround(s.simulation.duration / s.simulation.period)) + 1;
    warn_if_open(live_args.bind);
    scope = std::make_unique<live::Scope>(std::move(meta), live_args.options());
    std::fprintf(stderr, "live scope: %s\n", scope->url().c_str());
  }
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
  if (pace > 0) {  // the wall time is the pace's: say so, and what the computing took
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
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
  if (r.sim.safe_state)
    std::printf("SAFE STATE at t = %.4f s (actuators neutral, controller stopped): %s\n", r.sim.safe_state_time,
                r.sim.fault_reason.c_str());
  else if (!r.sim.fault_reason.empty())
    std::printf("fault detected (safe state disabled): %s\n", r.sim.fault_reason.c_str());
  // "adaptation frozen" only for a law that adapts (PID, CTC and the fixed-table FSMC do not).
  const bool adapts = r.final_controller->adapts().rfind("nothing", 0) != 0;
  if (adapts && (r.sim.saturated_samples > 0 || r.sim.frozen_samples > 0))
    std::printf("command saturated in %zu samples, adaptation frozen in %zu samples\n", r.sim.saturated_samples,
                r.sim.frozen_samples);
  else if (r.sim.saturated_samples > 0)
    std::printf("command saturated in %zu samples\n", r.sim.saturated_samples);
  if (const std::string rules = r.final_controller->rule_breakdown(); !rules.empty())
    std::printf("fuzzy rules per joint: %zu = %s\n", r.final_controller->rule_count(), rules.c_str());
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
  return 0;
}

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

int cmd_soak(const std::string& file, double duration, const Common& c) {
  Scenario s = scenario_from(file.empty() ? "scenarios/soak/eafsmc-rig-1h.yaml" : file);
  if (duration > 0) {
    const std::string v = number_text(duration);  // 0.2, not 0.20000000000000001
    if (!(duration > s.metrics.t_from))
      throw InputError("--duration " + v + ": must be longer than the scenario's metrics.from (" +
                       std::to_string(s.metrics.t_from) + " s, " + s.source + ")");
    s = with_settings(s, {{"simulation.duration", v}, {"metrics.to", v}}, "--duration " + v);
  }
  const std::filesystem::path dir =
      c.out.empty() ? std::filesystem::path("results") / s.name : std::filesystem::path(c.out);
  const auto mem0 = memory_kb();
  Progress progress = Progress::for_stderr(c.quiet);
  RunOptions opt;
  opt.plots = false;
  opt.lyapunov = false;
  opt.force = c.force;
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
  // Boundedness of the adaptive parameters: every ctrl.* signal, max |.| over the first and the
  // last tenth of the run.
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
  if (const auto summary = r.final_controller->adapted_state_summary(); !summary.values.empty()) {
    std::printf("%s:", summary.what.c_str());
    for (std::size_t i = 0; i < summary.values.size(); ++i)
      std::printf("%s %s = %.4g", i ? "," : "", summary.values[i].first.c_str(), summary.values[i].second);
    std::printf("\n");
  }
  for (std::size_t j = 0; j < r.metrics.joints.size(); ++j)
    std::printf("joint %zu: RMSE %.4g rad, max|e| %.4g rad over [%.3g, %.3g] s\n", j + 1, r.metrics.joints[j].rmse,
                r.metrics.joints[j].max_abs_e, r.metrics.window_from, r.metrics.window_to);
  std::printf("results in %s\n", dir.c_str());
  return 0;
}

struct RtArgs {
  std::string hardware = "sim", overrun = "skip", host;
  double duration = 0.0;
  int priority = 80, cpu = -1, port = -1;
  bool lockstep = false;
};

// --duration: simulation.duration (and metrics.to when it covers the metrics window).
Scenario with_duration(Scenario s, double duration) {
  if (!(duration > 0)) return s;
  const std::string v = number_text(duration);  // 0.2, not 0.20000000000000001
  return duration > s.metrics.t_from
             ? with_settings(s, {{"simulation.duration", v}, {"metrics.to", v}}, "--duration " + v)
             : with_settings(s, {{"simulation.duration", v}}, "--duration " + v);
}

/// `pamctl scope RUN|log.csv`: the scope's page over a finished log, served until Ctrl-C.
int cmd_scope(const std::string& path, const LiveArgs& a) {
  std::filesystem::path csv = path;
  if (std::filesystem::is_directory(csv)) {
    if (!std::filesystem::exists(csv / "log.csv") && !std::filesystem::exists(csv / "log.aborted.csv"))
      throw InputError(path + ": a folder without log.csv or log.aborted.csv (give a pamctl run's folder or a log)");
    csv = std::filesystem::exists(csv / "log.csv") ? csv / "log.csv" : csv / "log.aborted.csv";
  }
  // The header and the safe-state reason from config.yaml and metrics.json beside the log (bounded
  // reads; a missing or malformed file leaves its fields unknown), else the folder's name.
  live::ScopeMeta meta = live::read_run_meta(csv, {});
  if (meta.scenario.empty()) meta.scenario = std::filesystem::absolute(csv).parent_path().filename().string();
  warn_if_open(a.bind);
  const live::Scope scope(csv, meta, a.options());
  std::fprintf(stderr, "scope of %s: %s (Ctrl-C stops)\n", csv.c_str(), scope.url().c_str());
  while (!interrupt_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fprintf(stderr, "\npamctl: scope interrupted (it wrote nothing)\n");
  return kExitInterrupted;  // like every subcommand stopped by SIGINT / SIGTERM
}

int cmd_rt(const std::string& file, const RtArgs& a, const Common& c, const LiveArgs& live_args) {
  check_live_options(live_args);
  if (a.hardware != "udp" && (a.port > 0 || !a.host.empty()))
    throw InputError(std::string(a.port > 0 ? "--port" : "--host") +
                     ": the plant server's address, only with --hardware udp (this is --hardware " + a.hardware +
                     (live_args.live ? "; the live scope's port is --live-port)" : ")"));
  const Scenario s = with_duration(scenario_from(file), a.duration);
  const std::filesystem::path dir =
      c.out.empty() ? std::filesystem::path("results") / (s.name + "-rt") : std::filesystem::path(c.out);
  rig::RtRunOptions opt;
  opt.hardware = a.hardware;
  opt.lockstep = a.lockstep;
  opt.port = a.port;
  opt.host = a.host;
  opt.force = c.force;
  opt.mat = c.mat;
  opt.loop.priority = a.priority;
  opt.loop.cpu = a.cpu;
  opt.loop.overrun = a.overrun == "catch-up" ? hw::OverrunPolicy::CatchUp : hw::OverrunPolicy::Skip;
  if (live_args.live) {
    warn_if_open(live_args.bind);
    LiveArgs spelled = live_args;  // rt's scope port is --live-port (--port is the plant server's)
    spelled.port_option = "--live-port";
    opt.live = spelled.options();
    opt.on_live = [](const std::string& url) { std::fprintf(stderr, "live scope: %s\n", url.c_str()); };
  }
  const rig::RtRunOutcome o = rig::run_rt_scenario(s, dir, opt);
  const hw::RtTiming& t = o.rt.timing;
  std::printf("rt %s, controller %s, hardware %s%s: %zu cycles at %.0f Hz, %s\n", s.name.c_str(), o.controller.c_str(),
              a.hardware.c_str(), a.lockstep ? " (lockstep)" : "", t.cycles, 1.0 / s.simulation.period,
              hw::to_string(o.rt.stop));
  std::printf("wake-up latency [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n", t.latency.p50 * 1e6,
              t.latency.p99 * 1e6, t.latency.p999 * 1e6, t.latency.max * 1e6);
  std::printf(
      "compute [us]: p50 %.1f  p99 %.1f  max %.1f; overruns %zu (%s, %zu periods skipped), dropped log rows %zu\n",
      t.compute.p50 * 1e6, t.compute.p99 * 1e6, t.compute.max * 1e6, t.overruns, a.overrun.c_str(), t.skipped_periods,
      t.dropped_rows);
  // What was asked for: --lockstep asks for neither SCHED_FIFO nor mlockall, --priority 0 not for SCHED_FIFO.
  const bool fifo_asked = !a.lockstep && a.priority > 0, mlock_asked = !a.lockstep;
  std::printf("SCHED_FIFO %s, mlockall %s, CPU affinity %s\n",
              !fifo_asked ? "not requested" : (t.fifo_granted ? "granted" : "not granted"),
              !mlock_asked ? "not requested" : (t.mlock_granted ? "granted" : "not granted"),
              a.cpu < 0 ? "not requested" : (t.affinity_granted ? "granted" : "not granted"));
  if (o.rt.safe_state) std::printf("SAFE STATE at t = %.4f s: %s\n", o.rt.safe_state_time, o.rt.fault_reason.c_str());
  if (a.hardware == "udp") {
    std::printf("link:");
    for (const auto& h : o.rt.hardware) std::printf(" %s %g", h.name.c_str(), h.value);
    std::printf("\n");
  }
  for (std::size_t j = 0; j < o.metrics.joints.size(); ++j)
    std::printf("joint %zu: RMSE %.4g rad, max|e| %.4g rad\n", j + 1, o.metrics.joints[j].rmse,
                o.metrics.joints[j].max_abs_e);
  std::printf("results in %s (log.csv, metrics.json, config.yaml, timing.json)\n", dir.c_str());
  if (o.rt.stop == hw::RtStop::Interrupted) {
    std::fprintf(stderr, "pamctl: rt interrupted: safe command written, hardware deactivated, log closed\n");
    return kExitInterrupted;
  }
  if (o.rt.stop != hw::RtStop::Completed) {
    std::fprintf(stderr, "pamctl: rt stopped: %s (safe command written)\n", o.rt.stop_reason.c_str());
    return kExitAborted;
  }
  return 0;
}

struct ServerArgs {
  std::string bind = "127.0.0.1", summary;
  int port = -1, priority = 70;  // below the loop's 80 (docs/realtime.md: why)
  bool lockstep = false, force = false;
  double idle_timeout = 2.0, duration = 0.0;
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

int cmd_plant_server(const std::string& file, const ServerArgs& a) {
  check_summary_path(a.summary, a.force);
  const Scenario s = with_duration(scenario_from(file), a.duration);
  hw::PlantServerOptions o;
  o.bind = a.bind;
  o.port = a.port;
  o.lockstep = a.lockstep;
  o.idle_timeout = a.idle_timeout;
  o.priority = a.priority;
  rig::PlantServer server(s, o);
  std::fprintf(stderr, "pamctl plant-server: %s (%s) listening on %s:%d, %s, period %g s\n", s.name.c_str(),
               s.plant.type.c_str(), a.bind.c_str(), server.port(), a.lockstep ? "lockstep" : "wall clock",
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

int cmd_select_k(const std::string& file, const std::vector<double>& k0) {
  Scenario s = scenario_from(file);
  const KSelection ks = select_k(s, k0);
  std::printf("K-selection (the paper's procedure, eq 12): run with K = [");
  for (std::size_t i = 0; i < ks.k_trial.size(); ++i) std::printf("%s%g", i ? ", " : "", ks.k_trial[i]);
  std::printf("], record df = (M^ - M) qr_ddot + (C1^ - C1) qr_dot along the run\n");
  for (std::size_t i = 0; i < ks.max_abs_df.size(); ++i)
    std::printf("  joint %zu: max |df| = %.4f at t = %.3f s  ->  suggested K%zu = %.0f\n", i + 1, ks.max_abs_df[i],
                ks.t_at_max[i], i + 1, ks.suggested[i]);
  return 0;
}

int cmd_compare(const std::string& file, const std::string& list, const Common& c, bool plots, bool svg) {
  const auto controllers = parse_controller_list(list);
  const Scenario s = scenario_from(file);
  const std::filesystem::path dir =
      c.out.empty() ? std::filesystem::path("results") / (s.name + "-compare") : std::filesystem::path(c.out);
  Progress progress = Progress::for_stderr(c.quiet);
  RunOptions opt;
  opt.plots = plots;
  opt.svg = svg;
  opt.mat = c.mat;
  opt.force = c.force;
  opt.progress = &progress;
  opt.fuzzy_snapshots = c.fuzzy_snapshots;
  const CompareResult r = run_compare(s, controllers, dir, opt);
  std::printf("%s", r.table_markdown.c_str());
  std::printf("results in %s (comparison.md, comparison.csv, one folder per controller%s)\n", dir.c_str(),
              plots ? ", plots/" : "");
  if (r.any_aborted()) {
    std::fprintf(stderr, "pamctl: at least one controller ABORTED (see the table); its folder holds no result\n");
    return kExitAborted;
  }
  return 0;
}

int cmd_reproduce(const Common& c, bool figures, bool paper, bool noise, bool campaign) {
  const std::filesystem::path dir =
      c.out.empty() ? std::filesystem::path("results/reproduce") : std::filesystem::path(c.out);
  Progress progress = Progress::for_stderr(c.quiet);
  ReproduceOptions opt;
  opt.figures = figures;
  opt.force = c.force;
  opt.paper = paper;
  opt.noise_robustness = noise;
  if (!campaign) opt.campaign_samples = 0;
  opt.progress = &progress;
  const auto wall0 = std::chrono::steady_clock::now();
  const ReproduceResult r = reproduce(dir, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (paper) {
    std::printf("Table 2 (paper-steps), measured:\n%s\n", table2_markdown(r.steps).c_str());
    std::printf("Claims:\n");
    for (const auto* list : {&r.claims, &r.rig_claims})
      for (const auto& c : *list)
        std::printf("  [%s] %s\n      %s\n      verdict: %s (window: %s)\n", c.mark.c_str(), c.claim.c_str(),
                    c.evidence.c_str(), c.verdict.c_str(), c.window.c_str());
  }
  if (r.noise)
    std::printf("%snoise robustness: %.3f s (%zu runs on %u threads; noise_robustness.csv)\n", paper ? "\n" : "",
                r.noise->wall_s, r.noise->runs.size(), r.noise->threads);
  if (r.campaign_runs)
    std::printf("robustness campaign: %.3f s (%zu runs; robustness_campaign.csv, robustness_campaign.md)\n",
                r.campaign_s, r.campaign_runs);
  if (paper)
    std::printf("\nreproduction: %.3f s without figures (simulations, metrics, data), %.3f s figures, %.3f s total\n",
                r.compute_s, r.figures_s, wall);
  else
    std::printf("%.3f s figures, %.3f s total\n", r.figures_s, wall);
  std::printf("report: %s and %s (%zu files)\n", (dir / "report.md").c_str(), (dir / "report.html").c_str(),
              r.files.size());
  return 0;
}

struct CampaignArgs {
  std::string file, shard;
  std::vector<std::string> merge;
  unsigned threads = 0;
  bool resume = false, no_worst = false;
};

CampaignOptions campaign_options(const CampaignArgs& a, const Common& c, bool plots, const std::string& name) {
  CampaignOptions o;
  o.out = c.out.empty() ? std::filesystem::path("results") / name : std::filesystem::path(c.out);
  o.force = c.force;
  o.resume = a.resume;
  o.plots = plots;
  o.worst_runs = !a.no_worst;
  o.mat = c.mat;
  if (!a.shard.empty()) {
    const auto slash = a.shard.find('/');
    const auto whole = [](const std::string& t) {
      return !t.empty() && t.size() < 10 &&
             std::all_of(t.begin(), t.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
    };
    const std::string i = a.shard.substr(0, slash), n = slash == std::string::npos ? "" : a.shard.substr(slash + 1);
    if (slash == std::string::npos || !whole(i) || !whole(n) || std::stoul(n) == 0 || std::stoul(i) >= std::stoul(n))
      throw InputError("--shard: I/N with whole numbers 0 <= I < N, e.g. 0/4 (got '" + a.shard + "')");
    o.shard = std::stoul(i);
    o.shards = std::stoul(n);
  }
  return o;
}

int campaign_outcome(const CampaignReport& r, const CampaignOptions& o, const std::string& again) {
  if (!r.complete) {
    std::fprintf(stderr,
                 "\npamctl: interrupted: %zu of %zu runs done and kept in %s; continue with\n  %s -o %s --resume\n",
                 r.done, r.total, o.out.c_str(), again.c_str(), o.out.c_str());
    return kExitInterrupted;
  }
  if (r.skipped == r.total && r.done == r.total && r.total > 0 && o.resume)
    std::printf("campaign already complete in %s: nothing to run\n", o.out.c_str());
  else
    std::printf(
        "campaign: %zu runs (%zu failed in all: aborted, safe state or refused; kept in runs.csv)%s in %.1f s\n"
        "results in %s (runs.csv%s)\n",
        r.done - r.skipped, r.failed, r.skipped ? (", " + std::to_string(r.skipped) + " done before").c_str() : "",
        r.wall_s, o.out.c_str(), o.shards > 1 ? "; join the shards with pamctl campaign merge" : ", summary.md");
  // summary.md's result table, on stdout (-q silences the progress lines on stderr, not the result)
  if (!r.table.empty()) std::printf("\n%s", r.table.c_str());
  return kExitOk;
}

struct TuneArgs {
  std::string file;
  unsigned threads = 0;
  bool resume = false, list = false;
};

int cmd_tune(const TuneArgs& a, const Common& c, bool plots) {
  if (a.list) {
    for (const auto& [name, what] : tune::algorithms()) std::printf("%-18s %s\n", name.c_str(), what.c_str());
    return kExitOk;
  }
  if (a.file.empty()) throw InputError("tune: name the tuning file (scenarios/tuning/*.yaml)");
  const tune::Tuning t = tune::load_tuning(a.file);
  Progress progress = Progress::for_stderr(c.quiet);
  tune::TuneOptions o;
  o.out = c.out.empty() ? std::filesystem::path("results") / t.name : std::filesystem::path(c.out);
  o.force = c.force;
  o.resume = a.resume;
  o.plots = plots;
  o.threads = a.threads;
  o.progress = &progress;
  const tune::TuneReport r = tune::run_tuning(t, o);
  if (!r.complete) {
    std::fprintf(stderr,
                 "\npamctl: interrupted: %zu evaluations kept in %s; continue with\n  pamctl tune %s -o %s --resume\n",
                 r.evaluations, o.out.c_str(), a.file.c_str(), o.out.c_str());
    return kExitInterrupted;
  }
  if (r.evaluations == 0 && a.resume) {
    std::printf("tuning already complete in %s: nothing to run\n", o.out.c_str());
    return kExitOk;
  }
  if (!r.found) {
    std::fprintf(stderr,
                 "pamctl: tune: none of the %zu evaluations met every constraint (%s); history.csv and summary.md "
                 "in %s say which\n",
                 r.evaluations, r.stop_reason.c_str(), o.out.c_str());
    return kExitAborted;
  }
  std::printf("%s\n", r.tables.c_str());
  std::printf(
      "tune: %zu evaluations (%zu replayed from the journal), %s, in %.1f s; best objective %.6g\n"
      "results in %s (tuned.yaml, summary.md, history.csv)\n",
      r.evaluations, r.replayed, r.stop_reason.c_str(), r.wall_s, r.best, o.out.c_str());
  return kExitOk;
}

int cmd_campaign(const CampaignArgs& a, const Common& c, bool plots) {
  Progress progress = Progress::for_stderr(c.quiet);
  if (!a.merge.empty()) {
    std::vector<std::filesystem::path> dirs(a.merge.begin(), a.merge.end());
    CampaignOptions o = campaign_options(a, c, plots, "campaign-merged");
    if (c.out.empty()) throw InputError("campaign merge: give the merged result's folder with -o");
    const CampaignReport r = merge_campaign(dirs, o);
    return campaign_outcome(r, o, "pamctl campaign merge");
  }
#ifdef PAMCTL_MPI
  if (mpi::rank() > 0) return mpi::worker_main();
  mpi::WorkerPool pool;  // every worker rank is released, whatever happens here
#endif
  if (a.file.empty()) throw InputError("campaign: name the campaign file (scenarios/campaigns/*.yaml)");
  const Campaign camp = load_campaign(a.file);
  CampaignOptions o = campaign_options(a, c, plots, camp.name);
  o.progress = &progress;
  std::string again = "pamctl campaign " + a.file + (a.shard.empty() ? "" : " --shard " + a.shard);
#ifdef PAMCTL_MPI
  pool.share(camp);
  again = "mpirun ... pamctl-mpi campaign " + a.file;
  const CampaignReport r = run_campaign(camp, o, pool.executor(a.threads ? a.threads : 1));
#else
  const CampaignReport r = run_campaign(camp, o, thread_executor(a.threads));
#endif
  return campaign_outcome(r, o, again);
}

}  // namespace

int main(int argc, char** argv) {
#ifdef PAMCTL_MPI
  const mpi::Session mpi_session(&argc, &argv);
#endif
  install_signal_handlers();
  CLI::App app{"pamctl: sliding-mode and adaptive fuzzy control of pneumatic-muscle manipulators"};
  app.require_subcommand(1);
  app.footer(kExitTable);
  app.set_version_flag(
      "--version",
      [] {
        std::string b = build_info();
        return b.substr(0, b.find_last_not_of('\n') + 1);
      },
      "print the version and the build's facts");
  std::string file;
  Common common;
  bool no_plots = false, svg = false;
  auto output_options = [&](CLI::App* sub, const std::string& default_dir) {
    sub->add_option("-o,--output", common.out, "output folder (default " + default_dir + ")");
    sub->add_flag("--force", common.force,
                  "replace a previous pamctl result in the output folder (never other files, '.', '/', the home "
                  "folder or a parent of the working folder)");
    sub->add_flag("-q,--quiet", common.quiet, "no progress lines");
  };
  auto* run = app.add_subcommand("run", "run one scenario (default: built-in paper-steps)");
  run->footer(exit_footer(kKeepsNothing));
  run->add_option("scenario", file, "scenario YAML file or built-in name (paper-steps)");
  output_options(run, "results/<scenario name>");
  run->add_flag("--no-plots", no_plots, "skip figures");
  run->add_flag("--svg", svg, "also write SVG figures");
  run->add_flag("--mat", common.mat, "also write log.mat (MATLAB/Simulink structures with time, metrics, config)");
  run->add_option("--fuzzy-snapshots", common.fuzzy_snapshot_text,
                  "also write the fuzzy systems (FLL, FIS) at these times [s], comma-separated, to fuzzy/at-<T>s/");
  LiveArgs live_args;
  add_live_options(run, live_args, "--port,--live-port");
  run->add_option("--pace", live_args.pace,
                  "run simulated time at this factor of wall-clock time (1: real time; default 1 with --live, "
                  "otherwise as fast as it goes), in (0, 1000]")
      ->check(finite_in(0.0, 1000.0, true));
  run->add_option("--warm-start", common.warm_start,
                  "EAFSMC: start from the fuzzy systems an earlier run wrote (its folder or fuzzy/ folder; "
                  "controller.warm_start)");
  std::string controller;
  run->add_option("--controller", controller,
                  "run with this controller type instead of the scenario's (its "
                  "controllers.<type> entry or the plant's defaults)");

  std::vector<double> k0{20.0, 10.0};
  auto* sk = app.add_subcommand("select-k", "the paper's K-selection procedure: max |df| along a run, suggested K");
  sk->footer(exit_footer(kKeepsNothing));
  sk->add_option("scenario", file, "scenario YAML file or built-in name (default paper-steps)");
  sk->add_option("--k-trial", k0, "trial switching gains K for the recording run (default 20 10)")
      ->check(finite_in(0.0, 1e6, true));

  std::string list = "smc,eafsmc";
  auto* cmp = app.add_subcommand("compare", "one scenario, several controllers: one table of every metric, overlays");
  cmp->footer(exit_footer(kKeepsNothing));
  cmp->add_option("scenario", file, "scenario YAML file or built-in name (default paper-steps)");
  cmp->add_option("--controllers", list, "comma-separated controller types (default smc,eafsmc)");
  output_options(cmp, "results/<scenario>-compare");
  cmp->add_flag("--no-plots", no_plots, "skip figures");
  cmp->add_flag("--svg", svg, "also write SVG figures");
  cmp->add_flag("--mat", common.mat, "also write each run's log.mat (MATLAB/Simulink)");
  cmp->add_option("--fuzzy-snapshots", common.fuzzy_snapshot_text,
                  "also write each fuzzy controller's systems at these times [s] to <controller>/fuzzy/at-<T>s/");

  double soak_duration = 0.0;
  auto* soak =
      app.add_subcommand("soak", "long run (default scenarios/soak/eafsmc-rig-1h.yaml): bounded adaptation, memory");
  soak->footer(exit_footer(kKeepsNothing));
  soak->add_option("scenario", file, "scenario YAML file (default scenarios/soak/eafsmc-rig-1h.yaml)");
  soak->add_option("--duration", soak_duration, "override simulation.duration [s], in (0, 1e7]")
      ->check(finite_in(0.0, 1e7, true));
  output_options(soak, "results/<scenario name>");

  std::string ctrl_type, ctrl_plant = "two-link";
  auto* ctl = app.add_subcommand("controllers", "list the controller types, or one type's parameters");
  ctl->footer(exit_footer("nothing is written."));
  ctl->add_option("type", ctrl_type, "a controller type: list its parameters, defaults, units and ranges");
  bool ctrl_markdown = false;
  ctl->add_flag("--markdown", ctrl_markdown, "the list of types as a Markdown table (the README's)");
  ctl->add_option("--plant", ctrl_plant, "show the defaults for this plant type (default two-link)")
      ->check(CLI::IsMember({"two-link", "serial", "pam-rig"}));

  bool no_figures = false;
  auto* rep = app.add_subcommand("reproduce", "the paper's whole simulation study: figures, Table 2, claims, report");
  rep->footer(exit_footer(kKeepsNothing));
  output_options(rep, "results/reproduce");
  rep->add_flag("--no-figures", no_figures, "skip figure rendering");
  bool no_noise = false, noise_only = false, no_campaign = false;
  rep->add_flag("--no-campaign", no_campaign, "skip the robustness campaign on the PAM rig (its report section)");
  auto* nn = rep->add_flag("--no-noise", no_noise, "skip the noise-robustness study on the PAM rig");
  rep->add_flag("--noise-only", noise_only,
                "run only the noise-robustness study (its CSV, table, figure and a report of it)")
      ->excludes(nn);

  RtArgs rt_args;
  auto* rt = app.add_subcommand(
      "rt", "run a scenario's controller in the real-time loop against a hardware backend (docs/realtime.md)");
  rt->footer(
      exit_footer("the loop writes the safe command, deactivates the hardware and keeps the log so far (log.csv, "
                  "metrics.json, config.yaml, timing.json) as the result; a second Ctrl-C still waits for the safe "
                  "command, a third exits at once and keeps nothing."));
  rt->add_option("scenario", file, "scenario YAML file or built-in name (default paper-steps)");
  rt->add_option("--hardware", rt_args.hardware, "hardware backend: sim, udp (a plant-server), comedi (a D/A card)")
      ->check(CLI::IsMember({"sim", "udp", "comedi"}));
  rt->add_option("--duration", rt_args.duration, "override simulation.duration [s], in (0, 1e7]")
      ->check(finite_in(0.0, 1e7, true));
  rt->add_option("--priority", rt_args.priority, "SCHED_FIFO priority, 1-99; 0: normal scheduling (default 80)")
      ->check(CLI::Range(0, 99));
  rt->add_option("--cpu", rt_args.cpu, "pin the loop to this CPU (default: no affinity)")->check(CLI::Range(0, 1023));
  rt->add_option("--overrun", rt_args.overrun, "overrun policy: skip (default) or catch-up")
      ->check(CLI::IsMember({"skip", "catch-up"}));
  rt->add_flag("--lockstep", rt_args.lockstep,
               "sim, udp: one plant period per cycle, free-running (no wall clock): the offline simulation");
  rt->add_option("--port", rt_args.port, "udp: the plant server's port (default hardware.udp.port, 47100)")
      ->check(CLI::Range(1, 65535));
  rt->add_option("--host", rt_args.host, "udp: the plant server's IPv4 address (default hardware.udp.host, 127.0.0.1)");
  rt->add_flag("--mat", common.mat, "also write log.mat after the run (MATLAB/Simulink)");
  add_live_options(rt, live_args, "--live-port");
  output_options(rt, "results/<scenario name>-rt");

  auto* scp =
      app.add_subcommand("scope", "the live scope's page on a finished run's log.csv, until Ctrl-C (docs/live.md)");
  scp->footer(exit_footer("the page stops being served; nothing is written."));
  scp->add_option("log", file, "a run's folder or its log.csv")->required();
  scp->add_option("--port,--live-port", live_args.port, "TCP port (default 8080; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  scp->add_option("--bind", live_args.bind, "the address to listen on (default 127.0.0.1, this machine only)");

  ServerArgs srv_args;
  auto* srv = app.add_subcommand(
      "plant-server", "serve a scenario's plant over UDP to `pamctl rt --hardware udp` (software in the loop)");
  srv->footer(exit_footer("the session ends (the client sees the server gone); --summary is still written."));
  srv->add_option("scenario", file, "scenario YAML file or built-in name (default paper-steps)");
  srv->add_option("--port", srv_args.port, "UDP port (default hardware.udp.port, 47100; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  srv->add_option("--bind", srv_args.bind, "address to listen on (default 127.0.0.1, loopback only)");
  srv->add_flag("--lockstep", srv_args.lockstep,
                "step the plant once per command, no wall clock (pair with rt --lockstep)");
  srv->add_option("--idle-timeout", srv_args.idle_timeout,
                  "end the session after this long without a command [s] (default 2)")
      ->check(finite_in(0.0, 3600.0, true));
  srv->add_option("--duration", srv_args.duration, "override simulation.duration [s] (as pamctl rt)")
      ->check(finite_in(0.0, 1e7, true));
  srv->add_option("--summary", srv_args.summary,
                  "write the session's account (JSON) to this file (an existing file only with --force)");
  srv->add_flag("--force", srv_args.force, "replace an existing --summary file");
  srv->add_option("--priority", srv_args.priority,
                  "wall clock: SCHED_FIFO priority, 1-99; 0: normal scheduling (default 70, below the loop's)")
      ->check(CLI::Range(0, 99));

  identify::IdentifyCommand id_args;
  auto* idf =
      app.add_subcommand("identify", "fit the PAM rig's declared parameters to logged runs (docs/identification.md)");
  idf->footer(exit_footer(kKeepsNothing));
  idf->add_option("logs", id_args.logs, "log CSV files to fit (pamctl's log.csv, or mapped by --columns)")->required();
  idf->add_option("--params", id_args.config, "YAML: the parameters to fit, their bounds, the base model")->required();
  idf->add_option("--columns", id_args.columns, "YAML column map (default: pamctl's log.csv columns)");
  idf->add_option("--held-out", id_args.held_out, "logs to predict (not fitted): RMSE identified vs default");
  idf->add_option("--split", id_args.split, "without --held-out: hold out this last fraction of each log")
      ->check(finite_in(0.0, 0.9, false));
  idf->add_flag("--no-plots", no_plots, "skip figures");
  output_options(idf, "results/identify");

  CampaignArgs camp_args;
  auto* camp = app.add_subcommand(
      "campaign",
      "Monte Carlo robustness and parameter sweeps: many runs on every core, shards, MPI (docs/campaigns.md)");
  camp->footer(
      exit_footer("the runs done so far stay in the output folder as an interrupted result (journal.csv, "
                  "campaign.json): continue it with --resume; a second Ctrl-C keeps them too."));
  camp->add_option("campaign", camp_args.file, "campaign YAML file (scenarios/campaigns/*.yaml)");
  camp->add_option("--threads", camp_args.threads,
#ifdef PAMCTL_MPI
                   "worker threads on rank 0 beside its dispatcher (default 1; every other rank runs one)"
#else
                   "worker threads (default: every hardware thread)"
#endif
                   )
      ->check(CLI::Range(1, 1024));
  camp->add_option("--shard", camp_args.shard, "run only the runs i with i % N == I (I/N; join with merge)");
  camp->add_flag("--resume", camp_args.resume, "continue an interrupted campaign in the output folder");
  camp->add_flag("--no-plots", no_plots, "skip figures (box plots, ECDF, the worst runs' plots)");
  camp->add_flag("--no-worst", camp_args.no_worst, "do not re-run each controller's worst run with its log");
  camp->add_flag("--mat", common.mat, "the worst runs' log.mat beside their log.csv (MATLAB/Simulink)");
  output_options(camp, "results/<campaign name>");
  auto* merge = camp->add_subcommand("merge", "join shard results (pamctl campaign FILE --shard I/N) into one");
  merge->footer(exit_footer(kKeepsNothing));
  merge->add_option("shards", camp_args.merge, "the shard folders")->required();
  merge->add_option("-o,--output", common.out, "the merged result's folder")->required();
  merge->add_flag("--force", common.force, "replace a previous pamctl result in the output folder");
  merge->add_flag("-q,--quiet", common.quiet, "no progress lines");
  merge->add_flag("--no-plots", no_plots, "skip figures");
  merge->add_flag("--no-worst", camp_args.no_worst, "do not re-run each controller's worst run");

  TuneArgs tune_args;
  auto* tun =
      app.add_subcommand("tune", "automatic gain tuning: NLopt and pagmo2 optimisers over cases (docs/tuning.md)");
  tun->footer(
      exit_footer("the evaluations done so far stay in the output folder as an interrupted result (journal.csv, "
                  "tuning.json): continue it with --resume; a second Ctrl-C keeps them too."));
  tun->add_option("tuning", tune_args.file, "tuning YAML file (scenarios/tuning/*.yaml)");
  tun->add_option("--threads", tune_args.threads, "worker threads (default: every hardware thread)")
      ->check(CLI::Range(1, 1024));
  tun->add_flag("--resume", tune_args.resume, "continue an interrupted tuning in the output folder");
  tun->add_flag("--algorithms", tune_args.list, "list the algorithms a tuning file may name, and exit");
  tun->add_flag("--no-plots", no_plots, "skip the convergence figure");
  output_options(tun, "results/<tuning name>");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    const auto subs = app.get_subcommands([](const CLI::App*) { return true; });
    if (argc > 1 && argv[1][0] != '-' &&
        std::none_of(subs.begin(), subs.end(), [&](const CLI::App* a) { return a->get_name() == argv[1]; })) {
      what = "unknown subcommand '" + std::string(argv[1]) + "' (allowed:";
      for (const auto* sub : subs) what += " " + sub->get_name();
      what += ")";
    }
    std::fprintf(stderr, "pamctl: error: %s\nRun 'pamctl --help' for the subcommands and options.\n", what.c_str());
    return kExitInput;
  }
  try {
    common.fuzzy_snapshots = parse_snapshot_times(common.fuzzy_snapshot_text);
    if (*run) return cmd_run(file, controller, common, !no_plots, svg, live_args);
    if (*sk) return cmd_select_k(file, k0);
    if (*soak) return cmd_soak(file, soak_duration, common);
    if (*cmp) return cmd_compare(file, list, common, !no_plots, svg);
    if (*rep) return cmd_reproduce(common, !no_figures, !noise_only, !no_noise, !no_campaign);
    if (*ctl) return cmd_controllers(ctrl_type, ctrl_plant, ctrl_markdown);
    if (*rt) return cmd_rt(file, rt_args, common, live_args);
    if (*scp) return cmd_scope(file, live_args);
    if (*srv) return cmd_plant_server(file, srv_args);
    if (*camp) return cmd_campaign(camp_args, common, !no_plots);
    if (*tun) return cmd_tune(tune_args, common, !no_plots);
    if (*idf) {
      id_args.out = common.out;
      id_args.force = common.force;
      id_args.quiet = common.quiet;
      id_args.plots = !no_plots;
      return identify::run_identify(id_args);
    }
  } catch (const Interrupted&) {
    std::fprintf(stderr, "\npamctl: interrupted; nothing was written (the staging folder was removed)\n");
    return kExitInterrupted;
  } catch (const InputError& e) {
    std::fprintf(stderr, "pamctl: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    if (interrupt_requested()) {
      std::fprintf(stderr, "\npamctl: interrupted (%s)\n", e.what());
      return kExitInterrupted;
    }
    std::fprintf(stderr, "pamctl: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return kExitOk;
}
