// The whole EAFSMC step (Eafsmc::update: adaptation with projection test, basis, estimates, m × m
// solve) for m = 2..6 joints, dense vs sparse basis, on the states of a real closed loop: for each m
// a planar serial arm of m uniform links (0.5 m, 1 kg, as scenarios/arm6-eafsmc.yaml) tracks
// filtered steps for 3 s under the sparse + pruned EAFSMC (arm6's settings: B0 = 5 I, τ = τ_r =
// 1e-6); the measurements and references are recorded once and replayed through a fresh controller
// of each kind, so θ evolves as in a run. Modes: 0 = dense (every rule, the paper's), 1 = sparse
// (per-input threshold τ = 1e-6), 2 = sparse + rule pruning (τ = τ_r = 1e-6, arm6-eafsmc.yaml).
// Counters: R = grid rules, rules = Eafsmc::rule_count() per joint (Table 2's count).
// Run: build/bench/pamctl_bench --benchmark_filter=EafsmcStepNdof
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/io/scenario.hpp"

using namespace pamctl;

namespace {

std::string arm_yaml(int m) {
  static const char* const levels[6] = {"[0.3, 0, -0.3, 0]",      "[0, 0.3, 0, -0.3]", "[0.2, -0.2, 0.2, -0.2]",
                                        "[-0.2, 0.2, -0.2, 0.2]", "[0.1, 0, -0.1, 0]", "[0, 0.1, 0, -0.1]"};
  std::ostringstream y;
  y << "name: arm" << m << "-bench\nplant:\n  type: serial\n  links:\n";
  for (int j = 0; j < m; ++j) y << "    - {length: 0.5, mass: 1.0}\n";
  y << "  gravity: false\n  initial_q: [";
  for (int j = 0; j < m; ++j) y << (j ? ", " : "") << "0.1";
  y << "]\nreference:\n  type: steps\n  hold: 5\n  levels:\n";
  for (int j = 0; j < m; ++j) y << "    - " << levels[j] << "\n";
  y << "controller:\n  type: eafsmc\n  B0: [";
  for (int j = 0; j < m; ++j) {
    y << (j ? ", " : "") << "[";
    for (int q = 0; q < m; ++q) y << (q ? ", " : "") << (q == j ? 5 : 0);
    y << "]";
  }
  y << "]\n  sparse_threshold: 1.0e-6\n  sparse_rule_threshold: 1.0e-6\n  log_lyapunov: false\nsimulation: {duration: "
       "3}\n";
  return y.str();
}

struct Recording {
  Scenario scenario;
  std::vector<Measurement> ms;
  std::vector<ReferenceSample> rs;
};

const Recording& recording(int m) {
  static std::map<int, std::unique_ptr<Recording>> cache;
  auto& slot = cache[m];
  if (slot) return *slot;
  slot = std::make_unique<Recording>();
  Recording& rec = *slot;
  rec.scenario = parse_scenario(arm_yaml(m), "bench");
  const auto run = simulate(*make_plant(rec.scenario), *make_reference(rec.scenario), *make_controller(rec.scenario),
                            rec.scenario.simulation);
  const auto& log = run.log;
  const auto n = static_cast<std::size_t>(m);
  rec.ms.assign(log.rows(), Measurement(n));
  rec.rs.assign(log.rows(), ReferenceSample(n));
  for (std::size_t k = 0; k < log.rows(); ++k) {
    for (int j = 0; j < m; ++j) {
      const std::string J = std::to_string(j + 1);
      rec.ms[k].q[j] = log.at(k, log.index("q" + J));
      rec.ms[k].dq[j] = log.at(k, log.index("dq" + J));
      rec.rs[k].q[j] = log.at(k, log.index("qd" + J));
      rec.rs[k].dq[j] = log.at(k, log.index("dqd" + J));
      rec.rs[k].ddq[j] = log.at(k, log.index("ddqd" + J));
    }
  }
  return rec;
}

void BM_EafsmcStepNdof(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const Recording& rec = recording(m);
  if (rec.ms.size() < 100) {
    state.SkipWithError("the recorded run aborted");
    return;
  }
  EafsmcConfig cfg = rec.scenario.controller.get<EafsmcConfig>();
  cfg.sparse_threshold = mode == 0 ? 0.0 : 1e-6;
  cfg.sparse_rule_threshold = mode == 2 ? 1e-6 : 0.0;
  Eafsmc ctrl(cfg);
  Eigen::VectorXd u(m);
  const std::size_t rows = rec.ms.size();
  ctrl.reset(rec.ms[0], rec.rs[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctrl.update(1e-3 * static_cast<double>(k), 1e-3, rec.ms[k], rec.rs[k], u));
    benchmark::DoNotOptimize(u.data());
    if (++k == rows) {
      state.PauseTiming();
      k = 0;
      ctrl.reset(rec.ms[0], rec.rs[0]);
      state.ResumeTiming();
    }
  }
  state.counters["R"] = static_cast<double>(ctrl.grid_rules());
  state.counters["rules"] = static_cast<double>(ctrl.rule_count());
  state.counters["projections"] = static_cast<double>(ctrl.projections());
}

}  // namespace

// Dense at m = 6 is ~10 ms per step: fewer iterations, still > 0.5 s per repetition.
BENCHMARK(BM_EafsmcStepNdof)
    ->ArgNames({"m", "mode"})
    ->ArgsProduct({{2, 3, 4, 5}, {0, 1, 2}})
    ->Args({6, 1})
    ->Args({6, 2});
BENCHMARK(BM_EafsmcStepNdof)->ArgNames({"m", "mode"})->Args({6, 0})->Unit(benchmark::kMillisecond)->Iterations(40);
