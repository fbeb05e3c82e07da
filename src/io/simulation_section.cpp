/// @file simulation_section.cpp
/// simulation, sensors, actuator, supervisor, faults and metrics.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "sections.hpp"

namespace pamctl::io {

void read_sensors(ConfigSection sec, SensorConfig& c, bool rig) {
  c.encoder_counts = sec.integer("encoder_counts", c.encoder_counts, 0, 1L << 40);
  c.noise_std = sec.number("noise_std", c.noise_std, {0.0, 1.0, false, false});
  c.noise_seed = static_cast<std::uint64_t>(sec.integer("noise_seed", static_cast<long>(c.noise_seed), 0, 1L << 62));
  c.delay = static_cast<int>(sec.integer("delay", c.delay, 0, 10000));
  const std::string v =
      sec.choice("velocity", velocity_source_name(c.velocity), {"true", "difference", "levant", "kalman"});
  c.velocity = v == "true"     ? VelocitySource::True
               : v == "levant" ? VelocitySource::Levant
               : v == "kalman" ? VelocitySource::Kalman
                               : VelocitySource::Difference;
  c.velocity_cutoff_hz = sec.number("velocity_cutoff", c.velocity_cutoff_hz, Range::positive());
  // Each estimator's own key is read (and written to the effective config) only when that
  // estimator is chosen, so the config of a true/difference run holds neither.
  const auto own_key = [&](const std::string& key, VelocitySource owner, double& value, Range r) {
    sec.allow(key);
    if (c.velocity == owner)
      value = sec.number(key, value, r);
    else if (sec.has(key))
      sec.fail(key,
               std::string("applies only with velocity: ") + velocity_source_name(owner) + " (velocity is " + v + ")");
  };
  own_key("velocity_lipschitz", VelocitySource::Levant, c.velocity_lipschitz, {0.0, 1e6, true, false});
  own_key("velocity_process_noise", VelocitySource::Kalman, c.velocity_process_noise, {0.0, 1e12, true, false});
  c.pressure = sec.boolean("pressure", c.pressure);
  if (c.pressure && !rig) sec.fail("pressure", "pressure sensors need plant type pam-rig");
  c.pressure_noise_std = sec.number("pressure_noise_std", c.pressure_noise_std, {0.0, 1e6, false, false});
  sec.finish();
}

void read_actuator(ConfigSection sec, ActuatorConfig& a, bool rig) {
  a.dac_bits = static_cast<int>(sec.integer("dac_bits", a.dac_bits, 0, 31));
  a.torque_limit = sec.number("torque_limit", a.torque_limit, Range::non_negative());
  if (a.dac_bits > 0 && !rig && !(a.torque_limit > 0.0))
    sec.fail("dac_bits", "a D/A converter on a torque-driven plant needs a finite torque_limit");
  sec.finish();
}

SafeAction read_safe_action(ConfigSection& sec, const std::string& key, SafeAction def, bool rig) {
  const std::string v = sec.choice(key, std::string(to_string(def)), {"hold", "vent", "equalise"});
  const SafeAction a = v == "vent" ? SafeAction::Vent : v == "equalise" ? SafeAction::Equalise : SafeAction::Hold;
  if (a != SafeAction::Hold && !rig)
    sec.fail(key, "'" + v + "' needs plant type pam-rig (its safety valves); a torque-driven arm has hold only");
  return a;
}

void read_supervisor(ConfigSection sec, SupervisorConfig& v, SafeActionConfig& a, bool rig) {
  v.enabled = sec.boolean("enabled", v.enabled);
  v.max_velocity = sec.number("max_velocity", v.max_velocity, Range::positive());
  v.stale_time = sec.number("stale_time", v.stale_time, Range::positive());
  v.stale_motion = sec.number("stale_motion", v.stale_motion, Range::positive());
  v.stale_command = sec.number("stale_command", v.stale_command, Range::positive());
  v.tracking_limit = sec.number("tracking_limit", v.tracking_limit, Range::non_negative());
  v.tracking_time = sec.number("tracking_time", v.tracking_time, Range::positive());
  v.saturation_time = sec.number("saturation_time", v.saturation_time, Range::positive());
  v.freeze_on_saturation = sec.boolean("freeze_on_saturation", v.freeze_on_saturation);
  v.safe_state = sec.boolean("safe_state", v.safe_state);
  v.hold_missing = static_cast<std::size_t>(sec.integer("hold_missing", static_cast<long>(v.hold_missing), 0, 1000000));
  sec.allow("safe_action");  // read only when given: a scenario without it keeps its effective config
  if (sec.has("safe_action")) a.checks = read_safe_action(sec, "safe_action", a.checks, rig);
  sec.finish();
}

namespace {

// The scenario's fault types: the name, the type and whether it needs plant type pam-rig.
struct FaultKind {
  const char* name;
  FaultType type;
  bool rig;
};
constexpr std::array<FaultKind, 12> kFaultKinds{{{"encoder-dropout", FaultType::EncoderDropout, false},
                                                 {"encoder-stuck", FaultType::EncoderStuck, false},
                                                 {"actuator-stuck", FaultType::ActuatorStuck, false},
                                                 {"valve-stuck", FaultType::ActuatorStuck, true},
                                                 {"supply-loss", FaultType::SupplyLoss, true},
                                                 {"command-limit", FaultType::CommandLimit, false},
                                                 {"muscle-leak", FaultType::MuscleLeak, true},
                                                 {"muscle-burst", FaultType::MuscleBurst, true},
                                                 {"valve-blockage", FaultType::ValveBlockage, true},
                                                 {"encoder-slip", FaultType::EncoderSlip, false},
                                                 {"encoder-gain", FaultType::EncoderGain, false},
                                                 {"coupling-backlash", FaultType::CouplingBacklash, true}}};

const FaultKind& fault_kind(ConfigSection& item) {
  std::vector<std::string> names;
  for (const auto& k : kFaultKinds) names.emplace_back(k.name);
  const std::string t = item.choice("type", "encoder-dropout", names);
  for (const auto& k : kFaultKinds)
    if (t == k.name) return k;
  return kFaultKinds[0];  // (choice() allowed only these)
}

// The fault models of issue 34 (docs/rig-robustness.md "Fault models"): what `value` is, its
// bounds and its default (NaN: required).
struct ValueSpec {
  const char* what;
  Range range;
  double def;
};
bool is_model(FaultType t) {
  return t == FaultType::MuscleLeak || t == FaultType::MuscleBurst || t == FaultType::ValveBlockage ||
         t == FaultType::EncoderSlip || t == FaultType::EncoderGain || t == FaultType::CouplingBacklash;
}
ValueSpec model_value(FaultType t) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  switch (t) {
    case FaultType::MuscleLeak:
      return {"the leak's sonic conductance in m^3/(s Pa)", {0.0, 1e-6, true, false}, nan};
    case FaultType::MuscleBurst:
      return {"the burst's sonic conductance in m^3/(s Pa)", {0.0, 1e-6, true, false}, 2.75e-8};
    case FaultType::ValveBlockage:
      return {"the fraction of the valve's conductance left", {0.0, 1.0, true, false}, nan};
    case FaultType::EncoderSlip:
      return {"the angle the reading loses in rad", Range::closed(-2.0 * std::numbers::pi, 2.0 * std::numbers::pi),
              nan};
    case FaultType::EncoderGain:
      return {"the gain's drift rate in 1/s", Range::closed(-1.0, 1.0), nan};
    default:
      return {"the dead band's width in rad", {0.0, 0.5, true, false}, nan};
  }
}

void read_model_value(ConfigSection& item, const std::string& t, Fault& f) {
  const ValueSpec v = model_value(f.type);
  const std::string need = v.what + std::string(", ") + v.range.bound_text();
  if (std::isnan(v.def) && !item.has("value")) item.fail("value", "required for " + t + ": " + need);
  f.value = item.number("value", std::isnan(v.def) ? 0.0 : v.def);
  if (!v.range.contains(f.value)) item.fail("value", t + " needs " + need + " (got " + number_text(f.value) + ")");
}

// `muscle` (muscle-leak, muscle-burst) and `ramp` (muscle-leak): refused on the other types.
void read_leak_keys(ConfigSection& item, const std::string& t, Fault& f) {
  if (f.type == FaultType::MuscleLeak || f.type == FaultType::MuscleBurst)
    f.antagonist = item.choice("muscle", "agonist", {"agonist", "antagonist"}) == "antagonist";
  else if (item.has("muscle"))
    item.fail("muscle", "applies only to type muscle-leak or muscle-burst (agonist or antagonist; type is " + t + ")");
  if (f.type == FaultType::MuscleLeak)
    f.ramp = item.number("ramp", 0.0, {0.0, 1e7, false, false});
  else if (item.has("ramp"))
    item.fail("ramp", "applies only to type muscle-leak (the seconds to the full leak; type is " + t + ")");
}

// `value` of the first five types (encoder-dropout ... command-limit).
void read_classic_value(ConfigSection& item, const std::string& t, Fault& f) {
  const bool needs_value = f.type == FaultType::ActuatorStuck || f.type == FaultType::CommandLimit;
  if (needs_value && !item.has("value"))
    item.fail("value", t == "command-limit" ? "required: the largest |u - neutral| the actuator delivers"
                                            : "required: the held input (volts for a valve, N m for torque)");
  const double def = f.type == FaultType::SupplyLoss ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  if (item.has("value") || f.type == FaultType::SupplyLoss)
    f.value = item.number("value", std::isnan(def) ? 0.0 : def, {-1e7, 1e7, false, false});
  if (f.type == FaultType::CommandLimit && !(f.value >= 0.0)) item.fail("value", "must be >= 0");
  if (f.type == FaultType::SupplyLoss && f.value < 0.0) item.fail("value", "must be >= 0 Pa (gauge)");
}

}  // namespace

