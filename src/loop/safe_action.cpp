/// @file safe_action.cpp
/// The safe action per fault (loop/safe_action.hpp).

#include "pamctl/loop/safe_action.hpp"

#include <algorithm>

#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/loop/supervisor.hpp"

namespace pamctl {

SafeAction SafeActionConfig::for_component(fdi::Component c) const noexcept {
  switch (c) {
    case fdi::Component::Encoder:
      return encoder;
    case fdi::Component::Valve:
      return valve;
    case fdi::Component::MuscleAgonist:
    case fdi::Component::MuscleAntagonist:
      return muscle;
    case fdi::Component::Supply:
      return supply;
    case fdi::Component::Coupling:
      return coupling;
    case fdi::Component::None:
      break;
  }
  return checks;
}

void SafetyOutputs::reset() noexcept {
  std::fill(pos_.begin(), pos_.end(), SafeAction::Hold);
  action_ = SafeAction::Hold;
  set_ = refused_ = false;
  all_ = true;
  joint_ = 0;
}

bool SafetyOutputs::update(const Supervisor& supervisor, const fdi::FaultDiagnoser* diagnoser,
                           const SafeActionConfig& c) noexcept {
  if (set_ || !supervisor.safe()) return false;
  set_ = true;
  const auto& f = supervisor.first_fault();
  action_ = c.checks;
  all_ = true;
  if (f && f->check == SupervisorCheck::Diagnosis && diagnoser) {
    const fdi::Isolation& iso = diagnoser->isolation();
    action_ = c.for_component(iso.component);
    all_ = iso.component == fdi::Component::Supply || iso.component == fdi::Component::None;
    joint_ = iso.joint;
  }
  for (std::size_t j = 0; j < n_; ++j) pos_[j] = all_ || j == joint_ ? action_ : SafeAction::Hold;
  return action_ != SafeAction::Hold;
}

void SafetyOutputs::refused(std::size_t j) noexcept {
  if (j < n_ && pos_[j] != SafeAction::Hold) {
    pos_[j] = SafeAction::Hold;
    refused_ = true;
  }
}

std::string unavailable_warning(SafeAction a) {
  return "safe action '" + std::string(to_string(a)) +
         "' is not available on this hardware: the joints hold instead (valves at their neutral input)";
}

std::string SafetyOutputs::words() const {
  if (action_ == SafeAction::Hold) return {};
  std::string w = "; safe action: " + std::string(to_string(action_)) +
                  (all_ ? std::string(" on every joint") : " on joint " + std::to_string(joint_ + 1));
  if (refused_) w += " (not available here: held instead)";
  return w;
}

}  // namespace pamctl
