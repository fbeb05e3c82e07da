#pragma once
/// @file smc.hpp
/// Classical sliding mode controller (paper eq 7–19, SPEC §4).
///
/// @system
///   inputs:  q, q̇ [rad, rad/s] (Measurement); q_d, q̇_d, q̈_d (ReferenceSample)
///   output:  τ [N m]
///   state:   none (memoryless)
///   law:     e = q − q_d, s = ė + λ e, q̇_r = q̇_d − λ e, q̈_r = q̈_d − λ ė,
///            τ = M̂ q̈_r + Ĉ1 q̇_r − A s − K sgn(s)            (eq 10, switching = sign)
///            τ = M̂ q̈_r + Ĉ1 q̇_r − A s − K sat(s/Φ)          (eq 19, switching = saturation)
///            (+ Ĝ(q) when the estimated model has gravity)
///   The estimated model M̂, Ĉ1 is any RigidArm (the paper's: TwoLinkArm with p̂1 = 1.5, p̂2 = 3).
///   When it is a TwoLinkArm, update() takes a fixed-size scalar path (closed-form M̂ q̈_r + Ĉ1 q̇_r,
///   one sin/cos pair, no virtual calls, no dynamic-size temporaries); any other RigidArm goes
///   through the virtual interface. Both give the same τ to rounding (tests/control/test_smc.cpp).
/// @endsystem

#include <memory>

#include "pamctl/control/controller.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class Switching { Sign, Saturation };

struct SmcConfig {
  Eigen::VectorXd lambda = Eigen::Vector2d(2.0, 2.0);  ///< λ [1/s]
  Eigen::VectorXd A = Eigen::Vector2d(1.0, 1.0);       ///< A [N m s/rad]
  Eigen::VectorXd K = Eigen::Vector2d(45.0, 21.0);     ///< K [N m]
  Switching switching = Switching::Saturation;
  Eigen::VectorXd phi = Eigen::Vector2d(0.05, 0.05);  ///< boundary layer Φ [rad/s]
  /// The estimated model M̂, Ĉ1 (p̂1 = 1.5, p̂2 = 3: 1.5 × the true arm, SPEC §2), built by the
  /// registry's factory; the constructor itself takes any RigidArm.
  TwoLinkParams estimate{1.5, 3.0, 1.0, false, 9.81};
};

/// Every SMC parameter, declared once (params.hpp).
void visit_params(ParamVisitor& v, SmcConfig& c);
/// The defaults on a plant type ("two-link", "serial", "pam-rig"), with where they come from.
[[nodiscard]] SmcConfig smc_defaults(std::string_view plant);

class SlidingModeController final : public Controller {
 public:
  /// Throws std::invalid_argument on inconsistent sizes or non-positive gains.
  SlidingModeController(const SmcConfig& c, std::unique_ptr<RigidArm> estimate);
  [[nodiscard]] std::string_view name() const noexcept override { return "smc"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  [[nodiscard]] const SmcConfig& config() const noexcept { return c_; }
  [[nodiscard]] const RigidArm& estimate() const noexcept { return *est_; }
  /// True when update() uses the fixed-size two-link path (the estimate is a TwoLinkArm).
  [[nodiscard]] bool two_link_fast_path() const noexcept { return two_link_ != nullptr; }

 private:
  ControlStatus update_two_link(const Measurement& m, const ReferenceSample& r, VecRef u) noexcept;

  SmcConfig c_;
  std::unique_ptr<RigidArm> est_;
  const TwoLinkArm* two_link_ = nullptr;  ///< est_ as a TwoLinkArm, or null (general path)
  Eigen::VectorXd e_, de_, qr_dot_, qr_ddot_, sw_, g_, tmp_;
  Eigen::MatrixXd M_, C_;
};

}  // namespace pamctl
