// pamctl_bench's main (docs/performance.md "Reproduce"). Without arguments it runs the quick
// set: the few benchmarks behind the headline numbers, 5 repetitions each, interleaved in random
// order (Google Benchmark's --benchmark_enable_random_interleaving), at a short minimum time, and
// ends with the headline table computed from this run's results (medians over the repetitions).
// `--full` runs every benchmark at full length (Google Benchmark's defaults); a
// --benchmark_filter of one's own does too. Every other --benchmark_* flag is Google Benchmark's
// and overrides the quick set's (e.g. --benchmark_min_time=0.01 for a smoke run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace {

// The quick set: one benchmark per headline row (the fuzzylite benchmarks also time pamctl's
// fuzzy system over the same points, the ratio's other side: counter fl_over_pamctl).
const char* const kQuickFlags[] = {
    "--benchmark_filter=^(BM_EafsmcFuzzyFuzzylite(_EvalOnly)?|BM_SimulateRigNominal/eafsmc_rig_default|"
    "BM_SimulatePaperSteps|BM_SmcStep|BM_EafsmcStep/simd:-1|BM_EafsmcStepNdof/m:6/mode:2)$",
    "--benchmark_repetitions=5", "--benchmark_min_time=0.3", "--benchmark_enable_random_interleaving=true"};

enum class What { Counter, StepNs };

struct Headline {
  const char* label;
  const char* bench;    ///< the benchmark's name (function and arguments)
  What what;            ///< a counter of it, or its CPU time per iteration in ns
  const char* counter;  ///< What::Counter: the counter's name
  const char* unit;
};

const Headline kHeadlines[] = {
    {"EAFSMC fuzzy system vs fuzzylite, eval + update", "BM_EafsmcFuzzyFuzzylite", What::Counter, "fl_over_pamctl",
     "x faster"},
    {"EAFSMC fuzzy system vs fuzzylite, eval only", "BM_EafsmcFuzzyFuzzylite_EvalOnly", What::Counter, "fl_over_pamctl",
     "x faster"},
    {"PAM rig, EAFSMC, rig default (20 s, logging on)", "BM_SimulateRigNominal/eafsmc_rig_default", What::Counter,
     "x_real_time", "x real time"},
    {"rigid two-link arm, paper-steps (logging on)", "BM_SimulatePaperSteps", What::Counter, "sim_s_per_wall_s",
     "x real time"},
    {"SMC 2-DOF step", "BM_SmcStep", What::StepNs, "", "ns"},
    {"EAFSMC 2-DOF step", "BM_EafsmcStep/simd:-1", What::StepNs, "", "ns"},
    {"EAFSMC 6-DOF sparse step (m:6/mode:2)", "BM_EafsmcStepNdof/m:6/mode:2", What::StepNs, "", "ns"},
};

/// 3 to 4 significant digits, no exponent (the table's numbers run from ~20 to ~2000).
std::string number(double v) {
  char b[64];
  std::snprintf(b, sizeof b, std::fabs(v) >= 100 ? "%.0f" : std::fabs(v) >= 10 ? "%.1f" : "%.2f", v);
  return b;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string bench_name(const benchmark::BenchmarkReporter::Run& r) {
  return r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
}

/// Nanoseconds per unit of a run's time_unit.
double ns_per(benchmark::TimeUnit u) {
  switch (u) {
    case benchmark::kNanosecond:
      return 1.0;
    case benchmark::kMicrosecond:
      return 1e3;
    case benchmark::kMillisecond:
      return 1e6;
    case benchmark::kSecond:
      return 1e9;
  }
  return NAN;
}

/// The display reporter (--benchmark_format's) with every repetition's run kept for the table
/// (and each benchmark's median, for --benchmark_report_aggregates_only, which reports no runs).
class Collector : public benchmark::BenchmarkReporter {
 public:
  explicit Collector(benchmark::BenchmarkReporter* display) : display_(display) {}
  bool ReportContext(const Context& c) override { return display_->ReportContext(c); }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      if (r.run_type == Run::RT_Iteration) runs_[bench_name(r)].push_back(r);
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") medians_[bench_name(r)] = r;
    }
    display_->ReportRuns(runs);
  }
  void Finalize() override { display_->Finalize(); }

  /// The values of a headline over the repetitions run (their median alone when only it was
  /// reported; empty: not run).
  [[nodiscard]] std::vector<double> values(const Headline& h) const {
    std::vector<const Run*> from;
    if (const auto it = runs_.find(h.bench); it != runs_.end()) {
      for (const Run& r : it->second) from.push_back(&r);
    } else if (const auto m = medians_.find(h.bench); m != medians_.end()) {
      from.push_back(&m->second);
    }
    std::vector<double> out;
    for (const Run* r : from) {
      if (h.what == What::StepNs) {
        out.push_back(r->GetAdjustedCPUTime() * ns_per(r->time_unit));
      } else {
        const auto c = r->counters.find(h.counter);
        out.push_back(c == r->counters.end() ? NAN : c->second.value);
      }
    }
    return out;
  }

 private:
  benchmark::BenchmarkReporter* display_;
  std::map<std::string, std::vector<Run>> runs_;
  std::map<std::string, Run> medians_;
};

