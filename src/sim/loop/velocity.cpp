#include "pamctl/loop/velocity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace pamctl {

VelocityEstimator::VelocityEstimator(std::size_t joints, VelocitySource source, double cutoff_hz, double period)
    : source_(source),
      period_(period),
      alpha_(1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * period)),
      q_prev_(joints, 0.0),
      dq_est_(joints, 0.0) {
  if (!(period > 0.0) || !(cutoff_hz > 0.0))
    throw std::invalid_argument("VelocityEstimator: period and cutoff must be > 0");
}

void VelocityEstimator::reset() noexcept {
  first_ = true;
  std::fill(q_prev_.begin(), q_prev_.end(), 0.0);
  std::fill(dq_est_.begin(), dq_est_.end(), 0.0);
}

void VelocityEstimator::update(Eigen::Ref<const Eigen::VectorXd> q_in, Eigen::Ref<Eigen::VectorXd> dq_io) noexcept {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < q_prev_.size(); ++i) {
    const double q = q_in[idx(i)];
    double dq = dq_io[idx(i)];
    if (source_ == VelocitySource::Difference) {
      if (first_) {
        dq_est_[i] = dq;
      } else if (std::isfinite(q) && std::isfinite(q_prev_[i])) {
        dq_est_[i] += alpha_ * ((q - q_prev_[i]) / period_ - dq_est_[i]);
      }
      dq = std::isfinite(q) ? dq_est_[i] : nan;
    } else if (!std::isfinite(q)) {
      dq = nan;
    }
    q_prev_[i] = std::isfinite(q) ? q : q_prev_[i];
    dq_io[idx(i)] = dq;
  }
  first_ = false;
}

}  // namespace pamctl
