#pragma once
/// @file plant.hpp
/// The PAM rig as a plant (SPEC §7): PamArmPlant integrates the rigid arm (rigid_arm.hpp) with
/// one muscle pair (muscle.hpp) and its valve (pneumatics.hpp) and friction (friction.hpp) per
/// joint, configured by PamRigConfig (rig_config.hpp). Input: one voltage per joint.
///   τ_j = R (F_ag − F_an) − τ_friction(q̇_j);   M(q) q̈ + C1 q̇ + G(q) = τ
///
/// State x = [q (n), q̇ (n), then per joint j: P_ag, P_an (absolute, Pa), ξ, z_ag (N_j), z_an (N_j)];
/// ξ is the spool (flow) or the lagged normalised agonist command (pressure, order 2; constant for order 1).

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pamctl/model/pam/rig_config.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/model/rigid_arm.hpp"

namespace pamctl {

/// The rig as a plant: u = valve voltages (one per joint), input_name() "u".
class PamArmPlant final : public Plant {
 public:
  static constexpr std::size_t kMaxJoints = 8;

  /// Builds the paper's TwoLinkArm from cfg.arm (+ payload). Validates cfg.
  explicit PamArmPlant(PamRigConfig cfg);
  /// Uses `arm` (dof() == cfg.joints.size() ≤ kMaxJoints) instead; cfg.arm/payload unused.
  PamArmPlant(PamRigConfig cfg, std::unique_ptr<RigidArm> arm);

  [[nodiscard]] std::size_t dof() const noexcept override { return n_; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return size_; }
  [[nodiscard]] std::size_t input_size() const noexcept override { return n_; }
  [[nodiscard]] std::string input_name() const override { return "u"; }
  void initial_state(std::span<double> x) const override;
  void derivative(double t, std::span<const double> x, std::span<const double> u,
                  std::span<double> dx) const noexcept override;
  void joints(std::span<const double> x, Measurement& m) const noexcept override;
  /// derivative()'s rows of the pneumatics only: the pressures, the valve state ξ and the
  /// hysteresis elements (rows 2n and on, the same values); rows 0..2n − 1 (q̇, q̈) are not
  /// written. The chamber observer's stages, whose q and q̇ come from the encoders, need no more.
  void chamber_rates(double t, std::span<const double> x, std::span<const double> u,
                     std::span<double> dx) const noexcept;
  [[nodiscard]] double input_min(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_min; }
  [[nodiscard]] double input_max(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_max; }
  [[nodiscard]] double neutral_input(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_centre; }
  [[nodiscard]] std::size_t pressure_count() const noexcept override { return 2 * n_; }
  /// The joint's safety valve (PamRigConfig::safety_valve; valve type pressure: the regulators'
  /// set points): Hold closes it, Vent and Equalise switch it. Every action is supported.
  bool set_safety(std::size_t j, SafeAction a) const noexcept override;
  [[nodiscard]] bool has_safety(SafeAction /*a*/) const noexcept override { return true; }
  [[nodiscard]] SafeAction safety(std::size_t j) const noexcept override { return safety_[j]; }
  /// The safety line's gauge pressure for equalise at t = 0 [Pa] (before the cap at P_s(t)).
  [[nodiscard]] double equalise_pressure() const noexcept { return p_equalise_; }
  /// out[2j] = P_ag of joint j, out[2j + 1] = P_an [Pa, absolute].
  void sense_pressures(std::span<const double> x, double* out) const noexcept override;

  struct Pair {
    double ag = 0.0, an = 0.0;
  };
  /// Absolute muscle pressures of joint j [Pa].
  [[nodiscard]] Pair pressures(std::span<const double> x, std::size_t j) const noexcept;
  /// Muscle tensions of joint j [N] (static force − hysteresis, ≥ 0, + wall).
  [[nodiscard]] Pair muscle_forces(std::span<const double> x, std::size_t j) const noexcept;
  /// Contractions ε of joint j [-] (unclamped).
  [[nodiscard]] Pair contractions(std::span<const double> x, std::size_t j) const noexcept;
  /// Muscle volumes incl. dead volume of joint j [m³].
  [[nodiscard]] Pair volumes(std::span<const double> x, std::size_t j) const noexcept;
  /// Net muscle torque R (F_ag − F_an) of joint j [N m].
  [[nodiscard]] double muscle_torque(std::span<const double> x, std::size_t j) const noexcept;

