/// @file tsmc.cpp
/// A terminal sliding mode controller as a pamctl plug-in (docs/own-law-cpp.md): the whole
/// plug-in is this file. Built against the installed pamctl (CMakeLists.txt beside it) it gives
/// libpamctl_tsmc.so; `pamctl run paper-steps --plugin ./libpamctl_tsmc.so --controller tsmc`.
///
/// @system
///   inputs:  q, q̇ [rad, rad/s] (Measurement); q_d, q̇_d, q̈_d (ReferenceSample)
///   output:  τ [N m]
///   law:     e = q − q_d, sig(e)^γ = |e|^γ sgn(e) (0 < γ = p/q ≤ 1),
///            s = ė + β sig(e)^γ                                (terminal sliding surface)
///            q̇_r = q̇_d − β sig(e)^γ,  q̈_r = q̈_d − β γ max(|e|, e_floor)^(γ−1) ė
///            τ = M̂ q̈_r + Ĉ1 q̇_r + Ĝ − A s − K sat(s/Φ)
///   On s = 0 the error reaches zero in finite time (ė = −β sig(e)^γ; Man, Paplinski & Wu,
///   IEEE TAC 39(12), 1994, for rigid manipulators) where the linear surface (γ = 1, the built-in
///   smc) converges exponentially. The derivative of |e|^γ is unbounded at e = 0 (TSM's
///   singularity): q̈_r evaluates it at max(|e|, e_floor). The boundary layer Φ replaces sgn(s)
///   by sat(s/Φ) (no chattering); M̂, Ĉ1, Ĝ are an estimated two-link model (1.5 × the paper's arm).
/// @endsystem

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "pamctl/control/plugin.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/params.hpp"

namespace {  // internal linkage: nothing of the law can clash with pamctl's or another plug-in's symbols

using namespace pamctl;

struct TsmcConfig {
  Eigen::VectorXd beta = Eigen::Vector2d(2.0, 2.0);       ///< β [rad^(1−γ)/s]
  Eigen::VectorXd gamma = Eigen::Vector2d(0.7, 0.7);      ///< γ = p/q (odd p < q)
  Eigen::VectorXd A = Eigen::Vector2d(1.0, 1.0);          ///< [N m s/rad]
  Eigen::VectorXd K = Eigen::Vector2d(45.0, 21.0);        ///< [N m]
  Eigen::VectorXd phi = Eigen::Vector2d(0.05, 0.05);      ///< boundary layer Φ [rad/s]
  Eigen::VectorXd e_floor = Eigen::Vector2d(1e-3, 1e-3);  ///< [rad]
  TwoLinkParams estimate{1.5, 3.0, 1.0, false, 9.81};     ///< the estimated model (the built-in smc's)
};

// Every parameter once, with its unit and range: the scenario reader, `pamctl controllers tsmc`,
// `tune` and the constructor's check all read this.
void visit_params(ParamVisitor& v, TsmcConfig& c) {
  v.joint_vector({"beta", "rad^(1-gamma)/s", "surface gain: s = de + beta sig(e)^gamma", Range::positive()}, c.beta);
  v.joint_vector({"gamma", "", "surface exponent p/q (1 = the linear surface of smc)", Range{0.0, 1.0, true, false}},
                 c.gamma);
  v.joint_vector({"A", "N m s/rad", "linear surface feedback -A s", Range::non_negative()}, c.A);
  v.joint_vector({"K", "N m", "switching gain -K sat(s/boundary_layer)", Range::non_negative()}, c.K);
  v.joint_vector({"boundary_layer", "rad/s", "boundary layer width Phi of sat(s/Phi)", Range::positive()}, c.phi);
  v.joint_vector({"e_floor", "rad", "|e| below which d/dt sig(e)^gamma is evaluated at e_floor (TSM's singularity)",
                  Range::positive()},
                 c.e_floor);
  v.begin_section("estimate", "the estimated two-link model of the equivalent control");
  visit_params(v, c.estimate);
  v.end_section();
}

TsmcConfig tsmc_defaults(std::string_view plant) {
  TsmcConfig c;
  if (plant == "pam-rig") {  // the built-in smc's rig values (its tuning), the estimate scaled by 1/20
    c.estimate = TwoLinkParams{0.075, 0.15, 0.25, false, 9.81};
    c.beta = Eigen::Vector2d::Constant(8.5);  // ≈ smc's λ = 20.79 at |e| = 0.05 rad with γ = 0.7
    c.K = Eigen::Vector2d::Constant(0.8389);
    c.A = Eigen::Vector2d::Constant(0.5418);
    c.phi = Eigen::Vector2d::Constant(0.8521);
  }
  return c;
}

class Tsmc final : public PluginLaw<Tsmc> {
 public:
  Tsmc(const TsmcConfig& c, std::unique_ptr<RigidArm> estimate) : PluginLaw(c.beta), c_(c), est_(std::move(estimate)) {
    const auto n = static_cast<Eigen::Index>(est_->dof());
    check_declared(c_, "tsmc", static_cast<std::size_t>(n));  // sizes and ranges as declared
    for (auto* v : {&qr_dot_, &qr_ddot_, &sw_, &g_, &tau_}) *v = Eigen::VectorXd::Zero(n);
    M_ = Eigen::MatrixXd::Zero(n, n);
    C_ = Eigen::MatrixXd::Zero(n, n);
    for (const char* what : {"qr_dot", "qr_ddot", "switch"})
      for (Eigen::Index i = 0; i < n; ++i) internal_names_.push_back(what + std::to_string(i + 1));
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "tsmc"; }

