#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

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

// The FFT behind high_frequency_ratio (radix 2, split real/imaginary arrays) against a direct DFT
// of the same windowed, zero-padded signal: the definition written out, O(m²), nothing shared
// but the definition of the ratio (power above the cutoff over all power, bins 1 … m/2).
TEST(Metrics, HighFrequencyRatioIsTheDirectDftsRatio) {
  std::mt19937_64 gen(35);
  std::normal_distribution<double> noise(0.0, 0.3);
  const double dt = 1e-3, cutoff = 20.0;
  for (const std::size_t n : {100u, 300u, 1000u, 1500u}) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = dt * static_cast<double>(i);
      x[i] =
          0.7 + std::sin(2 * std::numbers::pi * 3.0 * t) + 0.4 * std::sin(2 * std::numbers::pi * 90.0 * t) + noise(gen);
    }
    double mean = 0.0;
    for (const double v : x) mean += v / static_cast<double>(n);
    std::size_t m = 1;
    while (m < n) m <<= 1;
    std::vector<double> w(m, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      w[i] = (x[i] - mean) *
             (0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n - 1)));
    double hi = 0.0, all = 0.0;
    for (std::size_t k = 1; k <= m / 2; ++k) {
      std::complex<double> X = 0.0;
      for (std::size_t i = 0; i < m; ++i)
        X += w[i] * std::polar(1.0, -2 * std::numbers::pi * static_cast<double>(k * i % m) / static_cast<double>(m));
      all += std::norm(X);
      if (static_cast<double>(k) / (static_cast<double>(m) * dt) > cutoff) hi += std::norm(X);
    }
    const double direct = hi / all, fft = high_frequency_ratio(x, dt, cutoff);
    EXPECT_GT(direct, 0.01) << "n = " << n;  // both bands hold power: the ratio is a real test
    EXPECT_LT(direct, 0.99) << "n = " << n;
    EXPECT_NEAR(fft, direct, 1e-12) << "n = " << n;
  }
}

TEST(Metrics, WindowWithoutSamplesIsAnError) {
  const auto log = make_log(
      1e-3, 10, [](double) { return 0.0; }, [](double) { return 0.0; });
  MetricsConfig c;
  c.t_from = 5.0;
  EXPECT_THROW(compute_metrics(log, c), std::invalid_argument);
}
