#include "pamctl/fdi/isolation.hpp"

#include <algorithm>
#include <cmath>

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

// One joint whose chamber alarms are set (encoder and torque aside). With the hypotheses'
// evidence: a rising chamber is the valve's (nothing else fills one), a lone falling chamber the
// hypothesis that explains every chamber best (the muscle where none explains better), two
// falling chambers the valve or the supply. Without it: a valve when both chambers or a rising
// one alarmed, else the supply if the chamber fell although the model fills it, else the muscle.
Isolation chambers(std::span<const JointSignature> joints, std::size_t j, double margin) noexcept {
  const JointSignature& s = joints[j];
  const bool both = s.agonist != 0 && s.antagonist != 0;
  const std::size_t c = s.agonist != 0 ? 0 : 1;
  const Component muscle = c == 0 ? Component::MuscleAgonist : Component::MuscleAntagonist;
  if (s.agonist > 0 || s.antagonist > 0) return {Component::Valve, j};
  const HypothesisFit h = hypothesis_fit(joints, j, c);
  if (h.samples > 0) {
    const Component other = h.supply < h.valve ? Component::Supply : Component::Valve;
    if (both) return {other, j, std::abs(h.supply - h.valve) >= margin};
    const double best = std::min(h.supply, h.valve);
    if (best < h.muscle - margin) return {other, j};
    return {muscle, j, best > h.muscle + margin};
  }
  if (both) return {Component::Valve, j};
  if (supply_like(s, c)) return {Component::Supply, j};
  return {muscle, j};
}

}  // namespace

HypothesisFit hypothesis_fit(std::span<const JointSignature> joints, std::size_t jf, std::size_t sf) noexcept {
  HypothesisFit h;
  double rr = 0.0, rs[kSupplyHypotheses] = {}, ss[kSupplyHypotheses] = {};
  for (const JointSignature& k : joints)
    for (const ChamberEvidence& e : k.evidence) {
      rr += e.rr;
      for (std::size_t i = 0; i < kSupplyHypotheses; ++i) {
        rs[i] += e.rs[i];
        ss[i] += e.ss[i];
      }
      h.samples = std::max(h.samples, e.samples);
    }
  h.supply = rr;
  for (std::size_t i = 0; i < kSupplyHypotheses; ++i) {
    const double alpha = ss[i] > 0.0 ? std::clamp(rs[i] / ss[i], kSupplyShareMin, 1.0) : 0.0;
    h.supply = std::min(h.supply, rr - 2.0 * alpha * rs[i] + alpha * alpha * ss[i]);
  }
  const ChamberEvidence &ag = joints[jf].evidence[0], &an = joints[jf].evidence[1];
  const double rv = ag.rv + an.rv, vv = ag.vv + an.vv;
  h.valve = vv > 0.0 && rv > 0.0 ? rr - rv * rv / vv : rr;  // β = rv / vv ≥ 0
  const ChamberEvidence& f = joints[jf].evidence[sf];
  h.muscle = f.samples > 0 && f.r < 0.0 ? rr - f.r * f.r / static_cast<double>(f.samples) : rr;
  return h;
}

Isolation isolate(std::span<const JointSignature> joints, double margin) noexcept {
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
  if (first < joints.size()) return chambers(joints, first, margin);
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].torque != 0) return {Component::Coupling, j};
  return {};
}

}  // namespace pamctl::fdi
