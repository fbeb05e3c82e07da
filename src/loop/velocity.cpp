#include "pamctl/loop/velocity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace pamctl {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kLevantLambda1 = 1.5, kLevantLambda0 = 1.1;  // Levant 2003, n = 1
constexpr double kKalmanInitialVelocityVariance = 1.0;        // P0[1][1] [rad²/s²]
double sign(double e) noexcept { return e > 0.0 ? 1.0 : e < 0.0 ? -1.0 : 0.0; }
bool positive_finite(double v) noexcept { return v > 0.0 && std::isfinite(v); }
}  // namespace

const char* velocity_source_name(VelocitySource s) noexcept {
  switch (s) {
    case VelocitySource::True:
      return "true";
    case VelocitySource::Difference:
      return "difference";
    case VelocitySource::Levant:
      return "levant";
    case VelocitySource::Kalman:
      return "kalman";
  }
  return "difference";
}

VelocityEstimator::VelocityEstimator(std::size_t joints, VelocitySource source, double cutoff_hz, double period,
                                     const VelocityOptions& options)
    : source_(source),
      period_(period),
      alpha_(1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * period)),
      options_(options),
      q_prev_(joints, 0.0),
      dq_est_(joints, 0.0),
      joints_(joints) {
  if (!(period > 0.0) || !(cutoff_hz > 0.0))
    throw std::invalid_argument("VelocityEstimator: period and cutoff must be > 0");
  if (source == VelocitySource::Levant && !positive_finite(options.lipschitz))
    throw std::invalid_argument("VelocityEstimator: the Levant differentiator needs a finite Lipschitz bound L > 0");
  if (source == VelocitySource::Kalman &&
      (!positive_finite(options.process_noise) || !(options.measurement_variance >= 0.0) ||
       !std::isfinite(options.measurement_variance)))
    throw std::invalid_argument(
        "VelocityEstimator: the Kalman filter needs a finite process noise > 0 and measurement variance >= 0");
  const double T = period, qa = options.process_noise;
  q00_ = qa * T * T * T / 3.0;
  q01_ = qa * T * T / 2.0;
  q11_ = qa * T;
}

void VelocityEstimator::reset() noexcept {
  first_ = true;
  std::fill(q_prev_.begin(), q_prev_.end(), 0.0);
  std::fill(dq_est_.begin(), dq_est_.end(), 0.0);
  std::fill(joints_.begin(), joints_.end(), Joint{});
}

void VelocityEstimator::update_levant(double q, double& dq, Joint& j) const noexcept {
  if (!j.started) {
    if (!std::isfinite(q)) {
      dq = kNaN;
      return;
    }
    j = Joint{q, dq, 0.0, 0.0, 0.0, true};
  }
  if (!std::isfinite(q)) {  // no reading: z0 moves on at the held z1
    j.x0 += period_ * j.x1;
    dq = kNaN;
    return;
  }
  const double L = options_.lipschitz, e = j.x0 - q, s = sign(e);
  const double z1 = j.x1;
  j.x0 += period_ * (z1 - kLevantLambda1 * std::sqrt(L * std::abs(e)) * s);
  j.x1 = z1 - period_ * kLevantLambda0 * L * s;
  dq = j.x1;
}

void VelocityEstimator::update_kalman(double q, double& dq, Joint& j) const noexcept {
  if (!j.started) {
    if (!std::isfinite(q)) {
      dq = kNaN;
      return;
    }
    j = Joint{q, dq, options_.measurement_variance, 0.0, kKalmanInitialVelocityVariance, true};
    return;  // dq: the velocity handed in
  }
  const double T = period_;
  // predict: x = F x, P = F P Fᵀ + Q
  j.x0 += T * j.x1;
  const double p00 = j.p00 + 2.0 * T * j.p01 + T * T * j.p11 + q00_;
  const double p01 = j.p01 + T * j.p11 + q01_;
  const double p11 = j.p11 + q11_;
  if (!std::isfinite(q)) {
    j.p00 = p00;
    j.p01 = p01;
    j.p11 = p11;
    dq = kNaN;
    return;
  }
  // correct: K = P Hᵀ / S, S = p00 + R
  const double S = p00 + options_.measurement_variance;
  const double k0 = p00 / S, k1 = p01 / S, innovation = q - j.x0;
  j.x0 += k0 * innovation;
  j.x1 += k1 * innovation;
  j.p00 = (1.0 - k0) * p00;
  j.p01 = (1.0 - k0) * p01;
  j.p11 = p11 - k1 * p01;
  dq = j.x1;
}

void VelocityEstimator::update(Eigen::Ref<const Eigen::VectorXd> q_in, Eigen::Ref<Eigen::VectorXd> dq_io) noexcept {
  if (source_ == VelocitySource::Levant || source_ == VelocitySource::Kalman) {
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      double dq = dq_io[idx(i)];
      if (source_ == VelocitySource::Levant)
        update_levant(q_in[idx(i)], dq, joints_[i]);
      else
        update_kalman(q_in[idx(i)], dq, joints_[i]);
      dq_io[idx(i)] = dq;
    }
    first_ = false;
    return;
  }
  for (std::size_t i = 0; i < q_prev_.size(); ++i) {
    const double q = q_in[idx(i)];
    double dq = dq_io[idx(i)];
    if (source_ == VelocitySource::Difference) {
      if (first_) {
        dq_est_[i] = dq;
      } else if (std::isfinite(q) && std::isfinite(q_prev_[i])) {
        dq_est_[i] += alpha_ * ((q - q_prev_[i]) / period_ - dq_est_[i]);
      }
      dq = std::isfinite(q) ? dq_est_[i] : kNaN;
    } else if (!std::isfinite(q)) {
      dq = kNaN;
    }
    q_prev_[i] = std::isfinite(q) ? q : q_prev_[i];
    dq_io[idx(i)] = dq;
  }
  first_ = false;
}

}  // namespace pamctl
