/// @file sta.cpp
/// The super-twisting law (include/pamctl/control/sta.hpp states it), its parameters and
/// defaults.

#include "pamctl/control/sta.hpp"

#include <algorithm>
#include <cmath>

namespace pamctl {

namespace {
constexpr double sgn(double x) noexcept { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
}  // namespace

SuperTwistingController::SuperTwistingController(const StaConfig& c, std::unique_ptr<RigidArm> estimate)
    : Controller(c.lambda), c_(c), est_(std::move(estimate)) {
  if (!est_) throw ParamError("estimate", "sta: no estimated model");
  const auto n = static_cast<Eigen::Index>(est_->dof());
  check_declared(c_, "sta", static_cast<std::size_t>(n));  // sizes and ranges as visit_params declares them
  for (auto* v : {&e_, &de_, &qr_dot_, &qr_ddot_, &g_, &v_, &twist_, &tau_}) *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("v" + std::to_string(i + 1));
  for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back("twist" + std::to_string(i + 1));
}

void SuperTwistingController::reset(const Measurement& m, const ReferenceSample& r) {
  compute_surface(m, r, e_, de_);
  v_.setZero();
  twist_.setZero();
}

ControlStatus SuperTwistingController::update(double /*t*/, double dt, const Measurement& m, const ReferenceSample& r,
                                              VecRef u) noexcept {
  // Surface and reference velocities (eq 7-8), as the SMC's.
  compute_surface(m, r, e_, de_);
  qr_dot_ = r.dq - lambda_.cwiseProduct(e_);
  qr_ddot_ = r.ddq - lambda_.cwiseProduct(de_);
  // Model part: the SMC's equivalent control M̂ q̈_r + Ĉ1 q̇_r + Ĝ (eq 10).
  reference_torque(*est_, m.q, m.dq, qr_dot_, qr_ddot_, M_, C_, g_, tau_);
  // Super-twisting part, per joint: −k1 |s|^½ sgn(s) + v, then v̇ = −k2 sgn(s) over the period.
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    const double si = s_[i];
    twist_[i] = -c_.k1[i] * std::sqrt(std::abs(si)) * sgn(si) + v_[i];
    tau_[i] += -c_.A[i] * si + twist_[i];
    if (!adaptation_frozen()) v_[i] = std::clamp(v_[i] - dt * c_.k2[i] * sgn(si), -c_.v_max[i], c_.v_max[i]);
  }
  if (!tau_.allFinite()) return ControlStatus::NonFinite;
  u = tau_;
  return ControlStatus::Ok;
}

void SuperTwistingController::internals(double* out) const noexcept {
  const auto n = v_.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    out[i] = v_[i];
    out[n + i] = twist_[i];
  }
}

void visit_params(ParamVisitor& v, StaConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e (eq 8, the SMC's)", Range::positive()}, c.lambda);
  v.joint_vector({"A", "N m s/rad", "linear surface feedback -A s (as the SMC's eq 10)", Range::non_negative()}, c.A);
  v.joint_vector({"k1", "N m/(rad/s)^0.5", "twisting gain: -k1 |s|^0.5 sgn(s) (Levant: k1^2 >= 4L(k2+L)/(k2-L))",
                  Range::non_negative()},
                 c.k1);
  v.joint_vector({"k2", "N m/s", "integral gain: dv/dt = -k2 sgn(s) (Levant: k2 > L, L the bound of |dd/dt|)",
                  Range::non_negative()},
                 c.k2);
  v.joint_vector({"v_max", "N m", "bound of the integral term |v| <= v_max", Range::non_negative()}, c.v_max);
  v.begin_section("estimate",
                  "the estimated two-link model of the equivalent control (paper eq 41-44 with estimated P1, P2)");
  visit_params(v, c.estimate);
  v.end_section();
}

StaConfig sta_defaults(std::string_view plant) {
  StaConfig c;
  if (plant == "pam-rig") {
    // The rig's arm is the paper's scaled by 1/20: so are the estimate and v_max. lambda, A, k1
    // and k2: provenance `pamctl tune scenarios/tuning/rig-sta.yaml` (issue 20; CMA-ES, 150
    // evaluations), 4 significant digits; better than the earlier scaled set (lambda = 20,
    // A = 0.5, k1, k2 = paper / 20) on the tuning and the held-out cases (docs/tuning.md).
    c.estimate = TwoLinkParams{0.075, 0.15, 0.25, false, 9.81};
    c.lambda = Eigen::Vector2d::Constant(7.788);
    c.A = Eigen::Vector2d::Constant(0.2881);
    c.k1 = Eigen::Vector2d(1.059, 0.02861);
    c.k2 = Eigen::Vector2d(8.343, 4.817);
    c.v_max *= 1.0 / 20.0;
  }
  return c;
}

}  // namespace pamctl