  /// State indices of joint j: P_ag at offset(j), P_an at +1, ξ at +2, z_ag at +3, z_an at +3+N_j.
  [[nodiscard]] std::size_t offset(std::size_t j) const noexcept { return jd_[j].offset; }
  [[nodiscard]] std::size_t hysteresis_elements(std::size_t j) const noexcept { return jd_[j].slip.size(); }

  /// Internal signals for logging, per joint j = 1..n: P_ag<j>, P_an<j> (absolute Pa), xi<j>,
  /// eps_ag<j>, eps_an<j>, F_ag<j>, F_an<j> [N], tau_m<j>, tau_f<j> [N m].
  [[nodiscard]] std::vector<std::string> internal_names() const override;
  /// Writes internal_names().size() values for state x. No allocation.
  void internals(std::span<const double> x, double* out) const noexcept override;

  [[nodiscard]] const PamRigConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const RigidArm& arm() const noexcept { return *arm_; }
  [[nodiscard]] const pam::MuscleConstants& muscle(std::size_t j) const noexcept { return jd_[j].mc; }

 private:
  struct JointData {
    pam::MuscleConstants mc;
    pam::MaxwellSlip slip;
    std::size_t offset = 0;
    double p0_ag = 0.0, p0_an = 0.0;  ///< initial absolute pressures
    double xi0 = 0.0;                 ///< initial ξ (flow: 0; pressure: the command matching p0_ag − p0_an)
    double p_range = 0.0;             ///< pressure regulators' full-scale setpoint, gauge [Pa]
    // derivative()'s configuration-only factors (pam::kernel), prepared in init().
    pam::kernel::MuscleFactors mf;
    pam::kernel::FlowShape flow;
    pam::kernel::FlowShape leak_flow;  ///< a leak orifice's (PamPlantFault::Kind::Leak): b = 0.5, r_lam = 0.999
    pam::kernel::Opening open;
    double spool_rate = 0.0;            ///< 2π · valve bandwidth [1/s]
    double sqrt_temp = 1.0;             ///< sqrt(T0/T) of the ISO 6358 mass flow C ρ0 sqrt(T0/T)
    double rl0 = 0.0;                   ///< R / l0: the contraction per radian [1/rad]
    double inv_vs = 0.0, inv_ve = 0.0;  ///< 1/ω_s and 1/v_ε of the joint friction [s/rad]
    double inv_up = 0.0, inv_dn = 0.0;  ///< flow valve: 1/(u_max − u_centre), 1/(u_centre − u_min) [1/V]
  };
  /// A switched safety valve's flows into a joint's chambers (flow valves), added to the pressure
  /// rates dx[0], dx[1], from the line at p_line (absolute: atmosphere for vent).
  void safety_rates(double p_line, double p_ag, double p_an, double V_ag, double V_an, double* dx) const noexcept;
  void init();
  /// The healthy rig's rates (no faults, every safety valve closed); Mechanics: also q̇ and q̈.
  template <bool Mechanics>
  void healthy_rates(double t, std::span<const double> x, std::span<const double> u,
                     std::span<double> dx) const noexcept;
  /// derivative() with the plant faults of cfg_.faults (derivative() itself runs the healthy rig).
  void faulty_rates(double t, std::span<const double> x, std::span<const double> u,
                    std::span<double> dx) const noexcept;
  /// dx[n..2n) = the arm's q̈ at x for the joint torques tau.
  void arm_accelerations(std::span<const double> x, const double* tau, std::span<double> dx) const noexcept;
  [[nodiscard]] double force(const JointData& d, double p_abs, double eps, double deps, const double* z) const noexcept;

  PamRigConfig cfg_;
  std::unique_ptr<RigidArm> arm_;
  const TwoLinkArm* two_ = nullptr;  ///< arm_ when it is the paper's arm (called directly, no Eigen::Ref)
  std::vector<JointData> jd_;
  std::size_t n_ = 0, size_ = 0;
  pam::GasConstants gas_;
  pam::kernel::FlowShape safety_flow_;  ///< the safety valves' orifice (b, r_lam = 0.999)
  double safety_scale_ = 0.0;           ///< its C ρ0 sqrt(T0/T) [kg/(s Pa)]
  double p_equalise_ = 0.0;             ///< the safety line's gauge pressure [Pa]
  // The side channel (Plant::set_safety): the safety valves' positions, not part of the state x.
  mutable std::array<SafeAction, kMaxJoints> safety_{};
  mutable bool any_safety_ = false;
};

}  // namespace pamctl
