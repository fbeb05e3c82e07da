#include "pamctl/control/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pamctl {

namespace {
void check_sizes(Eigen::Index n, std::initializer_list<const Eigen::VectorXd*> vs, const char* who) {
  for (const auto* v : vs)
    if (v->size() != n) throw std::invalid_argument(std::string(who) + ": every gain needs one entry per joint");
}
}  // namespace

PidController::PidController(const PidConfig& c) : Controller(c.lambda), c_(c) {
  const Eigen::Index n = c_.lambda.size();
  check_sizes(n, {&c_.Kp, &c_.Ki, &c_.Kd, &c_.u_max}, "pid");
  if ((c_.Kp.array() < 0).any() || (c_.Ki.array() < 0).any() || (c_.Kd.array() < 0).any())
    throw std::invalid_argument("pid: gains must be >= 0");
  if ((c_.u_max.array() <= 0).any()) throw std::invalid_argument("pid: u_max must be > 0");
  if (!(c_.Tf > 0)) throw std::invalid_argument("pid: Tf must be > 0");
  for (auto* v : {&e_, &de_, &integ_, &dfilt_, &e_prev_, &u_}) *v = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("integral" + std::to_string(i + 1));
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("deriv" + std::to_string(i + 1));
}

void PidController::reset(const Measurement& m, const ReferenceSample& r) {
  compute_surface(m, r, e_, de_);
  integ_.setZero();
  dfilt_.setZero();
  e_prev_ = e_;
  started_ = false;
}

ControlStatus PidController::update(double /*t*/, double dt_period, const Measurement& m, const ReferenceSample& r,
                                    VecRef u) noexcept {
  compute_surface(m, r, e_, de_);
  const double dt = started_ ? dt_period : 0.0;  // the first sample neither integrates nor differences
  for (Eigen::Index i = 0; i < e_.size(); ++i) {
    double D = de_[i];
    if (c_.derivative == PidDerivative::FilteredDifference) {
      if (dt > 0) {
        const double raw = (e_[i] - e_prev_[i]) / dt;
        const double a = dt / (c_.Tf + dt);  // first-order low-pass, exact for a ZOH input
        dfilt_[i] += a * (raw - dfilt_[i]);
      }
      D = dfilt_[i];
    } else {
      dfilt_[i] = D;
    }
    // Trial integration; kept unless the output saturates in the direction e pushes it.
    const double integ_new = integ_[i] + e_[i] * dt;
    double v = -(c_.Kp[i] * e_[i] + c_.Ki[i] * integ_new + c_.Kd[i] * D);
    const double lim = c_.u_max[i];
    const bool sat_hi = v > lim, sat_lo = v < -lim;
    if (!((sat_hi && e_[i] < 0) || (sat_lo && e_[i] > 0))) integ_[i] = integ_new;
    v = -(c_.Kp[i] * e_[i] + c_.Ki[i] * integ_[i] + c_.Kd[i] * D);
    u_[i] = std::clamp(v, -lim, lim);
  }
  if (!u_.allFinite()) return ControlStatus::NonFinite;
  u = u_;
  e_prev_ = e_;
  started_ = true;
  return ControlStatus::Ok;
}

void PidController::internals(double* out) const noexcept {
  const Eigen::Index n = integ_.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    out[i] = integ_[i];
    out[n + i] = dfilt_[i];
  }
}

ComputedTorqueController::ComputedTorqueController(const CtcConfig& c, std::unique_ptr<RigidArm> estimate)
    : Controller(c.lambda), c_(c), est_(std::move(estimate)) {
  if (!est_) throw std::invalid_argument("ctc: no estimated model");
  const auto n = static_cast<Eigen::Index>(est_->dof());
  check_sizes(n, {&c_.Kp, &c_.Kd, &c_.lambda}, "ctc");
  if ((c_.Kp.array() < 0).any() || (c_.Kd.array() < 0).any()) throw std::invalid_argument("ctc: gains must be >= 0");
  for (auto* v : {&e_, &de_, &v_, &g_, &tmp_}) *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
}

void ComputedTorqueController::reset(const Measurement& m, const ReferenceSample& r) { compute_surface(m, r, e_, de_); }

ControlStatus ComputedTorqueController::update(double, double, const Measurement& m, const ReferenceSample& r,
                                               VecRef u) noexcept {
  compute_surface(m, r, e_, de_);
  v_ = r.ddq - c_.Kd.cwiseProduct(de_) - c_.Kp.cwiseProduct(e_);
  est_->mass_matrix(m.q, M_);
  est_->coriolis_matrix(m.q, m.dq, C_);
  est_->gravity(m.q, g_);
  tmp_.noalias() = M_ * v_;
  tmp_.noalias() += C_ * m.dq;
  tmp_ += g_;
  if (!tmp_.allFinite()) return ControlStatus::NonFinite;
  u = tmp_;
  return ControlStatus::Ok;
}

}  // namespace pamctl
