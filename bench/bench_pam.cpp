// Simulation throughput of the PAM rig (issue 6/7): 20 s of the nominal rig scenario with
// logging on, per controller; the counter "x_real_time" is simulated seconds per CPU second.
// substeps 0 = the rig scenario's default (what `pamctl run` uses; docs/pam-accuracy.md
// "Simulation speed"), the other captures fix the RK4 substeps per 1 ms period.
#include <benchmark/benchmark.h>

#include <string>

#include "pamctl/io/scenario.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

void BM_SimulateRigNominal(benchmark::State& state, const std::string& controller, int substeps) {
  Scenario s = with_controller(parse_scenario("plant: {type: pam-rig}\n", "<bench rig>"), controller);
  if (substeps > 0) s.simulation.substeps = substeps;
  const auto plant = make_plant(s);
  const auto ref = make_reference(s);
  double simulated = 0.0, stiff = 0.0;
  for (auto _ : state) {
    auto ctrl = make_controller(s);
    const SimulationResult r = simulate(*plant, *ref, *ctrl, s.simulation);
    benchmark::DoNotOptimize(r.log.rows());
    if (r.aborted) state.SkipWithError(r.abort_reason.c_str());
    simulated += s.simulation.duration;
    stiff = static_cast<double>(r.stiff_periods);
  }
  state.counters["stiff_periods"] = stiff;
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(BM_SimulateRigNominal, eafsmc_rig_default, std::string("eafsmc"), 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, pid_rig_default, std::string("pid"), 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, eafsmc_rk4x3, std::string("eafsmc"), 3)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, eafsmc_rk4x10, std::string("eafsmc"), 10)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, pid_rk4x10, std::string("pid"), 10)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, smc_rk4x10, std::string("smc"), 10)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, eafsmc_rk4x20, std::string("eafsmc"), 20)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulateRigNominal, eafsmc_rk4x5, std::string("eafsmc"), 5)->Unit(benchmark::kMillisecond);
