#pragma once
/// @file friction.hpp
/// The joint friction of the PAM rig (docs/pam-friction-hysteresis.md "Joint friction"): Coulomb, Stribeck and
/// viscous terms, smoothed through zero velocity.

namespace pamctl {

/// Joint friction τ_f = [τ_c + (τ_s − τ_c) exp(−(q̇/ω_s)²)] tanh(q̇/v_ε) + b q̇ (assumptions).
struct FrictionParams {
  double coulomb = 0.02;             ///< τ_c [N m]
  double stiction = 0.03;            ///< τ_s [N m] (Stribeck peak)
  double stribeck_velocity = 0.1;    ///< ω_s [rad/s]
  double viscous = 0.1;              ///< b [N m s/rad]
  double smoothing_velocity = 1e-3;  ///< v_ε of the tanh [rad/s] (research note §3.5 [R])
};

namespace pam {

/// Joint friction torque [N m] at velocity dq [rad/s].
[[nodiscard]] double joint_friction(const FrictionParams& f, double dq) noexcept;

}  // namespace pam

}  // namespace pamctl
