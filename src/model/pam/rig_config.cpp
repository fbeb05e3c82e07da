/// @file rig_config.cpp
/// The rig's configuration (model/pam/rig_config.hpp): the supply schedule and validate(), one
/// check per part (arm and gas, disturbances, then per joint its muscle, valve, friction,
/// hysteresis and initial state), run in that order so the first bad field is the one reported.

#include "pamctl/model/pam/rig_config.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "local.hpp"
#include "pamctl/model/pam/plant.hpp"

namespace pamctl {

using pam::local::finite;
using pam::local::require;

constexpr double kDeg = std::numbers::pi / 180.0;

// ---- schedule -----------------------------------------------------------------

double PiecewiseLinear::operator()(double time) const noexcept {
  if (t.empty()) return 0.0;
  if (time <= t.front()) return v.front();
  if (time >= t.back()) return v.back();
  const auto it = std::upper_bound(t.begin(), t.end(), time);
  const auto i = static_cast<std::size_t>(it - t.begin());  // t[i-1] <= time < t[i]
  const double w = (time - t[i - 1]) / (t[i] - t[i - 1]);
  return v[i - 1] + w * (v[i] - v[i - 1]);
}

double PamRigConfig::supply_at(double t) const noexcept {
  if (supply_hook) return supply_hook(t);
  if (!supply_schedule.empty()) return supply_schedule(t);
  return supply_pressure;
}

// ---- validation ---------------------------------------------------------------

namespace {

// The arm, the supply, the gas and the initial state's sizes and pressure.
void check_rig(const PamRigConfig& c) {
  require(finite(c.payload) && c.payload >= 0.0, "payload", "must be >= 0 kg");
  require(finite(c.arm.P1) && c.arm.P1 > 0.0, "arm.P1", "must be > 0");
  require(finite(c.arm.P2) && c.arm.P2 > 0.0, "arm.P2", "must be > 0");
  require(finite(c.arm.length) && c.arm.length > 0.0, "arm.length", "must be > 0");
  require(finite(c.arm.g), "arm.g", "must be finite");
  require(!c.joints.empty() && c.joints.size() <= PamArmPlant::kMaxJoints, "joints",
          "needs 1.." + std::to_string(PamArmPlant::kMaxJoints) + " entries");
  require(finite(c.supply_pressure) && c.supply_pressure >= 0.0, "supply_pressure", "must be >= 0 Pa (gauge)");
  const PiecewiseLinear& s = c.supply_schedule;
  if (!s.empty()) {
    require(s.t.size() == s.v.size(), "supply_schedule", "t and v differ in size");
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      require(finite(s.t[i]), "supply_schedule.t", "must be finite");
      require(i == 0 || s.t[i] > s.t[i - 1], "supply_schedule.t", "must be strictly increasing");
      require(finite(s.v[i]) && s.v[i] >= 0.0, "supply_schedule.v", "must be >= 0 Pa (gauge)");
    }
  } else {
    require(s.v.empty(), "supply_schedule", "t and v differ in size");
  }
  require(finite(c.atmospheric_pressure) && c.atmospheric_pressure > 0.0, "atmospheric_pressure", "must be > 0 Pa");
  require(finite(c.temperature) && c.temperature > 0.0, "temperature", "must be > 0 K");
  require(finite(c.polytropic_index) && c.polytropic_index >= 1.0 && c.polytropic_index <= 1.4, "polytropic_index",
          "must lie in [1, 1.4]");
  require(finite(c.gas_constant) && c.gas_constant > 0.0, "gas_constant", "must be > 0");
  require(finite(c.reference_density) && c.reference_density > 0.0, "reference_density", "must be > 0");
  require(finite(c.reference_temperature) && c.reference_temperature > 0.0, "reference_temperature", "must be > 0");
  require(c.q0.size() == c.joints.size(), "q0", "needs one entry per joint");
  require(c.dq0.size() == c.joints.size(), "dq0", "needs one entry per joint");
  require(finite(c.initial_pressure) && c.initial_pressure >= 0.0 && c.initial_pressure <= c.supply_at(0.0),
          "initial_pressure", "must lie in [0, supply pressure at t = 0] (gauge)");
}

void check_disturbances(const PamRigConfig& c) {
  for (std::size_t i = 0; i < c.disturbances.size(); ++i) {
    const auto& d = c.disturbances[i];
    const std::string f = "disturbances[" + std::to_string(i) + "]";
    require(d.joint < c.joints.size(), f + ".joint",
            "must name one of the " + std::to_string(c.joints.size()) + " joints");
    require(finite(d.start) && finite(d.torque) && finite(d.duration) && d.duration >= 0.0, f,
            "start, duration (>= 0) and torque must be finite");
  }
}

// The injected hardware faults: joint, window and value of each.
void check_faults(const PamRigConfig& c) {
  using Kind = PamPlantFault::Kind;
  for (std::size_t i = 0; i < c.faults.size(); ++i) {
    const auto& f = c.faults[i];
    const std::string p = "faults[" + std::to_string(i) + "]";
    require(f.joint < c.joints.size(), p + ".joint",
            "must name one of the " + std::to_string(c.joints.size()) + " joints");
    require(finite(f.start) && !std::isnan(f.end) && f.end > f.start, p + ".end", "must be greater than start");
    require(f.kind == Kind::Leak || f.kind == Kind::Blockage || f.kind == Kind::Backlash, p + ".kind",
            "must be leak, blockage or backlash");
    if (f.kind == Kind::Leak)
      require(finite(f.value) && f.value > 0.0, p + ".value", "must be a sonic conductance > 0 m^3/(s Pa)");
    if (f.kind == Kind::Blockage)
      require(finite(f.value) && f.value > 0.0 && f.value <= 1.0, p + ".value", "must lie in (0, 1]");
    if (f.kind == Kind::Backlash)
      require(finite(f.value) && f.value > 0.0, p + ".value", "must be a dead-band width > 0 rad");
    require(finite(f.ramp) && f.ramp >= 0.0, p + ".ramp", "must be >= 0 s");
  }
}

// The pulley, the muscle and the pre-contraction of joint prefix `p` ("joints[j].").
void check_muscle(const PamJointConfig& J, const std::string& p) {
  require(finite(J.pulley_radius) && J.pulley_radius > 0.0, p + "pulley_radius", "must be > 0 m");
  require(finite(J.neutral_angle), p + "neutral_angle", "must be finite");
  const auto& m = J.muscle;
  require(finite(m.l0) && m.l0 > 0.0, p + "muscle.l0", "must be > 0 m");
  require(finite(m.r0) && m.r0 > 0.0, p + "muscle.r0", "must be > 0 m");
  // a > b needs 3 cos²α0 > 1, i.e. α0 below the neutral braid angle 54.7356°.
  require(finite(m.alpha0_deg) && m.alpha0_deg > 0.0 && m.alpha0_deg < 54.7356, p + "muscle.alpha0_deg",
          "must lie in (0, 54.7356) deg");
  const double a0 = m.alpha0_deg * kDeg;
  const double eps_cap = 1.0 - std::sqrt(std::pow(std::tan(a0), 2) / (3.0 * std::pow(std::sin(a0), 2)));
  require(finite(m.eps_max) && m.eps_max > 0.0 && m.eps_max <= eps_cap, p + "muscle.eps_max",
          "must lie in (0, " + std::to_string(eps_cap) + "] (Tondu-Lopez k >= 1)");
  require(finite(m.dead_volume) && m.dead_volume > 0.0, p + "muscle.dead_volume", "must be > 0 m^3");
  require(finite(m.wall_stiffness) && m.wall_stiffness >= 0.0, p + "muscle.wall_stiffness", "must be >= 0");
  require(finite(m.wall_damping) && m.wall_damping >= 0.0, p + "muscle.wall_damping", "must be >= 0");
  require(finite(m.force_scale) && m.force_scale > 0.0, p + "muscle.force_scale", "must be > 0");
  require(finite(J.kappa0) && J.kappa0 >= 0.0 && J.kappa0 < m.eps_max, p + "kappa0", "must lie in [0, eps_max)");
}

// The pressure regulators of a joint whose valve type is pressure; `supply0` = P_s(0) gauge.
void check_regulator(const ValveParams& v, const std::string& p, double supply0) {
  const auto& g = v.regulator;
  require(finite(g.pressure_range) && g.pressure_range >= 0.0, p + "valve.pressure_range",
          "must be >= 0 Pa (gauge; 0 = the supply pressure)");
  require(pam::regulator_range(v, supply0) > 0.0, p + "valve.pressure_range",
          "is 0 (= the supply pressure) and the supply pressure at t = 0 is 0: set it > 0 Pa");
  require(g.order == 1 || g.order == 2, p + "valve.order", "must be 1 or 2");
  require(finite(g.time_constant) && g.time_constant > 0.0, p + "valve.time_constant", "must be > 0 s");
  if (g.order == 2)
    require(finite(g.command_time_constant) && g.command_time_constant > 0.0, p + "valve.command_time_constant",
            "must be > 0 s");
  require(finite(g.dead_band) && g.dead_band >= 0.0 && g.dead_band < 0.5, p + "valve.dead_band",
          "must lie in [0, 0.5) (a fraction of the input range)");
  require(finite(g.hysteresis) && g.hysteresis >= 0.0 && g.hysteresis < 1.0, p + "valve.hysteresis_band",
          "must lie in [0, 1) (a fraction of the pressure range)");
  require(finite(g.blend) && g.blend >= 0.0 && g.blend < 1.0, p + "valve.blend",
          "must lie in [0, 1) (a fraction of the pressure range)");
}

void check_valve(const ValveParams& v, const std::string& p, double supply0) {
  require(finite(v.sonic_conductance) && v.sonic_conductance > 0.0, p + "valve.sonic_conductance", "must be > 0");
  require(finite(v.critical_ratio) && v.critical_ratio >= 0.0 && v.critical_ratio < 1.0, p + "valve.critical_ratio",
          "must lie in [0, 1)");
  require(finite(v.laminar_ratio) && v.laminar_ratio > v.critical_ratio && v.laminar_ratio < 1.0,
          p + "valve.laminar_ratio", "must lie in (critical_ratio, 1)");
  require(finite(v.leakage_conductance) && v.leakage_conductance >= 0.0, p + "valve.leakage_conductance",
          "must be >= 0");
  require(finite(v.bandwidth_hz) && v.bandwidth_hz > 0.0, p + "valve.bandwidth_hz", "must be > 0 Hz");
  require(finite(v.dead_band) && v.dead_band >= 0.0, p + "valve.dead_band", "must be >= 0");
  require(finite(v.blend) && v.blend >= 0.0 && v.dead_band + v.blend < 1.0, p + "valve.blend",
          "must be >= 0 with dead_band + blend < 1");
  require(finite(v.u_min) && finite(v.u_centre) && finite(v.u_max) && v.u_min < v.u_centre && v.u_centre < v.u_max,
          p + "valve.u_centre", "needs u_min < u_centre < u_max");
  require(v.type == ValveType::Flow || v.type == ValveType::Pressure, p + "valve.type", "must be flow or pressure");
  if (v.type == ValveType::Pressure) check_regulator(v, p, supply0);
}

void check_friction(const FrictionParams& f, const std::string& p) {
  require(finite(f.coulomb) && f.coulomb >= 0.0, p + "friction.coulomb", "must be >= 0");
  require(finite(f.stiction) && f.stiction >= 0.0, p + "friction.stiction", "must be >= 0");
  require(finite(f.stribeck_velocity) && f.stribeck_velocity > 0.0, p + "friction.stribeck_velocity", "must be > 0");
  require(finite(f.viscous) && f.viscous >= 0.0, p + "friction.viscous", "must be >= 0");
  require(finite(f.smoothing_velocity) && f.smoothing_velocity > 0.0, p + "friction.smoothing_velocity", "must be > 0");
}

void check_hysteresis(const HysteresisParams& h, const std::string& p) {
  if (!h.enabled) return;
  require(h.elements >= 1 && h.elements <= 64, p + "hysteresis.elements", "must lie in [1, 64]");
  require(finite(h.width) && h.width >= 0.0, p + "hysteresis.width", "must be >= 0 N");
  require(finite(h.p_ref) && h.p_ref > 0.0, p + "hysteresis.p_ref", "must be > 0 Pa");
  require(finite(h.slip_range) && h.slip_range > 0.0, p + "hysteresis.slip_range", "must be > 0");
  require(h.sharpness >= 1 && h.sharpness <= 64, p + "hysteresis.sharpness", "must lie in [1, 64]");
}

// Initial state of joint j inside the muscles' domain 0 <= eps < eps_max.
void check_initial_state(const PamRigConfig& c, std::size_t j) {
  const auto& J = c.joints[j];
  const auto& m = J.muscle;
  const double th = c.q0[j] - J.neutral_angle;
  const double e_ag = J.kappa0 + J.pulley_radius * th / m.l0, e_an = J.kappa0 - J.pulley_radius * th / m.l0;
  require(finite(c.q0[j]) && e_ag >= 0.0 && e_ag < m.eps_max && e_an >= 0.0 && e_an < m.eps_max,
          "q0[" + std::to_string(j) + "]", "puts a muscle outside 0 <= eps < eps_max");
  require(finite(c.dq0[j]), "dq0[" + std::to_string(j) + "]", "must be finite");
}

void check_safety_valve(const PamRigConfig& c) {
  const auto& s = c.safety_valve;
  require(finite(s.sonic_conductance) && s.sonic_conductance > 0.0, "safety_valve.sonic_conductance", "must be > 0");
  require(finite(s.critical_ratio) && s.critical_ratio >= 0.0 && s.critical_ratio < 0.999,
          "safety_valve.critical_ratio", "must lie in [0, 0.999)");
  require(finite(s.equalise_pressure) && s.equalise_pressure >= 0.0, "safety_valve.equalise_pressure",
          "must be >= 0 Pa");
}

}  // namespace

void PamRigConfig::validate() const {
  check_rig(*this);
  check_safety_valve(*this);
  check_disturbances(*this);
  check_faults(*this);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const auto& J = joints[j];
    const std::string p = "joints[" + std::to_string(j) + "].";
    check_muscle(J, p);
    check_valve(J.valve, p, supply_at(0.0));
    check_friction(J.friction, p);
    check_hysteresis(J.hysteresis, p);
    check_initial_state(*this, j);
  }
}

}  // namespace pamctl
