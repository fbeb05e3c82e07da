/// @file plant_section.cpp
/// plant: the two-link arm, a serial arm or the PAM rig (its muscles, valves, friction, hysteresis).

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sections.hpp"

namespace pamctl::io {

namespace {

void read_two_link(ConfigSection& sec, TwoLinkParams& p) {
  p.P1 = sec.number("P1", p.P1, Range::positive());
  p.P2 = sec.number("P2", p.P2, Range::positive());
  p.length = sec.number("length", p.length, Range::positive());
  p.gravity = sec.boolean("gravity", p.gravity);
  p.g = sec.number("g", p.g, Range::non_negative());
}

void read_muscle(ConfigSection sec, MuscleParams& m) {
  m.l0 = sec.number("l0", m.l0, Range::positive());
  m.r0 = sec.number("r0", m.r0, Range::positive());
  m.alpha0_deg = sec.number("alpha0_deg", m.alpha0_deg, {0.0, 54.7356, true, true});
  m.eps_max = sec.number("eps_max", m.eps_max, {0.0, 1.0, true, true});
  m.dead_volume = sec.number("dead_volume", m.dead_volume, Range::positive());
  m.volume_model =
      sec.choice("volume_model",
                 m.volume_model == MuscleVolumeModel::EnergyConsistent ? "energy-consistent" : "braid-cylinder",
                 {"energy-consistent", "braid-cylinder"}) == "energy-consistent"
          ? MuscleVolumeModel::EnergyConsistent
          : MuscleVolumeModel::BraidCylinder;
  m.wall_stiffness = sec.number("wall_stiffness", m.wall_stiffness, Range::non_negative());
  m.wall_damping = sec.number("wall_damping", m.wall_damping, Range::non_negative());
  m.force_scale = sec.number("force_scale", m.force_scale, Range::positive());
  sec.finish();
}

// `type` picks the valve; each type reads its own keys (`dead_band`, `blend` and `invert` exist for
// both with that type's meaning) and rejects the other type's by name.
void read_valve(ConfigSection sec, ValveParams& v) {
  const std::string type =
      sec.choice("type", v.type == ValveType::Pressure ? "pressure" : "flow", {"flow", "pressure"});
  v.type = type == "pressure" ? ValveType::Pressure : ValveType::Flow;
  static const std::vector<std::string> flow_only{"sonic_conductance", "critical_ratio", "laminar_ratio",
                                                  "leakage_conductance", "bandwidth"};
  static const std::vector<std::string> pressure_only{"pressure_range", "order", "time_constant",
                                                      "command_time_constant", "hysteresis_band"};
  for (const auto& k : v.type == ValveType::Flow ? pressure_only : flow_only)
    if (sec.has(k))
      sec.fail(k, "applies to valve type " + std::string(v.type == ValveType::Flow ? "pressure" : "flow") +
                      " only (this valve is type " + type + ")");
  if (v.type == ValveType::Flow) {
    v.sonic_conductance = sec.number("sonic_conductance", v.sonic_conductance, Range::positive());
    v.critical_ratio = sec.number("critical_ratio", v.critical_ratio, {0.0, 1.0, false, true});
    v.laminar_ratio = sec.number("laminar_ratio", v.laminar_ratio, {0.0, 1.0, true, true});
    v.leakage_conductance = sec.number("leakage_conductance", v.leakage_conductance, Range::non_negative());
    v.bandwidth_hz = sec.number("bandwidth", v.bandwidth_hz, Range::positive());
    v.dead_band = sec.number("dead_band", v.dead_band, {0.0, 1.0, false, true});
    v.blend = sec.number("blend", v.blend, {0.0, 1.0, true, true});
  } else {
    auto& g = v.regulator;
    g.pressure_range = sec.number("pressure_range", g.pressure_range, {0.0, 1.0e6, false, false});
    g.order = static_cast<int>(sec.integer("order", g.order, 1, 2));
    g.time_constant = sec.number("time_constant", g.time_constant, Range::positive());
    if (g.order == 2)
      g.command_time_constant = sec.number("command_time_constant", g.command_time_constant, Range::positive());
    else if (sec.has("command_time_constant"))
      sec.fail("command_time_constant", "applies to order 2 only (this regulator is order 1)");
    g.dead_band = sec.number("dead_band", g.dead_band, {0.0, 0.5, false, true});
    g.hysteresis = sec.number("hysteresis_band", g.hysteresis, {0.0, 1.0, false, true});
    g.blend = sec.number("blend", g.blend, {0.0, 1.0, false, true});
  }
  v.invert = sec.boolean("invert", v.invert);
  sec.finish();
}

void read_friction(ConfigSection sec, FrictionParams& f) {
  f.coulomb = sec.number("coulomb", f.coulomb, Range::non_negative());
  f.stiction = sec.number("stiction", f.stiction, Range::non_negative());
  f.stribeck_velocity = sec.number("stribeck_velocity", f.stribeck_velocity, Range::positive());
  f.viscous = sec.number("viscous", f.viscous, Range::non_negative());
  f.smoothing_velocity = sec.number("smoothing_velocity", f.smoothing_velocity, Range::positive());
  sec.finish();
}

void read_hysteresis(ConfigSection sec, HysteresisParams& h) {
  h.enabled = sec.boolean("enabled", h.enabled);
  h.elements = static_cast<int>(sec.integer("elements", h.elements, 1, 50));
  h.width = sec.number("width", h.width, Range::non_negative());
  h.p_ref = sec.number("p_ref", h.p_ref, Range::positive());
  h.slip_range = sec.number("slip_range", h.slip_range, Range::positive());
  h.sharpness = static_cast<int>(sec.integer("sharpness", h.sharpness, 1, 64));
  sec.finish();
}

/// The rig's own arm: the paper's arm scaled by 1/20 (P1 = 0.05, P2 = 0.1 kg m², l = 0.25 m,
/// i.e. m1 = 0.8 kg, m2 = 1.6 kg at the link tips), horizontal like the paper's study (G = 0).
/// The paper's P1 = 1, P2 = 2 kg m² would need ≈ 36 N m at its step accelerations; the muscle
/// pairs give ≈ 4–9 N m at 4 bar. docs/rig-loop.md "The rig scenario".
PamRigConfig rig_defaults() {
  PamRigConfig r;
  r.arm = TwoLinkParams{0.05, 0.1, 0.25, false, 9.81};
  return r;
}

void read_rig(ConfigSection& sec, PamRigConfig& r) {
  read_two_link(sec, r.arm);
  r.payload = sec.number("payload", r.payload, Range::non_negative());
  r.supply_pressure = sec.number("supply_pressure", r.supply_pressure, {0.0, 1.0e6, false, false});
  if (sec.has("supply_schedule")) {
    auto ss = sec.section("supply_schedule");
    r.supply_schedule.t = ss.vector("t", {}, 0);
    r.supply_schedule.v = ss.list("p", {}, r.supply_schedule.t.size(), {0.0, 1.0e6, false, false});
    if (r.supply_schedule.t.empty()) ss.fail("t", "needs at least one time point");
    for (std::size_t i = 1; i < r.supply_schedule.t.size(); ++i)
      if (!(r.supply_schedule.t[i] > r.supply_schedule.t[i - 1])) ss.fail("t", "must be strictly increasing");
    ss.finish();
  }
  r.atmospheric_pressure = sec.number("atmospheric_pressure", r.atmospheric_pressure, Range::positive());
  r.temperature = sec.number("temperature", r.temperature, Range::positive());
  r.polytropic_index = sec.number("polytropic_index", r.polytropic_index, Range::closed(1.0, 1.4));
  r.initial_pressure = sec.number("initial_pressure", r.initial_pressure, Range::non_negative());
  r.initial_mode = sec.choice("initial_mode", r.initial_mode == InitialPressure::Balanced ? "balanced" : "equal",
                              {"balanced", "equal"}) == "balanced"
                       ? InitialPressure::Balanced
                       : InitialPressure::Equal;
  // Joint-level parameters apply to every joint.
  PamJointConfig j = r.joints[0];
  j.pulley_radius = sec.number("pulley_radius", j.pulley_radius, Range::positive());
  j.kappa0 = sec.number("kappa0", j.kappa0, Range::non_negative());
  read_muscle(sec.section("muscle"), j.muscle);
  read_valve(sec.section("valve"), j.valve);
  read_friction(sec.section("friction"), j.friction);
  read_hysteresis(sec.section("hysteresis"), j.hysteresis);
  for (auto& jj : r.joints) jj = j;
  // The joints' safety valves (the safe actions vent and equalise): read only when given, so a
  // scenario without them keeps its effective config.
  sec.allow("safety_valve");
  if (sec.has("safety_valve")) {
    ConfigSection sv = sec.section("safety_valve");
    auto& v = r.safety_valve;
    v.sonic_conductance = sv.number("sonic_conductance", v.sonic_conductance, {0.0, 1e-5, true, false});
    v.critical_ratio = sv.number("critical_ratio", v.critical_ratio, {0.0, 0.99, false, false});
    v.equalise_pressure = sv.number("equalise_pressure", v.equalise_pressure, {0.0, 1.0e6, false, false});
    if (v.equalise_pressure > r.supply_pressure)
      sv.fail("equalise_pressure", "must not exceed the supply pressure (" + std::to_string(r.supply_pressure) +
                                       " Pa gauge; 0 = half of it)");
    sv.finish();
  }
}

}  // namespace

void read_plant(ConfigSection sec, PlantConfig& p) {
  p.type = sec.choice("type", p.type, {"two-link", "serial", "pam-rig"});
  if (p.type == "two-link") {
    read_two_link(sec, p.arm);
  } else if (p.type == "pam-rig") {
    p.rig = rig_defaults();
    read_rig(sec, p.rig);
  } else {
    if (!sec.is_list("links"))
      sec.fail("links", "required for type serial: a list of {length, mass, com, inertia} per link, base to tip");
    p.serial.links.clear();
    for (auto& item : sec.section_list("links")) {
      SerialLink l;
      l.length = item.number("length", l.length, Range::positive());
      l.mass = item.number("mass", l.mass, Range::non_negative());
      l.com = item.number("com", l.length, Range::closed(0.0, l.length));
      l.inertia = item.number("inertia", l.inertia, Range::non_negative());
      item.finish();
      p.serial.links.push_back(l);
    }
    if (p.serial.links.size() > 12) sec.fail("links", "at most 12 links");
    p.serial.gravity = sec.boolean("gravity", p.serial.gravity);
    p.serial.g = sec.number("g", p.serial.g, Range::non_negative());
    try {
      p.serial.validate();
    } catch (const std::invalid_argument& e) {
      sec.fail("links", e.what());
    }
  }
  const std::size_t n = p.dof();
  if (p.q0.size() != n) p.q0.assign(n, 0.0);
  if (p.dq0.size() != n) p.dq0.assign(n, 0.0);
  p.q0 = sec.vector("initial_q", p.q0, n);
  p.dq0 = sec.vector("initial_dq", p.dq0, n);
  p.start_on_reference = sec.boolean("start_on_reference", p.start_on_reference);
  p.disturbances.clear();
  if (sec.has("disturbances")) {
    if (!sec.is_list("disturbances")) sec.fail("disturbances", "expected a list of {joint, start, duration, torque}");
    for (auto& item : sec.section_list("disturbances")) {
      TorquePulse d;
      d.joint = static_cast<std::size_t>(item.integer("joint", 1, 1, static_cast<long>(n)) - 1);
      d.start = item.number("start", d.start, Range::non_negative());
      d.duration = item.number("duration", d.duration, Range::positive());
      d.torque = item.number("torque", d.torque, {-1e6, 1e6, false, false});
      item.finish();
      p.disturbances.push_back(d);
    }
  }
  if (p.type == "pam-rig") {
    p.rig.q0 = p.q0;
    p.rig.dq0 = p.dq0;
    p.rig.disturbances = p.disturbances;
    try {
      p.rig.validate();
      PamArmPlant probe(p.rig);  // also checks the initial pressure balance
    } catch (const std::invalid_argument& e) {
      sec.fail("type", std::string("invalid PAM rig: ") + e.what());
    }
  }
  sec.finish();
}

}  // namespace pamctl::io
