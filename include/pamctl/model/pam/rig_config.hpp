#pragma once
/// @file rig_config.hpp
/// Every parameter of the PAM rig (the scenario's `plant:` section of type pam-rig): the arm,
/// one muscle pair with its valve, friction and hysteresis per joint, the supply and the gas,
/// the initial state and the disturbances; validate() checks them all, part by part.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "pamctl/model/pam/friction.hpp"
#include "pamctl/model/pam/muscle.hpp"
#include "pamctl/model/pam/pneumatics.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/model/rigid_arm.hpp"

namespace pamctl {

struct PamJointConfig {
  double pulley_radius = 0.02;  ///< R [m] (research note §3.5: 0.015–0.02 [R])
  double kappa0 = 0.125;        ///< pre-contraction of both muscles at θ = 0 [-] (half the stroke)
  double neutral_angle = 0.0;   ///< joint angle q at which θ = 0 (symmetric pair) [rad]
  MuscleParams muscle;
  ValveParams valve;
  FrictionParams friction;
  HysteresisParams hysteresis;
};

/// Piecewise-linear schedule v(t) through (t_i, v_i); constant before the first and after the
/// last point. Empty = not set.
struct PiecewiseLinear {
  std::vector<double> t;  ///< strictly increasing [s]
  std::vector<double> v;
  [[nodiscard]] bool empty() const noexcept { return t.empty(); }
  [[nodiscard]] double operator()(double time) const noexcept;
};

/// A fault of the rig's hardware (the scenario's `faults:` muscle-leak, muscle-burst,
/// valve-blockage and coupling-backlash, set by make_plant; docs/rig-robustness.md "Fault
/// models"), active for t in [start, end):
///   Leak:      an orifice of sonic conductance C(t) = value · min(1, (t − start)/ramp) (ramp 0:
///              C = value) from the muscle to atmosphere; ISO 6358 flow with b = 0.5 (a sharp-edged
///              hole) and the valve's laminar_ratio, subtracted from the chamber's mass flow
///   Blockage:  the valve's metering edges (and their leakage) conduct value · C; a pressure
///              regulator's response rate 1/τ1 is scaled by value
///   Backlash:  a dead band of width `value` [rad] between the muscle pulley and the joint
/// Several faults on one joint combine: leaks add, blockage scales multiply, the widest gap wins.
struct PamPlantFault {
  enum class Kind { Leak, Blockage, Backlash };
  Kind kind = Kind::Leak;
  std::size_t joint = 0;    ///< 0-based
  bool antagonist = false;  ///< Leak: the antagonist's muscle (else the agonist's)
  double start = 0.0, end = 1e300;
  double value = 0.0;  ///< Leak: C [m³/(s Pa)], Blockage: scale in (0, 1], Backlash: width [rad]
  double ramp = 0.0;   ///< Leak: seconds from 0 to value (0: abrupt)
};

/// The joints' safety (dump) valves (docs/pam-pneumatics.md "Safety valves"): one per joint,
/// normally closed, switched by the loop's safe action (Plant::set_safety) through a digital
/// output, not through the joint's valve command. Switched, it connects each of the joint's two
/// muscles through its own ISO 6358 orifice (C, b, the valve's laminar_ratio) to atmosphere
/// (vent) or to a regulated line at `equalise_pressure` (equalise; the line is fed from the
/// supply, so it is capped at P_s(t)). With valve type pressure the regulators do it instead:
/// vent sets both set points to 0 gauge, equalise to the line's pressure; C and b are unused.
struct SafetyValveParams {
  /// C of each chamber's path, fully open [m³/(s Pa)] (assumption: 1 dm³/(s bar), a 1/8"
  /// 3/2 solenoid valve of about 250 l/min standard nominal flow; the MPYE edge is 2.75e-8).
  double sonic_conductance = 1.0e-8;
  double critical_ratio = 0.3;     ///< b [-] (assumption: a solenoid valve's seat, 0.2–0.45)
  double equalise_pressure = 0.0;  ///< the line's gauge pressure [Pa]; 0 = half the supply at t = 0
};

enum class InitialPressure {
  /// Mean gauge pressure `initial_pressure`, split between the two muscles so that the net
  /// muscle torque balances gravity at q0 (zero torque without gravity). Default.
  Balanced,
  /// Both muscles at `initial_pressure` (zero torque only where the pair is symmetric).
  Equal,
};

/// Every parameter of the rig. validate() (called by PamArmPlant) throws std::invalid_argument
/// naming the offending field.
struct PamRigConfig {
  TwoLinkParams arm{};   ///< the paper's arm (P1 = 1, P2 = 2 kg m², l = 1 m, no gravity)
  double payload = 0.0;  ///< extra point mass at the tip of link 2 [kg]: P2 += payload l², gravity follows
  std::vector<PamJointConfig> joints = std::vector<PamJointConfig>(2);
  double supply_pressure = 4.0e5;             ///< supply gauge pressure P_s [Pa] (paper: 4 bar)
  PiecewiseLinear supply_schedule;            ///< if set, P_s(t) gauge [Pa] overrides supply_pressure
  std::function<double(double)> supply_hook;  ///< if set, P_s(t) gauge [Pa] overrides both (must be noexcept-safe)
  double atmospheric_pressure = 101325.0;     ///< exhaust and gauge reference [Pa]
  double temperature = 293.0;                 ///< T of the air in the muscles and upstream [K]
  double polytropic_index = 1.2;              ///< n (1 isothermal … 1.4 adiabatic)
  double gas_constant = 287.0;                ///< R_gas of air [J/(kg K)]
  double reference_density = 1.185;           ///< ρ0 of ISO 6358 (ANR) [kg/m³]
  double reference_temperature = 293.15;      ///< T0 of ISO 6358 (ANR) [K]
  std::vector<double> q0{0.5, 0.5};           ///< initial joint angles [rad] (SPEC §2)
  std::vector<double> dq0{0.0, 0.0};          ///< initial joint velocities [rad/s]
  InitialPressure initial_mode = InitialPressure::Balanced;
  double initial_pressure = 2.0e5;        ///< initial (mean) muscle gauge pressure [Pa]
  std::vector<TorquePulse> disturbances;  ///< external torque pulses on the joints
  std::vector<PamPlantFault> faults;      ///< injected hardware faults (none: the healthy rig)
  SafetyValveParams safety_valve;         ///< the joints' safety valves (closed unless the loop switches them)

  void validate() const;
  /// P_s(t), gauge [Pa].
  [[nodiscard]] double supply_at(double t) const noexcept;
};

}  // namespace pamctl
