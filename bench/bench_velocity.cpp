// Velocity estimators on the rig's signals (issue 16, item 1): accuracy vs lag of difference
// (20 Hz), levant (L = 10 rad/s²) and kalman (q_a = 1 rad²/s³) at Ts = 1 ms, read through the
// rig's 14400-count encoder with or without σ = 5e-4 rad angle noise (seed 7). Counters: rms and
// max of q̇_est − q̇ [rad/s] from t = 10 s, gain and lag_ms of the fundamental (sinusoids), then
// the time of one update of two joints. Run:
//   build/bench/pamctl_bench --benchmark_filter=Velocity
// The numbers are in docs/rig-loop.md, "Velocity estimators".
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "pamctl/io/scenario.hpp"
#include "pamctl/reference/reference.hpp"
#include "support/velocity_signals.hpp"

using namespace pamctl;
using pamctl::testing::VelocitySignal;

namespace {

// Joint 1 of the rig scenario's reference (the paper's filtered steps, scaled).
VelocitySignal rig_steps(double& duration) {
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n", "<bench rig>");
  duration = s.simulation.duration;
  std::shared_ptr<const Reference> ref = make_reference(s);
  auto r = std::make_shared<ReferenceSample>(ref->dof());
  return {[ref, r](double t, double& q, double& dq) {
            ref->sample(t, *r);
            q = r->q[0];
            dq = r->dq[0];
          },
          0.0};
}

void BM_VelocityAccuracy(benchmark::State& state, VelocitySource source, int signal, double noise) {
  double duration = 60.0;
  VelocitySignal sig;
  if (signal == 0) sig = pamctl::testing::sine_signal(0.6, 0.1);  // the rig sinusoid, joint 1
  if (signal == 1) {
    sig = pamctl::testing::sine_signal(0.25, 1.0);  // |q̈| ≤ 9.9 rad/s²
    duration = 20.0;
  }
  if (signal == 2) sig = rig_steps(duration);
  const SensorConfig c = pamctl::testing::rig_sensors(source, noise);
  pamctl::testing::VelocityError e;
  for (auto _ : state) {
    e = pamctl::testing::measure_velocity(c, sig, 1e-3, duration, 10.0);
    benchmark::DoNotOptimize(e.rms);
  }
  state.counters["rms"] = e.rms;
  state.counters["max"] = e.max_abs;
  if (signal != 2) {
    state.counters["gain"] = e.gain;
    state.counters["lag_ms"] = e.lag_s * 1e3;
  }
}

void BM_VelocityUpdate(benchmark::State& state, VelocitySource source) {
  VelocityEstimator v(2, source, 20.0, 1e-3, {10.0, 1.0, 2.7e-7});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2), dq = Eigen::VectorXd::Zero(2);
  double t = 0.0;
  for (auto _ : state) {
    q[0] = 0.3 * t;
    q[1] = -0.2 * t;
    v.update(q, dq);
    benchmark::DoNotOptimize(dq.data());
    t += 1e-3;
  }
}

}  // namespace

#define PAMCTL_VELOCITY_BENCH(tag, source)                                                           \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_sine_0p1Hz_quantised, source, 0, 0.0)->Iterations(1); \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_sine_0p1Hz_noisy, source, 0, 5e-4)->Iterations(1);    \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_sine_1Hz_quantised, source, 1, 0.0)->Iterations(1);   \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_sine_1Hz_noisy, source, 1, 5e-4)->Iterations(1);      \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_rig_steps_quantised, source, 2, 0.0)->Iterations(1);  \
  BENCHMARK_CAPTURE(BM_VelocityAccuracy, tag##_rig_steps_noisy, source, 2, 5e-4)->Iterations(1);     \
  BENCHMARK_CAPTURE(BM_VelocityUpdate, tag, source)

PAMCTL_VELOCITY_BENCH(difference, VelocitySource::Difference);
PAMCTL_VELOCITY_BENCH(levant, VelocitySource::Levant);
PAMCTL_VELOCITY_BENCH(kalman, VelocitySource::Kalman);