/// Prints the headline table (`all`: every row, a missing one too; else the rows that ran, if
/// any); returns how many of its rows are missing or not finite.
int print_headlines(const Collector& col, double wall_s, bool all) {
  const bool any = std::any_of(std::begin(kHeadlines), std::end(kHeadlines),
                               [&](const Headline& h) { return !col.values(h).empty(); });
  if (!all && !any) return 0;
  std::printf("\nHeadline (this run; each row the median over its runs; times and rates per CPU second):\n");
  int bad = 0;
  for (const Headline& h : kHeadlines) {
    const std::vector<double> v = col.values(h);
    if (v.empty()) {
      if (all) std::printf("  %-50s  (not run)\n", h.label);
      ++bad;
      continue;
    }
    const double m = median(v);
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    const bool finite = std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    bad += finite && m > 0 ? 0 : 1;
    std::printf("  %-50s %10s %-12s (%zu runs: %s .. %s)\n", h.label, number(m).c_str(), h.unit, v.size(),
                number(*lo).c_str(), number(*hi).c_str());
  }
  std::printf("  wall time of this run: %.1f s\n", wall_s);
  return bad;
}

void help() {
  std::printf(
      "pamctl_bench: pamctl's benchmarks (docs/performance.md)\n"
      "  (no flags)   the quick set: the headline benchmarks, 5 interleaved repetitions at\n"
      "               --benchmark_min_time=0.3, then the headline table (ratios and step times\n"
      "               from this run)\n"
      "  --full       every benchmark at full length (Google Benchmark's defaults); so does a\n"
      "               --benchmark_filter of your own; the table then shows the rows that ran\n"
      "  Google Benchmark's flags (below) override the quick set's.\n\n");
  benchmark::PrintDefaultHelp();
}

}  // namespace

int main(int argc, char** argv) {
  bool full = false;
  bool own_filter = false;
  bool listing = false;
  std::vector<char*> args{argv[0]};
  std::vector<char*> user;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--full") == 0) {
      full = true;
      continue;
    }
    if (std::strncmp(argv[i], "--benchmark_filter", 18) == 0) own_filter = true;
    if (std::strncmp(argv[i], "--benchmark_list_tests", 22) == 0) listing = std::strstr(argv[i], "=false") == nullptr;
    user.push_back(argv[i]);
  }
  const bool quick = !full && !own_filter;
  if (quick)
    for (const char* f : kQuickFlags) args.push_back(const_cast<char*>(f));
  args.insert(args.end(), user.begin(), user.end());  // after the quick set's: they override
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&n, args.data(), help);
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  Collector col(benchmark::CreateDefaultDisplayReporter());
  const auto t0 = std::chrono::steady_clock::now();
  benchmark::RunSpecifiedBenchmarks(&col);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int bad = listing ? 0 : print_headlines(col, wall_s, quick);
  benchmark::Shutdown();
  if (quick && bad > 0) {
    std::fprintf(stderr, "pamctl_bench: %d headline row(s) missing or not finite in the quick set\n", bad);
    return 1;
  }
  return 0;
}
