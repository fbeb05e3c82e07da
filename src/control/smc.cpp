#include "pamctl/control/smc.hpp"

#include <cmath>
#include <stdexcept>

#include "pamctl/model/rigid_arm.hpp"

namespace pamctl {

SlidingModeController::SlidingModeController(const SmcConfig& c, std::unique_ptr<RigidArm> estimate)
    : Controller(c.lambda), c_(c), est_(std::move(estimate)) {
  if (!est_) throw std::invalid_argument("smc: no estimated model");
  const auto n = static_cast<Eigen::Index>(est_->dof());
  check_declared(c_, "smc", static_cast<std::size_t>(n));  // sizes and ranges as visit_params declares them
  for (auto* v : {&e_, &de_, &qr_dot_, &qr_ddot_, &sw_, &g_, &tmp_}) *v = Eigen::VectorXd::Zero(n);
  M_ = Eigen::MatrixXd::Zero(n, n);
  C_ = Eigen::MatrixXd::Zero(n, n);
  two_link_ = dynamic_cast<const TwoLinkArm*>(est_.get());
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

ControlStatus SlidingModeController::update_two_link(const Measurement& m, const ReferenceSample& r,
                                                     VecRef u) noexcept {
  // The general path below written out for 2 joints in scalars, same operations.
  const double l1 = lambda_[0], l2 = lambda_[1];
  const double e1 = m.q[0] - r.q[0], e2 = m.q[1] - r.q[1];
  const double de1 = m.dq[0] - r.dq[0], de2 = m.dq[1] - r.dq[1];
  const double s1 = de1 + l1 * e1, s2 = de2 + l2 * e2;
  const double v1 = r.dq[0] - l1 * e1, v2 = r.dq[1] - l2 * e2;      // q̇_r
  const double a1 = r.ddq[0] - l1 * de1, a2 = r.ddq[1] - l2 * de2;  // q̈_r
  const Eigen::Vector2d t = two_link_->mass_coriolis_product(m.q[0], m.q[1], m.dq[0], m.dq[1], a1, a2, v1, v2);
  double w1, w2;  // K sat(s/Φ) or K sgn(s)
  if (c_.switching == Switching::Sign) {
    w1 = c_.K[0] * (s1 > 0.0 ? 1.0 : (s1 < 0.0 ? -1.0 : 0.0));
    w2 = c_.K[1] * (s2 > 0.0 ? 1.0 : (s2 < 0.0 ? -1.0 : 0.0));
  } else {
    const double x1 = s1 / c_.phi[0], x2 = s2 / c_.phi[1];
    w1 = c_.K[0] * (x1 > 1.0 ? 1.0 : (x1 < -1.0 ? -1.0 : x1));
    w2 = c_.K[1] * (x2 > 1.0 ? 1.0 : (x2 < -1.0 ? -1.0 : x2));
  }
  const double u1 = t[0] - c_.A[0] * s1 - w1, u2 = t[1] - c_.A[1] * s2 - w2;
  s_[0] = s1;
  s_[1] = s2;
  qr_dot_[0] = v1;
  qr_dot_[1] = v2;
  qr_ddot_[0] = a1;
  qr_ddot_[1] = a2;
  sw_[0] = w1;
  sw_[1] = w2;
  if (!std::isfinite(u1) || !std::isfinite(u2)) return ControlStatus::NonFinite;
  u[0] = u1;
  u[1] = u2;
  return ControlStatus::Ok;
}

ControlStatus SlidingModeController::update(double /*t*/, double /*dt*/, const Measurement& m, const ReferenceSample& r,
                                            VecRef u) noexcept {
  if (two_link_ != nullptr) return update_two_link(m, r, u);
  compute_surface(m, r, e_, de_);
  qr_dot_ = r.dq - lambda_.cwiseProduct(e_);
  qr_ddot_ = r.ddq - lambda_.cwiseProduct(de_);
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
  reference_torque(*est_, m.q, m.dq, qr_dot_, qr_ddot_, M_, C_, g_, tmp_);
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

void visit_params(ParamVisitor& v, SmcConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e (eq 8)", Range::positive()}, c.lambda);
  v.joint_vector({"A", "N m s/rad", "linear surface feedback -A s (eq 10)", Range::non_negative()}, c.A);
  v.joint_vector(
      {"K", "N m", "switching gain -K sgn(s) (eq 10; must exceed the uncertainty bound, eq 15)", Range::non_negative()},
      c.K);
  v.choice({"switching", "", "sign: sgn(s) (eq 10, chatters); saturation: sat(s/boundary_layer) (eq 19)"}, c.switching,
           {{"sign", Switching::Sign}, {"saturation", Switching::Saturation}});
  v.joint_vector({"boundary_layer", "rad/s", "boundary layer width Phi of sat(s/Phi) (eq 19)", Range::positive()},
                 c.phi);
  v.begin_section("estimate",
                  "the estimated two-link model of the equivalent control (paper eq 41-44 with estimated P1, P2)");
  visit_params(v, c.estimate);
  v.end_section();
}

SmcConfig smc_defaults(std::string_view plant) {
  SmcConfig c;  // the paper's gains (SPEC 4): lambda = 2, A = 1, K = (45, 21), Phi = 0.05
  if (plant == "pam-rig") {
    // The rig's arm is the paper's scaled by 1/20, and so is the estimate (1.5 x the true arm).
    c.estimate = TwoLinkParams{0.075, 0.15, 0.25, false, 9.81};
    // The paper's lambda = 2 is too slow against the rig's hysteresis, and its Phi = 0.05 rad/s
    // chatters on the encoder-difference velocity. Provenance: `pamctl tune
    // scenarios/tuning/rig-smc.yaml` (issue 20; CMA-ES, 150 evaluations, worst of three rig cases),
    // 4 significant digits; worst-case objective 0.0654 -> 0.0542 on the tuning cases and
    // 0.0894 -> 0.0698 on the held-out ones against the earlier hand-swept set (lambda = 20,
    // K = 2, A = 0.5, Phi = 2 from a 96-point sweep; docs/tuning.md "Used on ourselves").
    c.lambda = Eigen::Vector2d::Constant(20.79);
    c.K = Eigen::Vector2d::Constant(0.8389);
    c.A = Eigen::Vector2d::Constant(0.5418);
    c.phi = Eigen::Vector2d::Constant(0.8521);
  }
  return c;
}

}  // namespace pamctl
