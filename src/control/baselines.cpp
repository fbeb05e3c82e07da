#include "pamctl/control/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pamctl {

PidController::PidController(const PidConfig& c) : Controller(static_cast<std::size_t>(c.Kp.size()), {}), c_(c) {
  const Eigen::Index n = c_.Kp.size();
  if (n < 1) throw std::invalid_argument("pid: needs at least one joint (Kp is empty)");
  check_declared(c_, "pid", static_cast<std::size_t>(n));  // sizes and ranges as visit_params declares them
  for (auto* v : {&e_, &de_, &integ_, &dfilt_, &e_prev_, &u_}) *v = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("integral" + std::to_string(i + 1));
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("deriv" + std::to_string(i + 1));
}

void PidController::reset(const Measurement& m, const ReferenceSample& r) {
  compute_errors(m, r, e_, de_);
  integ_.setZero();
  dfilt_.setZero();
  e_prev_ = e_;
  started_ = false;
}

ControlStatus PidController::update(double /*t*/, double dt_period, const Measurement& m, const ReferenceSample& r,
                                    VecRef u) noexcept {
  compute_errors(m, r, e_, de_);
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
    : Controller(estimate ? estimate->dof() : 0, {}), c_(c), est_(std::move(estimate)) {
  if (!est_) throw std::invalid_argument("ctc: no estimated model");
  const auto n = static_cast<Eigen::Index>(est_->dof());
  check_declared(c_, "ctc", static_cast<std::size_t>(n));  // sizes and ranges as visit_params declares them
  for (auto* v : {&e_, &de_, &v_, &g_, &tmp_}) *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
}

void ComputedTorqueController::reset(const Measurement& m, const ReferenceSample& r) { compute_errors(m, r, e_, de_); }

ControlStatus ComputedTorqueController::update(double, double, const Measurement& m, const ReferenceSample& r,
                                               VecRef u) noexcept {
  compute_errors(m, r, e_, de_);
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

void visit_params(ParamVisitor& v, PidConfig& c) {
  v.joint_vector({"Kp", "N m/rad", "proportional gain", Range::non_negative()}, c.Kp);
  v.joint_vector({"Ki", "N m/(rad s)", "integral gain (conditional integration anti-windup)", Range::non_negative()},
                 c.Ki);
  v.joint_vector({"Kd", "N m s/rad", "derivative gain", Range::non_negative()}, c.Kd);
  v.choice({"derivative", "", "velocity: D = de from the measured velocity; filtered-difference: filtered de/dt of e"},
           c.derivative,
           {{"velocity", PidDerivative::Velocity}, {"filtered-difference", PidDerivative::FilteredDifference}});
  v.number({"Tf", "s", "time constant of the derivative filter (filtered-difference)", Range::positive()}, c.Tf);
  v.joint_vector({"u_max", "N m", "output limit |tau| <= u_max", Range::positive()}, c.u_max);
}

PidConfig pid_defaults(std::string_view plant) {
  PidConfig c;  // chosen by hand for paper-steps when the baseline was added (no sweep recorded)
  if (plant == "pam-rig") {
    // Provenance: `pamctl tune scenarios/tuning/rig-pid.yaml` (issue 20; CMA-ES, 150
    // evaluations, per joint), 4 significant digits; better than the earlier paper gains / 20 on
    // the tuning and the held-out cases (docs/tuning.md "Used on ourselves").
    c.Kp = Eigen::Vector2d(34.69, 28.79);
    c.Ki = Eigen::Vector2d(28.02, 0.976);
    c.Kd = Eigen::Vector2d(6.165, 0.2789);
    c.u_max = Eigen::Vector2d::Constant(9.0);  // about what a muscle pair delivers at 4 bar
  }
  return c;
}

void visit_params(ParamVisitor& v, CtcConfig& c) {
  v.joint_vector({"Kp", "1/s^2", "position gain (omega^2)", Range::non_negative()}, c.Kp);
  v.joint_vector({"Kd", "1/s", "velocity gain (2 zeta omega)", Range::non_negative()}, c.Kd);
  v.begin_section("estimate", "the estimated two-link model M, C1, G (paper eq 41-44 with estimated P1, P2)");
  visit_params(v, c.estimate);
  v.end_section();
}

CtcConfig ctc_defaults(std::string_view plant) {
  CtcConfig c;  // omega = 4 rad/s, zeta = 1
  if (plant == "pam-rig") {
    c.estimate = TwoLinkParams{0.075, 0.15, 0.25, false, 9.81};  // 1.5 x the rig's arm, as the paper's
    // omega = 30 rad/s, zeta = 1. A 16-point sweep on the nominal rig (Kp in {100, 400, 900, 1600},
    // Kd in {20, 40, 60, 80}): 900 / 60 gives 0.0098 / 0.021 rad RMSE and its Kd neighbours 40 and
    // 80 stay below 0.021 / 0.041, while Kp = 1600 needs Kd = 80 not to ring; omega = 10 (100 / 20)
    // gave 0.082 / 0.18.
    c.Kp = Eigen::Vector2d::Constant(900.0);
    c.Kd = Eigen::Vector2d::Constant(60.0);
  }
  return c;
}

}  // namespace pamctl
