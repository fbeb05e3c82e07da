#include "pamctl/control/smc.hpp"

#include <stdexcept>

namespace pamctl {

SlidingModeController::SlidingModeController(const SmcConfig& c, std::unique_ptr<RigidArm> estimate)
    : Controller(c.lambda), c_(c), est_(std::move(estimate)) {
  if (!est_) throw std::invalid_argument("smc: no estimated model");
  const auto n = static_cast<Eigen::Index>(est_->dof());
  if (c_.lambda.size() != n || c_.A.size() != n || c_.K.size() != n || c_.phi.size() != n)
    throw std::invalid_argument("smc: lambda, A, K and boundary_layer need one entry per joint (" + std::to_string(n) +
                                ")");
  if ((c_.lambda.array() <= 0).any()) throw std::invalid_argument("smc: lambda must be > 0");
  if ((c_.A.array() < 0).any() || (c_.K.array() < 0).any()) throw std::invalid_argument("smc: A and K must be >= 0");
  if (c_.switching == Switching::Saturation && (c_.phi.array() <= 0).any())
    throw std::invalid_argument("smc: boundary_layer must be > 0");
  for (auto* v : {&e_, &de_, &qr_dot_, &qr_ddot_, &sw_, &g_, &tmp_}) *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("qr_dot" + std::to_string(i + 1));
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("qr_ddot" + std::to_string(i + 1));
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("switch" + std::to_string(i + 1));
}

void SlidingModeController::reset(const Measurement& m, const ReferenceSample& r) {
  compute_surface(m, r, e_, de_);
  qr_dot_.setZero();
  qr_ddot_.setZero();
  sw_.setZero();
}

ControlStatus SlidingModeController::update(double /*t*/, const Measurement& m, const ReferenceSample& r,
                                            VecRef u) noexcept {
  compute_surface(m, r, e_, de_);
  qr_dot_ = r.dq - lambda_.cwiseProduct(e_);
  qr_ddot_ = r.ddq - lambda_.cwiseProduct(de_);
  est_->mass_matrix(m.q, M_);
  est_->coriolis_matrix(m.q, m.dq, C_);
  est_->gravity(m.q, g_);
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    const double si = s_[i];
    double sat;
    if (c_.switching == Switching::Sign) {
      sat = si > 0.0 ? 1.0 : (si < 0.0 ? -1.0 : 0.0);
    } else {
      const double x = si / c_.phi[i];
      sat = x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x);
    }
    sw_[i] = c_.K[i] * sat;
  }
  tmp_.noalias() = M_ * qr_ddot_;
  tmp_.noalias() += C_ * qr_dot_;
  tmp_ += g_;
  tmp_ -= c_.A.cwiseProduct(s_);
  tmp_ -= sw_;
  if (!tmp_.allFinite()) return ControlStatus::NonFinite;
  u = tmp_;
  return ControlStatus::Ok;
}

void SlidingModeController::internals(double* out) const noexcept {
  const auto n = qr_dot_.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    out[i] = qr_dot_[i];
    out[n + i] = qr_ddot_[i];
    out[2 * n + i] = sw_[i];
  }
}

}  // namespace pamctl
