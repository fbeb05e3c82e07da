// Controller step-time benchmarks (not run by the tests). Run: build/bench/pamctl_bench
#include <benchmark/benchmark.h>

#include <cmath>

#include "pamctl/io/scenario.hpp"

using namespace pamctl;

static void BM_SmcStep(benchmark::State& state) {
  const Scenario s = builtin_scenario("paper-steps");
  auto ctrl = make_controller(s);
  Measurement m(2);
  m.q << 0.5, 0.4;
  m.dq << 0.1, -0.2;
  ReferenceSample r(2);
  r.q << 0.6, 0.3;
  Eigen::VectorXd u(2);
  ctrl->reset(m, r);
  double t = 0;
  for (auto _ : state) {
    m.q[0] += 1e-9;
    benchmark::DoNotOptimize(ctrl->update(t, m, r, u));
    benchmark::DoNotOptimize(u.data());
    t += 1e-3;
  }
}
BENCHMARK(BM_SmcStep);

static void BM_SimulatePaperSteps(benchmark::State& state) {
  const Scenario s = builtin_scenario("paper-steps");
  for (auto _ : state) {
    auto r = simulate(*make_plant(s), *make_reference(s), *make_controller(s), s.simulation);
    benchmark::DoNotOptimize(r.steps);
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(s.simulation.duration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatePaperSteps)->Unit(benchmark::kMillisecond);

static void BM_EafsmcStep(benchmark::State& state) {
  Scenario s = builtin_scenario("paper-steps");
  s.controller.type = "eafsmc";
  s.controller.eafsmc = eafsmc_preset("tuned");
  auto ctrl = make_controller(s);
  Measurement m(2);
  m.q << 0.5, 0.4;
  m.dq << 0.1, -0.2;
  ReferenceSample r(2);
  r.q << 0.6, 0.3;
  Eigen::VectorXd u(2);
  ctrl->reset(m, r);
  double t = 0;
  for (auto _ : state) {
    m.q[0] = 0.5 + 0.01 * std::sin(t);  // keeps s bounded and varying
    benchmark::DoNotOptimize(ctrl->update(t, m, r, u));
    benchmark::DoNotOptimize(u.data());
    t += 1e-3;
  }
}
BENCHMARK(BM_EafsmcStep);
