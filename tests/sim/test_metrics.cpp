#include <gtest/gtest.h>

#include <cmath>

#include "pamctl/analysis/metrics.hpp"

using namespace pamctl;

namespace {
SignalLog make_log(double dt, std::size_t n, double (*e)(double), double (*u)(double)) {
  SignalLog log({"t", "e1", "s1", "tau1"});
  for (std::size_t k = 0; k < n; ++k) {
    const double t = dt * static_cast<double>(k);
    const double row[] = {t, e(t), 2.0 * e(t), u(t)};
    log.append(row);
  }
  return log;
}
}  // namespace

TEST(Metrics, HandComputedOnConstantAndRamp) {
  // e = 0.1 constant, u = t (ramp) on t = 0..1 s at 1 ms.
  const auto log = make_log(
      1e-3, 1001, [](double) { return 0.1; }, [](double t) { return t; });
  MetricsConfig c;
  c.t_from = 0.0;
  c.t_to = 1.0;
  const Metrics m = compute_metrics(log, c);
  ASSERT_EQ(m.joints.size(), 1u);
  const auto& j = m.joints[0];
  EXPECT_NEAR(j.rmse, 0.1, 1e-15);
  EXPECT_NEAR(j.max_abs_e, 0.1, 1e-15);
  EXPECT_NEAR(j.iae, 0.1 * 1001 * 1e-3, 1e-12);
  EXPECT_NEAR(j.total_variation, 1.0, 1e-12);                                   // monotone ramp: TV = range
  EXPECT_NEAR(j.energy, 1e-3 * (1000.0 * 1001.0 * 2001.0 / 6.0) * 1e-6, 1e-9);  // Σ t_k² dt
  EXPECT_NEAR(j.rms_s, 0.2, 1e-14);
}

TEST(Metrics, HighFrequencyRatioSeparatesSlowAndFastSignals) {
  auto slow = make_log(
      1e-3, 8000, [](double) { return 0.0; }, [](double t) { return std::sin(2 * M_PI * 0.5 * t); });
  auto fast = make_log(
      1e-3, 8000, [](double) { return 0.0; }, [](double t) { return std::sin(2 * M_PI * 50.0 * t); });
  MetricsConfig c;
  c.t_from = 0.0;
  EXPECT_LT(compute_metrics(slow, c).joints[0].hf_ratio, 1e-3);
  EXPECT_GT(compute_metrics(fast, c).joints[0].hf_ratio, 0.999);
}

TEST(Metrics, WindowWithoutSamplesIsAnError) {
  const auto log = make_log(
      1e-3, 10, [](double) { return 0.0; }, [](double) { return 0.0; });
  MetricsConfig c;
  c.t_from = 5.0;
  EXPECT_THROW(compute_metrics(log, c), std::invalid_argument);
}
