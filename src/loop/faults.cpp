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
  }
  return "unknown";
}

}  // namespace pamctl
