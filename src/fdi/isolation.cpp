#include "pamctl/fdi/isolation.hpp"

namespace pamctl::fdi {

std::string_view to_string(Component c) noexcept {
  switch (c) {
    case Component::None:
      return "none";
    case Component::Encoder:
      return "encoder";
    case Component::Valve:
      return "valve";
    case Component::MuscleAgonist:
      return "muscle-agonist";
    case Component::MuscleAntagonist:
      return "muscle-antagonist";
    case Component::Supply:
      return "supply";
    case Component::Coupling:
      return "coupling";
  }
  return "none";
}

namespace {

// A lone falling chamber that the valve opens to the supply and whose pressure fell over the
// window although the model has it filling: the supply's signature.
bool supply_like(const JointSignature& s, std::size_t chamber) noexcept {
  const int open = chamber == 0 ? 1 : -1;
  return s.supply_side == open && s.predicted_sum[chamber] > 0.0 && s.nu_sum[chamber] + s.predicted_sum[chamber] < 0.0;
}

// One joint whose chamber alarms are set (encoder and torque aside).
Isolation chambers(const JointSignature& s, std::size_t j) noexcept {
  if (s.agonist != 0 && s.antagonist != 0) return {Component::Valve, j};
  const std::size_t c = s.agonist != 0 ? 0 : 1;
  const int sign = c == 0 ? s.agonist : s.antagonist;
  if (sign > 0) return {Component::Valve, j};
  if (supply_like(s, c)) return {Component::Supply, j};
  return {c == 0 ? Component::MuscleAgonist : Component::MuscleAntagonist, j};
}

}  // namespace

Isolation isolate(std::span<const JointSignature> joints) noexcept {
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].encoder != 0) return {Component::Encoder, j};
  // Any alarm while a joint's reading stands still after moving: that joint's encoder (its
  // chambers see the frozen angle's wrong volumes first, with a valve's signature, and through
  // the coupling the other joint's torque residual may move first).
  bool any = false;
  for (const JointSignature& s : joints) any |= s.agonist != 0 || s.antagonist != 0 || s.torque != 0;
  for (std::size_t j = 0; any && j < joints.size(); ++j)
    if (joints[j].frozen) return {Component::Encoder, j};
  std::size_t supply = 0, first = joints.size();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const JointSignature& s = joints[j];
    if (s.agonist == 0 && s.antagonist == 0) continue;
    if (first == joints.size()) first = j;
    if ((s.agonist < 0 && supply_like(s, 0)) || (s.antagonist < 0 && supply_like(s, 1))) ++supply;
  }
  if (supply >= 2) return {Component::Supply, first};
  if (first < joints.size()) return chambers(joints[first], first);
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].torque != 0) return {Component::Coupling, j};
  return {};
}

}  // namespace pamctl::fdi
