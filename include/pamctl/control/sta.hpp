#pragma once
/// @file sta.hpp
/// Super-twisting sliding mode controller (Levant's second-order sliding mode), a comparator the
/// paper did not run: the field's standard answer to chattering. Not in the paper.
///
/// @system
///   inputs:  q, q̇ [rad, rad/s] (Measurement); q_d, q̇_d, q̈_d (ReferenceSample)
///   output:  τ [N m]
///   state:   v (one integral term per joint) [N m]
///   law:     e = q − q_d, s = ė + λ e, q̇_r = q̇_d − λ e, q̈_r = q̈_d − λ ė    (the SMC's surface, eq 7–8)
///            τ = M̂ q̈_r + Ĉ1 q̇_r + Ĝ − A s − k1 |s|^½ sgn(s) + v              (per joint)
///            v̇ = −k2 sgn(s)                                                   (per joint)
///   The model part is the SMC's equivalent control (eq 10) with the same estimated two-link
///   model; the discontinuity sgn(s) is only under the integral, so τ is continuous in time
///   (no boundary layer is needed to avoid chattering). v is integrated by forward Euler at the
///   control period dt (v_{k+1} = v_k − dt k2 sgn(s_k), the same zero-order hold as τ), held
///   while adaptation is frozen (actuator saturated or a fault active: conditional
///   integration), and clamped to |v| ≤ v_max.
/// @endsystem
///
/// Sufficient conditions (Levant 1993; Moreno & Osorio 2012, the Lyapunov proof): for the
/// scalar channel ṡ = u + d with a perturbation of bounded rate |ḋ| ≤ L, s = ṡ = 0 is reached
/// in finite time when k2 > L and k1² ≥ 4 L (k2 + L) / (k2 − L) (Levant's form; a common
/// simpler choice is k1 = 1.5 √L, k2 = 1.1 L). Here the channel is M(q) ṡ = τ − τ_model + Δ
/// (Δ: what the estimated model misses), i.e. ṡ = M⁻¹ (u_sta + Δ): the conditions hold per
/// joint for the perturbation rate seen through the input gain M⁻¹, whose bounds the user must
/// know (here: the paper's M̂ = 1.5 M). The defaults below come from a 20-point sweep on
/// paper-steps (scripts/sweep-sta.sh; docs/paper.md, after Table 2), not from the bound, which for the step
/// transients of q̈_d is very conservative.

#include <memory>

#include "pamctl/control/controller.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

struct StaConfig {
  Eigen::VectorXd lambda = Eigen::Vector2d(2.0, 2.0);   ///< λ [1/s], the SMC's
  Eigen::VectorXd A = Eigen::Vector2d(1.0, 1.0);        ///< linear surface feedback [N m s/rad], the SMC's
  Eigen::VectorXd k1 = Eigen::Vector2d(10.0, 5.0);      ///< proportional twisting gain [N m/(rad/s)^½]
  Eigen::VectorXd k2 = Eigen::Vector2d(100.0, 50.0);    ///< integral gain [N m/s]
  Eigen::VectorXd v_max = Eigen::Vector2d(50.0, 25.0);  ///< bound of the integral term [N m]
  TwoLinkParams estimate{1.5, 3.0, 1.0, false, 9.81};   ///< the SMC's estimated model (SPEC §2)
};

void visit_params(ParamVisitor& v, StaConfig& c);  ///< params.hpp
/// The defaults on a plant type ("two-link", "serial", "pam-rig"), with where they come from.
[[nodiscard]] StaConfig sta_defaults(std::string_view plant);

class SuperTwistingController final : public Controller {
 public:
  /// Throws ParamError (std::invalid_argument) naming the offending key.
  SuperTwistingController(const StaConfig& c, std::unique_ptr<RigidArm> estimate);
  [[nodiscard]] std::string_view name() const noexcept override { return "sta"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  /// Per joint: v (integral term), twist (−k1 |s|^½ sgn s + v).
  void internals(double* out) const noexcept override;

 private:
  StaConfig c_;
  std::unique_ptr<RigidArm> est_;
  Eigen::VectorXd e_, de_, qr_dot_, qr_ddot_, g_, v_, twist_, tau_;
  Eigen::MatrixXd M_, C_;
};

}  // namespace pamctl
