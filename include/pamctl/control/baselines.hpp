#pragma once
/// @file baselines.hpp
/// The baselines a user tries first: PID and computed-torque control.
///
/// @system PidController
///   inputs:  q, q̇; q_d, q̇_d
///   output:  τ [N m], per joint, saturated to ±u_max
///   state:   integral of e, filtered derivative
///   law:     τ = −(K_p e + K_i ∫e dt + K_d D),  e = q − q_d,
///            D = ė = q̇ − q̇_d (derivative = velocity) or D = first-order filtered difference of e
///            with time constant T_f (derivative = filtered-difference);
///            anti-windup by conditional integration: the integral is frozen while τ is saturated
///            and e would drive it further into saturation.
/// @endsystem
///
/// @system ComputedTorqueController
///   inputs:  q, q̇; q_d, q̇_d, q̈_d
///   output:  τ [N m]
///   state:   none
///   law:     τ = M̂(q) (q̈_d − K_d ė − K_p e) + Ĉ1(q, q̇) q̇ + Ĝ(q)   (estimated model, as SMC's)
/// @endsystem

#include <memory>

#include "pamctl/control/controller.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class PidDerivative { Velocity, FilteredDifference };

struct PidConfig {
  Eigen::VectorXd Kp = Eigen::Vector2d(400.0, 200.0);  ///< [N m/rad]
  Eigen::VectorXd Ki = Eigen::Vector2d(200.0, 100.0);  ///< [N m/(rad s)]
  Eigen::VectorXd Kd = Eigen::Vector2d(60.0, 30.0);    ///< [N m s/rad]
  PidDerivative derivative = PidDerivative::Velocity;
  double Tf = 0.01;                                       ///< derivative filter time constant [s]
  Eigen::VectorXd u_max = Eigen::Vector2d(500.0, 500.0);  ///< torque limit [N m]
};

void visit_params(ParamVisitor& v, PidConfig& c);  ///< params.hpp
/// The defaults on a plant type ("two-link", "serial", "pam-rig"), with where they come from.
[[nodiscard]] PidConfig pid_defaults(std::string_view plant);

class PidController final : public Controller {
 public:
  explicit PidController(const PidConfig& c);
  [[nodiscard]] std::string_view name() const noexcept override { return "pid"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;

 private:
  PidConfig c_;
  Eigen::VectorXd e_, de_, integ_, dfilt_, e_prev_, u_;
  bool started_ = false;  ///< false until the first update after reset(): no integration, no difference
};

struct CtcConfig {
  Eigen::VectorXd Kp = Eigen::Vector2d(16.0, 16.0);  ///< [1/s²] (ω² with ω = 4 rad/s)
  Eigen::VectorXd Kd = Eigen::Vector2d(8.0, 8.0);    ///< [1/s] (2ζω, ζ = 1)
  /// The estimated model (as SMC's: 1.5 × the true arm), built by the registry's factory.
  TwoLinkParams estimate{1.5, 3.0, 1.0, false, 9.81};
};

void visit_params(ParamVisitor& v, CtcConfig& c);  ///< params.hpp
[[nodiscard]] CtcConfig ctc_defaults(std::string_view plant);

class ComputedTorqueController final : public Controller {
 public:
  ComputedTorqueController(const CtcConfig& c, std::unique_ptr<RigidArm> estimate);
  [[nodiscard]] std::string_view name() const noexcept override { return "ctc"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;

 private:
  CtcConfig c_;
  std::unique_ptr<RigidArm> est_;
  Eigen::VectorXd e_, de_, v_, g_, tmp_;
  Eigen::MatrixXd M_, C_;
};

}  // namespace pamctl
