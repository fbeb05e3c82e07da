// Forward dynamics of the n-link SerialArm (n = 2, 3, 6) next to the paper's closed-form
// TwoLinkArm, in one run. Each iteration evaluates q̈ = M⁻¹ (τ − C1 q̇ − G) at a new state
// (states drift so nothing can be hoisted), through the RigidArm interface as the plant does.
// Run: build/bench/pamctl_bench --benchmark_filter=ArmForwardDynamics
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstddef>
#include <memory>

#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/model/serial_arm.hpp"

using namespace pamctl;

namespace {

SerialArmParams bench_params(std::size_t n) {
  SerialArmParams p;
  for (std::size_t i = 0; i < n; ++i) {
    const double k = static_cast<double>(i);
    p.links.push_back(SerialLink{1.0 - 0.1 * k, 2.0 - 0.2 * k, 0.5 - 0.05 * k, 0.05});
  }
  p.gravity = true;
  return p;
}

void run_forward_dynamics(benchmark::State& state, const RigidArm& arm) {
  const auto n = static_cast<Eigen::Index>(arm.dof());
  Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(n, 0.3, -0.4), dq = Eigen::VectorXd::LinSpaced(n, 1.0, -1.5);
  const Eigen::VectorXd tau = Eigen::VectorXd::LinSpaced(n, 2.0, -1.0);
  Eigen::VectorXd ddq(n);
  for (auto _ : state) {
    arm.forward_dynamics(q, dq, tau, ddq);
    benchmark::DoNotOptimize(ddq.data());
    benchmark::ClobberMemory();
    q.array() += 1e-4;
    dq.array() -= 1e-4;
  }
  state.counters["dof"] = static_cast<double>(n);
}

}  // namespace

static void BM_ArmForwardDynamics_TwoLinkClosedForm(benchmark::State& state) {
  const TwoLinkArm arm({1.0, 2.0, 1.0, true, 9.81});
  run_forward_dynamics(state, arm);
}
BENCHMARK(BM_ArmForwardDynamics_TwoLinkClosedForm);

static void BM_ArmForwardDynamics_SerialFromTwoLink(benchmark::State& state) {
  const SerialArm arm(SerialArmParams::from_two_link({1.0, 2.0, 1.0, true, 9.81}));
  run_forward_dynamics(state, arm);
}
BENCHMARK(BM_ArmForwardDynamics_SerialFromTwoLink);

static void BM_ArmForwardDynamics_Serial(benchmark::State& state) {
  const SerialArm arm(bench_params(static_cast<std::size_t>(state.range(0))));
  run_forward_dynamics(state, arm);
}
BENCHMARK(BM_ArmForwardDynamics_Serial)->Arg(2)->Arg(3)->Arg(6);
