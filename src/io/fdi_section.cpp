/// @file fdi_section.cpp
/// The scenario's `fdi:` section (the fault diagnosis, fdi/diagnoser.hpp; docs/fault-diagnosis.md),
/// read only when the file has it, so that a scenario without it keeps its effective config.

#include <algorithm>

#include "sections.hpp"

namespace pamctl::io {

namespace {

void read_cusum(ConfigSection& sec, const std::string& kind, fdi::CusumParams& p) {
  p.drift = sec.number(kind + "_drift", p.drift, Range::non_negative());
  p.threshold = sec.number(kind + "_threshold", p.threshold, Range::positive());
}

// fdi.safe_action: the action per isolated component (loop/safe_action.hpp). A torque-driven
// arm has hold only (read_fdi makes its defaults hold).
void read_actions(ConfigSection& fdi, SafeActionConfig& a, bool rig) {
  ConfigSection sec = fdi.section("safe_action");
  a.encoder = read_safe_action(sec, "encoder", a.encoder, rig);
  a.valve = read_safe_action(sec, "valve", a.valve, rig);
  a.muscle = read_safe_action(sec, "muscle", a.muscle, rig);
  a.supply = read_safe_action(sec, "supply", a.supply, rig);
  a.coupling = read_safe_action(sec, "coupling", a.coupling, rig);
  sec.finish();
}

}  // namespace

void read_fdi(ConfigSection& top, fdi::FdiConfig& f, SafeActionConfig& a, bool rig) {
  top.allow("fdi");
  if (!rig) a.encoder = a.valve = a.muscle = a.supply = a.coupling = SafeAction::Hold;
  if (!top.has("fdi")) return;
  ConfigSection sec = top.section("fdi");
  f.enabled = sec.boolean("enabled", true);
  f.act = sec.boolean("act", f.act);
  f.warmup = sec.number("warmup", f.warmup, Range::non_negative());
  f.isolation_window = sec.number("isolation_window", f.isolation_window, {0.0, 1.0, false, false});
  f.isolation_window_max = std::max(f.isolation_window_max, f.isolation_window);
  f.isolation_window_max =
      sec.number("isolation_window_max", f.isolation_window_max, {f.isolation_window, 1.0, false, false});
  f.isolation_margin = sec.number("isolation_margin", f.isolation_margin, {0.0, 1e6, false, false});
  f.chamber_gain = sec.number("chamber_gain", f.chamber_gain, {0.0, 1.0, true, false});
  f.motion.momentum_gain = sec.number("momentum_gain", f.motion.momentum_gain, {0.0, 1e5, true, false});
  f.motion.alpha = sec.number("encoder_alpha", f.motion.alpha, {0.0, 1.0, true, false});
  f.motion.beta = sec.number("encoder_beta", f.motion.beta, {0.0, 2.0, false, true});
  f.pressure_sigma = sec.number("pressure_sigma", f.pressure_sigma, Range::non_negative());
  f.pressure_floor = sec.number("pressure_floor", f.pressure_floor, Range::positive());
  f.angle_sigma = sec.number("angle_sigma", f.angle_sigma, Range::non_negative());
  f.angle_floor = sec.number("angle_floor", f.angle_floor, Range::positive());
  f.torque_sigma = sec.number("torque_sigma", f.torque_sigma, Range::positive());
  f.torque_relative = sec.number("torque_relative", f.torque_relative, Range::non_negative());
  f.frozen_samples = sec.number("frozen_samples", f.frozen_samples, {0.0, 1e6, false, false});
  f.frozen_speed = sec.number("frozen_speed", f.frozen_speed, Range::non_negative());
  read_cusum(sec, "encoder", f.encoder);
  read_cusum(sec, "chamber", f.chamber);
  read_cusum(sec, "torque", f.torque);
  read_actions(sec, a, rig);
  sec.finish();
}

}  // namespace pamctl::io
