#pragma once
/// @file faults.hpp
/// Injected faults (scenario `faults:`): the simulated sensors apply the encoder faults, the
/// actuation chain the actuator ones, the scenario the supply loss (a plant fault). A hardware
/// loop injects nothing and passes an empty list.

#include <cstddef>
#include <limits>
#include <string_view>

namespace pamctl {

enum class FaultType {
  EncoderDropout,  ///< the joint's reading is missing (the interface returns NaN)
  EncoderStuck,    ///< the reading holds `value` (or, if value is NaN, the last good reading)
  ActuatorStuck,   ///< the plant input of the joint is held at `value` (valve spool [V] / torque)
  SupplyLoss,      ///< supply pressure falls to `value` [Pa gauge] (PAM rig; applied by the scenario)
  CommandLimit     ///< the actuator can only deliver |u − neutral| ≤ value (long saturation)
};
[[nodiscard]] std::string_view to_string(FaultType f) noexcept;

struct Fault {
  FaultType type = FaultType::EncoderDropout;
  std::size_t joint = 0;            ///< 0-based
  double start = 0.0, end = 1e300;  ///< active for t in [start, end) [s]
  double value = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool active(double t) const noexcept { return t >= start && t < end; }
};

}  // namespace pamctl
