#pragma once
/// @file safe_action.hpp
/// The safe action per fault (docs/fault-diagnosis.md "Safe actions"): once the supervisor is in
/// the safe state, what the joints' safety valves do (types.hpp SafeAction: hold, vent,
/// equalise), chosen by what caught the fault: the supervisor's limit checks
/// (`supervisor.safe_action`, hold by default) or the component the fault diagnosis isolated
/// (`fdi.safe_action`, defaults measured on the rig model). The valves get their neutral input
/// in every case (ActuationChain::apply_safe); vent and equalise also switch the plant's side
/// channel (Plant::set_safety; on hardware HardwareInterface::set_safety).
///
/// Which joints: a component of one joint (encoder, valve, muscle, coupling) gets the action on
/// that joint and hold on the others; the supply and the limit checks on every joint.

#include <cstddef>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include "pamctl/fdi/isolation.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

namespace fdi {
class FaultDiagnoser;
}
class Supervisor;

struct SafeActionConfig {
  SafeAction checks = SafeAction::Hold;  ///< the limit checks (`supervisor.safe_action`)
  // Per isolated component (`fdi.safe_action`): the action that kept the joints closest to where
  // they were at detection on the rig model, worst case over the fault scenarios and controllers
  // that isolated the component (docs/fault-diagnosis.md "Safe actions", scripts/safe-actions.py).
  SafeAction encoder = SafeAction::Hold;   ///< hold 223 mrad, vent 293, equalise 548
  SafeAction valve = SafeAction::Hold;     ///< hold 1217, vent 2864, equalise 2160
  SafeAction muscle = SafeAction::Vent;    ///< agonist and antagonist alike: vent 749, hold 1900, equalise 1868
  SafeAction supply = SafeAction::Vent;    ///< vent 676, hold 1895, equalise 1872
  SafeAction coupling = SafeAction::Hold;  ///< never isolated on the fault scenarios: hold, unmeasured
  [[nodiscard]] SafeAction for_component(fdi::Component c) const noexcept;
};

/// The first action of `c` that `available(action)` refuses: the limit checks', and every
/// component's when the diagnosis acts (`diagnosis`). Hold when there is none.
template <class Available>
[[nodiscard]] SafeAction first_unavailable(const SafeActionConfig& c, bool diagnosis, Available&& available) {
  const SafeAction all[] = {c.checks, c.encoder, c.valve, c.muscle, c.supply, c.coupling};
  for (std::size_t i = 0; i < (diagnosis ? std::size(all) : 1); ++i)
    if (!available(all[i])) return all[i];
  return SafeAction::Hold;
}
/// "safe action 'vent' is not available on this hardware: the joints hold instead (…)".
[[nodiscard]] std::string unavailable_warning(SafeAction a);

/// The safety valves' positions of a run, one per joint: all Hold until the safe state, then
/// set once, in the sample the safe state starts.
class SafetyOutputs {
 public:
  /// One position per joint (allocated here, not per sample).
  explicit SafetyOutputs(std::size_t joints) : n_(joints), pos_(joints, SafeAction::Hold) {}

  void reset() noexcept;
  /// After the sample's control_sample: when the supervisor is safe and the positions are not
  /// yet set, sets them from what caught the fault. Returns true in that sample only (the loop
  /// passes positions() to the plant or the hardware). No allocation.
  bool update(const Supervisor& supervisor, const fdi::FaultDiagnoser* diagnoser, const SafeActionConfig& c) noexcept;

  [[nodiscard]] std::span<const SafeAction> positions() const noexcept { return {pos_.data(), n_}; }
  [[nodiscard]] SafeAction action() const noexcept { return action_; }  ///< the action chosen (Hold before)
  [[nodiscard]] bool all_joints() const noexcept { return all_; }
  [[nodiscard]] std::size_t joint() const noexcept { return joint_; }  ///< 0-based, when !all_joints()
  /// Marks joint j's action as refused (the plant or hardware cannot do it: it holds).
  void refused(std::size_t j) noexcept;
  [[nodiscard]] bool any_refused() const noexcept { return refused_; }
  /// "; safe action: vent on joint 1 (safety valve)" or "" for hold (for the fault's words; allocates).
  [[nodiscard]] std::string words() const;

 private:
  std::size_t n_;
  std::vector<SafeAction> pos_;
  SafeAction action_ = SafeAction::Hold;
  bool set_ = false, all_ = true, refused_ = false;
  std::size_t joint_ = 0;
};

}  // namespace pamctl
