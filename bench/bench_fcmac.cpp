// Step time of the hybrid fuzzy-CMAC + SMC comparator (not run by the tests).
// Run: build/bench/pamctl_bench --benchmark_filter=Fcmac
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "pamctl/control/fcmac_smc.hpp"

using namespace pamctl;

// Default config, inputs varying every step: the joints move on slow sinusoids around a fixed
// reference (precomputed, so the loop times only update()), s and ṡ sweep the FCMAC input
// space, the active windows move and every step learns. Arg 0: feedback-error, 1: Lyapunov.
static void BM_FcmacSmcStep(benchmark::State& state) {
  FcmacSmcConfig cfg;
  cfg.law = state.range(0) == 0 ? FcmacLaw::FeedbackError : FcmacLaw::Lyapunov;
  FcmacSmc ctrl(cfg);
  constexpr std::size_t kSamples = 8192;
  constexpr double dt = 1e-3;
  std::vector<Measurement> ms(kSamples, Measurement(2));
  for (std::size_t k = 0; k < kSamples; ++k) {
    const double t = dt * static_cast<double>(k);
    ms[k].q << 0.6 + 0.3 * std::sin(3.1 * t), 0.3 + 0.2 * std::sin(4.7 * t + 1.0);
    ms[k].dq << 0.93 * std::cos(3.1 * t), 0.94 * std::cos(4.7 * t + 1.0);
  }
  ReferenceSample r(2);
  r.q << 0.6, 0.3;
  Eigen::VectorXd u(2);
  ctrl.reset(ms[0], r);
  std::size_t k = 0;
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctrl.update(t, 1e-3, ms[k], r, u));
    benchmark::DoNotOptimize(u.data());
    t += dt;  // time keeps increasing across the wrap: every step has dt > 0 and learns
    if (++k == kSamples) k = 0;
  }
  state.SetLabel(cfg.law == FcmacLaw::FeedbackError ? "feedback-error" : "lyapunov");
}
BENCHMARK(BM_FcmacSmcStep)->Arg(0)->Arg(1);
