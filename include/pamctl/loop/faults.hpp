#pragma once
/// @file faults.hpp
/// Injected faults (scenario `faults:`; models and equations in docs/rig-robustness.md "Faults
/// and the safe state"): the simulated sensors apply the encoder faults, the actuation chain the
/// actuator ones, the scenario the plant faults (supply loss through PamRigConfig::supply_hook,
/// the muscle, valve and coupling faults through PamRigConfig::faults). A hardware loop injects
/// nothing and passes an empty list.

#include <cstddef>
#include <limits>
#include <string_view>

namespace pamctl {

enum class FaultType {
  EncoderDropout,    ///< the joint's reading is missing (the interface returns NaN)
  EncoderStuck,      ///< the reading holds `value` (or, if value is NaN, the last good reading)
  ActuatorStuck,     ///< the plant input of the joint is held at `value` (valve spool [V] / torque)
  SupplyLoss,        ///< supply pressure falls to `value` [Pa gauge] (PAM rig; applied by the scenario)
  CommandLimit,      ///< the actuator can only deliver |u − neutral| ≤ value (long saturation)
  MuscleLeak,        ///< an orifice of sonic conductance `value` [m³/(s Pa)] from one muscle to atmosphere (rig),
                     ///< reached linearly over `ramp` [s] from onset (0: abrupt)
  MuscleBurst,       ///< the same, abrupt, with a large orifice (default 2.75e-8 m³/(s Pa), the valve's open edge)
  ValveBlockage,     ///< the joint valve's conductance is scaled by `value` ∈ (0, 1] (rig)
  EncoderSlip,       ///< the reading loses `value` [rad] (a constant offset while active)
  EncoderGain,       ///< the reading's gain drifts: y (1 + value (t − start)), value [1/s]
  CouplingBacklash,  ///< a dead band of width `value` [rad] between the muscle pulley and the joint (rig)
};
[[nodiscard]] std::string_view to_string(FaultType f) noexcept;

struct Fault {
  FaultType type = FaultType::EncoderDropout;
  std::size_t joint = 0;            ///< 0-based
  double start = 0.0, end = 1e300;  ///< active for t in [start, end) [s]
  double value = std::numeric_limits<double>::quiet_NaN();
  bool antagonist = false;  ///< MuscleLeak / MuscleBurst: the antagonist's muscle (else the agonist's)
  double ramp = 0.0;        ///< MuscleLeak: seconds from onset to the full conductance (0: abrupt)
  [[nodiscard]] bool active(double t) const noexcept { return t >= start && t < end; }
};

}  // namespace pamctl
