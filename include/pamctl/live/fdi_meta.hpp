#pragma once
/// @file fdi_meta.hpp
/// What the live scope's residual panel needs of the fault diagnosis a run was configured with
/// (LoopConfig::fdi): its CUSUM thresholds, sent once in /meta (live/scope.hpp, ScopeFdi).

#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/live/scope.hpp"

namespace pamctl::live {

/// The thresholds of `c` (enabled as c.enabled): the encoder's, the chambers' and the torque's.
[[nodiscard]] inline ScopeFdi scope_fdi(const fdi::FdiConfig& c) noexcept {
  return {c.enabled, c.encoder.threshold, c.chamber.threshold, c.torque.threshold};
}

}  // namespace pamctl::live