void read_faults(ConfigSection& top, std::vector<Fault>& faults, std::size_t n, bool rig, double duration) {
  faults.clear();
  top.allow("faults");
  if (!top.has("faults")) return;
  if (!top.is_list("faults")) top.fail("faults", "expected a list of {type, joint, start, end, value}");
  for (auto& item : top.section_list("faults")) {
    Fault f;
    const FaultKind& k = fault_kind(item);
    const std::string t = k.name;
    f.type = k.type;
    if (k.rig && !rig)
      item.fail("type", t + " needs plant type pam-rig" + (t == "valve-stuck" ? " (use actuator-stuck)" : ""));
    f.joint = static_cast<std::size_t>(item.integer("joint", 1, 1, static_cast<long>(n)) - 1);
    f.start = item.number("start", 0.0, Range::non_negative());
    f.end = item.number("end", std::max(duration, f.start) + 1.0, Range::non_negative());
    if (!(f.end > f.start)) item.fail("end", "must be greater than start (" + std::to_string(f.start) + ")");
    if (is_model(f.type))
      read_model_value(item, t, f);
    else
      read_classic_value(item, t, f);
    read_leak_keys(item, t, f);
    item.finish();
    faults.push_back(f);
  }
}

void read_simulation(ConfigSection sec, SimulationConfig& s) {
  s.duration = sec.number("duration", s.duration, {0.0, 1e7, true, false});
  s.period = sec.number("period", s.period, {0.0, 1.0, true, false});
  s.integrator =
      sec.choice("integrator", s.integrator == Integrator::Rk4 ? "rk4" : "dopri5", {"rk4", "dopri5"}) == "rk4"
          ? Integrator::Rk4
          : Integrator::Dopri5;
  s.substeps = static_cast<int>(sec.integer("substeps", s.substeps, 1, 100000));
  sec.allow("max_substeps");  // in the effective config when given or set by the plant's defaults
  if (sec.has("max_substeps") || s.max_substeps > 0)
    s.max_substeps = static_cast<int>(sec.integer("max_substeps", s.max_substeps, 0, 100000));
  // Below these, dopri5's error estimate is rounding noise (double precision: 2.2e-16) and no step passes.
  s.abs_tol = sec.number("abs_tol", s.abs_tol, {1e-14, std::numeric_limits<double>::infinity(), false, false});
  s.rel_tol = sec.number("rel_tol", s.rel_tol, Range::closed(1e-12, 1.0));
  s.divergence_limit = sec.number("divergence_limit", s.divergence_limit, Range::positive());
  s.error_limit = sec.number("error_limit", s.error_limit, Range::positive());
  s.log_every = static_cast<int>(sec.integer("log_every", s.log_every, 1, 1000000));
  sec.allow("max_log_mib");  // in the effective config only when given (it changes no result)
  if (sec.has("max_log_mib"))
    s.max_log_mib =
        sec.number("max_log_mib", s.max_log_mib, {1.0, std::numeric_limits<double>::infinity(), false, false});
  if (s.duration / s.period > 1e9) sec.fail("duration", "duration / period exceeds 1e9 samples");
  sec.finish();
}

