// Controller step-time benchmarks (not run by the tests). Run: build/bench/pamctl_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/control/eafsmc.hpp"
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
    benchmark::DoNotOptimize(ctrl->update(t, 1e-3, m, r, u));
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

namespace {
/// The measurements and references of every sample of a 2-joint run's log, for replaying the
/// run's inputs through a fresh controller.
std::pair<std::vector<Measurement>, std::vector<ReferenceSample>> replay_inputs(const SignalLog& log) {
  const std::size_t rows = log.rows();
  std::vector<Measurement> ms(rows, Measurement(2));
  std::vector<ReferenceSample> rs(rows, ReferenceSample(2));
  for (std::size_t k = 0; k < rows; ++k) {
    for (int j = 0; j < 2; ++j) {
      const std::string J = std::to_string(j + 1);
      ms[k].q[j] = log.at(k, log.index("q" + J));
      ms[k].dq[j] = log.at(k, log.index("dq" + J));
      rs[k].q[j] = log.at(k, log.index("qd" + J));
      rs[k].dq[j] = log.at(k, log.index("dqd" + J));
      rs[k].ddq[j] = log.at(k, log.index("ddqd" + J));
    }
  }
  return {std::move(ms), std::move(rs)};
}

/// Steps ctrl through the recorded states (reset, untimed, at the end of the record). For an
/// EAFSMC the counter "proj_per_step" is the mean number of rule projections per step.
void replay(benchmark::State& state, Controller& ctrl, const std::vector<Measurement>& ms,
            const std::vector<ReferenceSample>& rs) {
  auto* const eaf = dynamic_cast<Eafsmc*>(&ctrl);
  std::size_t projections = 0;
  Eigen::VectorXd u(2);
  ctrl.reset(ms[0], rs[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctrl.update(1e-3 * static_cast<double>(k), 1e-3, ms[k], rs[k], u));
    benchmark::DoNotOptimize(u.data());
    if (++k == ms.size()) {
      state.PauseTiming();
      k = 0;
      if (eaf != nullptr) projections += eaf->projections();
      ctrl.reset(ms[0], rs[0]);
      state.ResumeTiming();
    }
  }
  if (eaf != nullptr)
    state.counters["proj_per_step"] =
        static_cast<double>(projections + eaf->projections()) / static_cast<double>(state.iterations());
}
}  // namespace

// EAFSMC step (fuzzy evaluation + 2×2 solve + adaptation + projection check) on the states of
// a real closed-loop run: the paper-steps run is recorded once, then its measurements and
// references are replayed through a fresh controller, so θ evolves as in the run.
static void BM_EafsmcStep(benchmark::State& state) {
  Scenario s = builtin_scenario("paper-steps");
  s.controller.type = "eafsmc";
  s.controller.params = eafsmc_preset("tuned");
  const auto rec = simulate(*make_plant(s), *make_reference(s), *make_controller(s), s.simulation);
  const auto [ms, rs] = replay_inputs(rec.log);
  auto ctrl = make_controller(s);
  auto* eaf = dynamic_cast<Eafsmc*>(ctrl.get());
  if (eaf == nullptr) {
    state.SkipWithError("not an Eafsmc");
    return;
  }
  if (state.range(0) >= 0) eaf->limit_simd(static_cast<int>(state.range(0)));
  state.counters["simd"] = eaf->simd_level();
  replay(state, *ctrl, ms, rs);
}
// Argument: the SIMD level limit of the fixed 2-joint kernel (-1 = the CPU's widest; the
// counter "simd" shows the level used).
BENCHMARK(BM_EafsmcStep)->ArgName("simd")->Arg(-1)->Arg(0)->Arg(1)->Arg(2);

// Every controller type's step on the paper-steps states (recorded once from the SMC run and
// replayed, as BM_EafsmcStep), each with its scenario defaults (with_controller). Names:
// BM_ControllerStep/<type>.
namespace {
void controller_step(benchmark::State& state, const std::string& type) {
  static const auto rec = [] {
    const Scenario s = builtin_scenario("paper-steps");
    return simulate(*make_plant(s), *make_reference(s), *make_controller(s), s.simulation);
  }();
  const auto [ms, rs] = replay_inputs(rec.log);
  auto ctrl = make_controller(with_controller(builtin_scenario("paper-steps"), type));
  replay(state, *ctrl, ms, rs);
}
const bool registered = [] {
  for (const auto& type : controller_types())
    benchmark::RegisterBenchmark(("BM_ControllerStep/" + type).c_str(),
                                 [type](benchmark::State& st) { controller_step(st, type); });
  return true;
}();
}  // namespace
