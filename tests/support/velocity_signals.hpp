#pragma once
// Velocity estimators on known signals (tests/loop/test_estimators.cpp, bench/bench_velocity.cpp): a
// signal q(t) with its exact q̇(t) is read through the rig's sensing (seeded Gaussian angle
// noise, then rounding to the encoder's counts, as SimulatedSensors does) at the control period,
// one VelocityEstimator turns the readings into q̇, and the error against the exact q̇ is
// measured from `from` on: RMS, largest, and (for a sinusoid of angular frequency ω) the gain
// and time lag of the estimate's fundamental, from its projection on sin ωt and cos ωt over a
// whole number of periods.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <random>

#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/velocity.hpp"

namespace pamctl::testing {

struct VelocitySignal {
  std::function<void(double t, double& q, double& dq)> eval;
  double omega = 0.0;  ///< > 0: a sinusoid q = A sin ωt (gain and lag are measured)
};

inline VelocitySignal ramp_signal(double slope) {
  return {[slope](double t, double& q, double& dq) {
            q = 0.1 + slope * t;
            dq = slope;
          },
          0.0};
}

inline VelocitySignal sine_signal(double amplitude, double hz) {
  const double w = 2.0 * std::numbers::pi * hz;
  return {[amplitude, w](double t, double& q, double& dq) {
            q = amplitude * std::sin(w * t);
            dq = amplitude * w * std::cos(w * t);
          },
          w};
}

struct VelocityError {
  double rms = 0.0;                                         ///< RMS of q̇_est − q̇ [rad/s]
  double max_abs = 0.0;                                     ///< largest |q̇_est − q̇| [rad/s]
  double gain = std::numeric_limits<double>::quiet_NaN();   ///< sinusoid: |fundamental| / |q̇|
  double lag_s = std::numeric_limits<double>::quiet_NaN();  ///< sinusoid: time lag of the fundamental [s]
  double final_estimate = 0.0;                              ///< the last q̇_est
};

/// `sensors`: encoder_counts, noise_std, noise_seed and the estimator settings (velocity,
/// velocity_cutoff_hz, velocity_lipschitz, velocity_process_noise) are used; the Kalman R comes
/// from sensors.velocity_options(). The estimator starts at q̇(0) + start_offset (the exact q̇(0)
/// by default, as in simulate()).
inline VelocityError measure_velocity(const SensorConfig& sensors, const VelocitySignal& s, double period,
                                      double duration, double from, double start_offset = 0.0) {
  VelocityEstimator est(1, sensors.velocity, sensors.velocity_cutoff_hz, period, sensors.velocity_options());
  std::mt19937_64 rng(sensors.noise_seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double lsb = sensors.resolution();
  Eigen::VectorXd y(1), v(1);
  VelocityError out;
  double sum2 = 0.0, a = 0.0, b = 0.0, amp = 0.0;
  long used = 0;
  const long n = std::lround(duration / period);
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * period;
    double q = 0.0, dq = 0.0;
    s.eval(t, q, dq);
    double r = q;
    if (sensors.noise_std > 0.0) r += sensors.noise_std * gauss(rng);
    if (lsb > 0.0) r = std::nearbyint(r / lsb) * lsb;
    y[0] = r;
    v[0] = k == 0 ? dq + start_offset : dq;  // read on the first sample only (the estimator's start)
    est.update(y, v);
    out.final_estimate = v[0];
    if (t < from - 0.5 * period || k == n) continue;  // [from, duration): whole periods
    const double e = v[0] - dq;
    sum2 += e * e;
    out.max_abs = std::max(out.max_abs, std::abs(e));
    if (s.omega > 0.0) {
      a += v[0] * std::sin(s.omega * t);
      b += v[0] * std::cos(s.omega * t);
      amp = std::max(amp, std::abs(dq));
    }
    ++used;
  }
  out.rms = std::sqrt(sum2 / static_cast<double>(used));
  if (s.omega > 0.0) {  // q̇ = V cos ωt; estimate ≈ G V cos(ω(t − τ)) = G V (cos ωτ cos ωt + sin ωτ sin ωt)
    a *= 2.0 / static_cast<double>(used);
    b *= 2.0 / static_cast<double>(used);
    out.gain = std::hypot(a, b) / amp;
    out.lag_s = std::atan2(a, b) / s.omega;
  }
  return out;
}

/// The rig's sensing (14400 counts; `noise_std` on the angle) with one estimator.
inline SensorConfig rig_sensors(VelocitySource v, double noise_std = 0.0, long counts = 14400) {
  SensorConfig c;
  c.encoder_counts = counts;
  c.noise_std = noise_std;
  c.noise_seed = 7;
  c.velocity = v;
  c.velocity_cutoff_hz = 20.0;  // the rig's default (scenario.cpp)
  return c;
}

}  // namespace pamctl::testing
