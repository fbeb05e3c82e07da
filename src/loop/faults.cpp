#include "pamctl/loop/faults.hpp"

namespace pamctl {

std::string_view to_string(FaultType f) noexcept {
  switch (f) {
    case FaultType::EncoderDropout:
      return "encoder-dropout";
    case FaultType::EncoderStuck:
      return "encoder-stuck";
    case FaultType::ActuatorStuck:
      return "actuator-stuck";
    case FaultType::SupplyLoss:
      return "supply-loss";
    case FaultType::CommandLimit:
      return "command-limit";
    case FaultType::MuscleLeak:
      return "muscle-leak";
    case FaultType::MuscleBurst:
      return "muscle-burst";
    case FaultType::ValveBlockage:
      return "valve-blockage";
    case FaultType::EncoderSlip:
      return "encoder-slip";
    case FaultType::EncoderGain:
      return "encoder-gain";
    case FaultType::CouplingBacklash:
      return "coupling-backlash";
  }
  return "unknown";
}

}  // namespace pamctl
