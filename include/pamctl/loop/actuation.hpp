#pragma once
/// @file actuation.hpp
/// The actuation chain (SPEC §7): from the controller's command to what the actuators deliver.
///
///   u = stuck( Q_DA( clamp(u_ctrl, u_min, u_max) ) )
///
/// The range is the plant's input range (0–10 V valves, ±∞ torque) narrowed to
/// neutral ± actuator.torque_limit, and to neutral ± value while a command-limit fault is
/// active; Q_DA rounds to 2^dac_bits − 1 steps over the range; an actuator-stuck fault holds
/// the output at its value. The safe state delivers every actuator's neutral input (valves
/// centred at 5 V, torque 0) through the same chain. On the PAM rig the command is already in
/// volts: PamDrive (control/pam_drive.hpp) wraps the torque-level law as the controller, and
/// this chain takes its output. A hardware loop uses the chain unchanged with no faults, and
/// writes its output to the D/A card.

#include <cstdint>
#include <span>
#include <vector>

#include "pamctl/loop/faults.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

class Plant;

struct ActuatorConfig {
  int dac_bits = 0;           ///< D/A resolution over the input range (rig: 12); 0 = none
  double torque_limit = 0.0;  ///< |τ| limit of a torque-driven plant [N m]; 0 = none
};

class ActuationChain {
 public:
  /// One entry per actuator: the physical input range and the neutral (safe) input. Of the
  /// faults, command-limit and actuator-stuck apply. Throws std::invalid_argument when the sizes
  /// differ, a fault names no actuator, dac_bits is outside 0–31, torque_limit < 0, or a D/A
  /// converter has an infinite range.
  ActuationChain(std::vector<double> input_min, std::vector<double> input_max, std::vector<double> neutral,
                 const ActuatorConfig& c, const std::vector<Fault>& faults = {});
  /// The plant's input range and neutral inputs.
  static ActuationChain for_plant(const Plant& plant, const ActuatorConfig& c, const std::vector<Fault>& faults = {});

  /// The command u at time t through the chain into out (both sized size()); saturated() then
  /// flags the actuators whose command lay outside the range. No allocation.
  void apply(double t, Eigen::Ref<const Eigen::VectorXd> u, Eigen::Ref<Eigen::VectorXd> out) noexcept;
  /// The safe state: every neutral input through the chain (saturated() all clear). No allocation.
  void apply_safe(double t, Eigen::Ref<Eigen::VectorXd> out) noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return neutral_.size(); }
  [[nodiscard]] std::span<const std::uint8_t> saturated() const noexcept { return saturated_; }
  /// What the loop sent to the actuators in the last apply()/apply_safe(): the command through
  /// the range and the D/A, without the injected actuator faults (a rig knows the voltage its
  /// D/A card writes, not where a stuck or limited valve's spool is). Neutral before the first call.
  [[nodiscard]] const Eigen::VectorXd& sent() const noexcept { return sent_; }
  [[nodiscard]] const std::vector<double>& neutral() const noexcept { return neutral_; }
  [[nodiscard]] double input_min(std::size_t i) const noexcept { return min_[i]; }  ///< after the torque limit
  [[nodiscard]] double input_max(std::size_t i) const noexcept { return max_[i]; }

 private:
  double deliver(double t, std::size_t i, double v, bool count) noexcept;
  [[nodiscard]] double quantise(std::size_t i, double v) const noexcept;

  std::vector<double> min_, max_, neutral_;
  double dac_levels_;
  std::vector<Fault> limits_, stuck_;  // command-limit and actuator-stuck faults, in scenario order
  std::vector<std::uint8_t> saturated_;
  Eigen::VectorXd sent_;
};

}  // namespace pamctl