void read_metrics(ConfigSection sec, MetricsConfig& m, const ConfigSection& sim, double duration,
                  Eigen::VectorXd& surface_lambda, std::size_t n) {
  m.t_from = sec.number("from", m.t_from, Range::non_negative());
  if (m.t_from >= duration) {  // named at the duration the user wrote, else at metrics.from
    const std::string d = number_text(duration), f = number_text(m.t_from);
    const std::string what =
        "the run (simulation.duration = " + d + " s" + (sim.has("duration") ? "" : ", the default") +
        ") ends before the metrics window starts (metrics.from = " + f + " s); make simulation.duration longer than " +
        f + " s or metrics.from smaller than " + d + " s";
    sim.has("duration") ? sim.fail("duration", what) : sec.fail("from", what);
  }
  m.t_to = sec.number("to", std::min(m.t_to, duration), Range::non_negative());
  if (m.t_to <= m.t_from) sec.fail("to", "must be greater than 'from' (" + std::to_string(m.t_from) + ")");
  m.hf_cutoff_hz = sec.number("hf_cutoff", m.hf_cutoff_hz, Range::positive());
  // λ of the logged s (and rms_s) for a law without its own sliding surface (pid, ctc); a law
  // with one logs its own s. 2 per joint: the paper's λ.
  surface_lambda = to_eigen(sec.vector("surface_lambda", std::vector<double>(n, 2.0), n, Range::positive()));
  sec.finish();
}

}  // namespace pamctl::io