  void on_reset(const Measurement& /*m*/, const ReferenceSample& /*r*/) {
    s_.setZero();
    qr_dot_.setZero();
    qr_ddot_.setZero();
    sw_.setZero();
  }

  // The real-time path: no allocation (every vector is sized in the constructor), no I/O, no throw.
  ControlStatus on_update(double /*t*/, double /*dt*/, const Measurement& m, const ReferenceSample& r, VecRef u) {
    for (Eigen::Index i = 0; i < s_.size(); ++i) {
      const double e = m.q[i] - r.q[i], de = m.dq[i] - r.dq[i];
      const double a = std::abs(e), g = c_.gamma[i], b = c_.beta[i];
      const double sig = std::copysign(std::pow(a, g), e);  // sig(e)^γ
      s_[i] = de + b * sig;
      qr_dot_[i] = r.dq[i] - b * sig;
      qr_ddot_[i] = r.ddq[i] - b * g * std::pow(std::max(a, c_.e_floor[i]), g - 1.0) * de;
      const double x = s_[i] / c_.phi[i];
      sw_[i] = c_.K[i] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
    }
    reference_torque(*est_, m.q, m.dq, qr_dot_, qr_ddot_, M_, C_, g_, tau_);
    tau_ -= c_.A.cwiseProduct(s_);
    tau_ -= sw_;
    if (!tau_.allFinite()) return ControlStatus::NonFinite;
    u = tau_;
    return ControlStatus::Ok;
  }

  void internals(double* out) const noexcept override {
    const auto n = s_.size();
    for (Eigen::Index i = 0; i < n; ++i) {
      out[i] = qr_dot_[i];
      out[n + i] = qr_ddot_[i];
      out[2 * n + i] = sw_[i];
    }
  }

 private:
  TsmcConfig c_;
  std::unique_ptr<RigidArm> est_;
  Eigen::VectorXd qr_dot_, qr_ddot_, sw_, g_, tau_;
  Eigen::MatrixXd M_, C_;
};

}  // namespace

// The plug-in's rows: one law. A Law constructed from (Config, unique_ptr<RigidArm>) gets the
// TwoLinkArm of Config::estimate and runs on the two-link and PAM-rig plants (registry.hpp).
PAMCTL_PLUGIN(pamctl::plugin_row<Tsmc, TsmcConfig>(
    "tsmc", {.summary = "terminal sliding mode: s = de + beta sig(e)^gamma, boundary layer (plug-in example)",
             .defaults = tsmc_defaults}));
