#include "pamctl/io/scenario.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/input_file.hpp"
#include "pamctl/io/result_name.hpp"

namespace pamctl {

namespace {

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

Eigen::VectorXd repeat(const Eigen::VectorXd& v, std::size_t n) {
  return Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), v.size() ? v[0] : 0.0);
}
Eigen::MatrixXd repeat_diag(const Eigen::MatrixXd& m, std::size_t n) {
  const auto N = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(N, N, m.size() ? m(0, 1) : 0.0);
  out.diagonal().setConstant(m.size() ? m(0, 0) : 0.0);
  return out;
}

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

void read_valve(ConfigSection sec, ValveParams& v) {
  v.sonic_conductance = sec.number("sonic_conductance", v.sonic_conductance, Range::positive());
  v.critical_ratio = sec.number("critical_ratio", v.critical_ratio, {0.0, 1.0, false, true});
  v.laminar_ratio = sec.number("laminar_ratio", v.laminar_ratio, {0.0, 1.0, true, true});
  v.leakage_conductance = sec.number("leakage_conductance", v.leakage_conductance, Range::non_negative());
  v.bandwidth_hz = sec.number("bandwidth", v.bandwidth_hz, Range::positive());
  v.dead_band = sec.number("dead_band", v.dead_band, {0.0, 1.0, false, true});
  v.blend = sec.number("blend", v.blend, {0.0, 1.0, true, true});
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
/// pairs give ≈ 4–9 N m at 4 bar. docs/pam-model.md "The rig scenario".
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
    r.supply_schedule.v = ss.vector("p", {}, r.supply_schedule.t.size(), {0.0, 1.0e6, false, false});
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
}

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

void read_sensors(ConfigSection sec, SensorConfig& c, bool rig) {
  c.encoder_counts = sec.integer("encoder_counts", c.encoder_counts, 0, 1L << 40);
  c.noise_std = sec.number("noise_std", c.noise_std, {0.0, 1.0, false, false});
  c.noise_seed = static_cast<std::uint64_t>(sec.integer("noise_seed", static_cast<long>(c.noise_seed), 0, 1L << 62));
  c.delay = static_cast<int>(sec.integer("delay", c.delay, 0, 10000));
  c.velocity = sec.choice("velocity", c.velocity == VelocitySource::True ? "true" : "difference",
                          {"true", "difference"}) == "true"
                   ? VelocitySource::True
                   : VelocitySource::Difference;
  c.velocity_cutoff_hz = sec.number("velocity_cutoff", c.velocity_cutoff_hz, Range::positive());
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

void read_supervisor(ConfigSection sec, SupervisorConfig& v) {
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
  sec.finish();
}

void read_faults(ConfigSection& top, std::vector<Fault>& faults, std::size_t n, bool rig, double duration) {
  faults.clear();
  top.allow("faults");
  if (!top.has("faults")) return;
  if (!top.is_list("faults")) top.fail("faults", "expected a list of {type, joint, start, end, value}");
  for (auto& item : top.section_list("faults")) {
    Fault f;
    const std::string t = item.choice(
        "type", "encoder-dropout",
        {"encoder-dropout", "encoder-stuck", "actuator-stuck", "valve-stuck", "supply-loss", "command-limit"});
    f.type = t == "encoder-dropout"                        ? FaultType::EncoderDropout
             : t == "encoder-stuck"                        ? FaultType::EncoderStuck
             : t == "actuator-stuck" || t == "valve-stuck" ? FaultType::ActuatorStuck
             : t == "supply-loss"                          ? FaultType::SupplyLoss
                                                           : FaultType::CommandLimit;
    if (t == "valve-stuck" && !rig) item.fail("type", "valve-stuck needs plant type pam-rig (use actuator-stuck)");
    if (f.type == FaultType::SupplyLoss && !rig) item.fail("type", "supply-loss needs plant type pam-rig");
    f.joint = static_cast<std::size_t>(item.integer("joint", 1, 1, static_cast<long>(n)) - 1);
    f.start = item.number("start", 0.0, Range::non_negative());
    f.end = item.number("end", std::max(duration, f.start) + 1.0, Range::non_negative());
    if (!(f.end > f.start)) item.fail("end", "must be greater than start (" + std::to_string(f.start) + ")");
    const bool needs_value = f.type == FaultType::ActuatorStuck || f.type == FaultType::CommandLimit;
    if (needs_value && !item.has("value"))
      item.fail("value", t == "command-limit" ? "required: the largest |u - neutral| the actuator delivers"
                                              : "required: the held input (volts for a valve, N m for torque)");
    const double def = f.type == FaultType::SupplyLoss ? 0.0 : std::numeric_limits<double>::quiet_NaN();
    if (item.has("value") || f.type == FaultType::SupplyLoss)
      f.value = item.number("value", std::isnan(def) ? 0.0 : def, {-1e7, 1e7, false, false});
    if (f.type == FaultType::CommandLimit && !(f.value >= 0.0)) item.fail("value", "must be >= 0");
    if (f.type == FaultType::SupplyLoss && f.value < 0.0) item.fail("value", "must be >= 0 Pa (gauge)");
    item.finish();
    faults.push_back(f);
  }
}

void read_prefilter(ConfigSection sec, PrefilterConfig& f) {
  f.gain = sec.number("gain", f.gain, Range::positive());
  f.a1 = sec.number("a1", f.a1, Range::positive());
  f.a0 = sec.number("a0", f.a0, Range::positive());
  sec.finish();
}

void read_reference(ConfigSection sec, ReferenceConfig& r, std::size_t n, const std::filesystem::path& base) {
  r.type = sec.choice("type", r.type, {"steps", "sinusoid", "ellipse", "csv"});
  if (r.type == "steps") {
    read_prefilter(sec.section("prefilter"), r.steps.prefilter);
    r.steps.hold = sec.number("hold", r.steps.hold, Range::positive());
    r.steps.levels = sec.matrix("levels", r.steps.levels, n);
    if (r.steps.initial.empty()) r.steps.initial.assign(n, 0.0);
    r.steps.initial = sec.vector("initial", r.steps.initial, n);
  } else if (r.type == "sinusoid") {
    r.sinusoid.offset = sec.vector("offset", r.sinusoid.offset, n);
    r.sinusoid.amplitude = sec.vector("amplitude", r.sinusoid.amplitude, n);
    r.sinusoid.frequency = sec.vector("frequency", r.sinusoid.frequency, n, Range::non_negative());
    r.sinusoid.phase = sec.vector("phase", r.sinusoid.phase, n);
  } else if (r.type == "ellipse") {
    auto& e = r.ellipse;
    e.link_length = sec.number("link_length", e.link_length, Range::positive());
    const auto c = sec.vector("centre", {e.cx, e.cy}, 2);
    const auto a = sec.vector("semi_axes", {e.ax, e.ay}, 2, Range::positive());
    e.cx = c[0];
    e.cy = c[1];
    e.ax = a[0];
    e.ay = a[1];
    e.period = sec.number("period", e.period, Range::positive());
    e.elbow_up = sec.choice("elbow", e.elbow_up ? "up" : "down", {"up", "down"}) == "up";
  } else {
    if (!sec.has("file"))
      sec.fail("file", "required for type csv: path of a CSV with columns t, q1..qn [, dq.., ddq..]");
    const std::string f = sec.text("file", "");
    r.csv_file = std::filesystem::path(f).is_absolute() ? std::filesystem::path(f) : base / f;
  }
  sec.finish();
}

Eigen::MatrixXd to_eigen(const std::vector<std::vector<double>>& m) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(m.size()), static_cast<Eigen::Index>(m.empty() ? 0 : m[0].size()));
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = 0; j < m[i].size(); ++j) out(idx(i), idx(j)) = m[i][j];
  return out;
}
std::vector<std::vector<double>> to_std(const Eigen::MatrixXd& m) {
  std::vector<std::vector<double>> out(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out[static_cast<std::size_t>(i)].push_back(m(i, j));
  return out;
}

Eigen::MatrixXd square(ConfigSection& sec, const std::string& key, const Eigen::MatrixXd& def, std::size_t n, Range r) {
  const auto m = sec.matrix(key, to_std(def), n, r);
  for (const auto& row : m)
    if (row.size() != n) sec.fail(key, "expected " + std::to_string(n) + " rows of " + std::to_string(n) + " numbers");
  return to_eigen(m);
}

const std::vector<std::string> kMfPresets{"paper-eq46", "paper-eq46-5"};

fuzzy::InputPartition read_partition(ConfigSection& sec, const std::string& key, const std::string& def) {
  if (!sec.is_list(key)) {
    const std::string name = sec.choice(key, def, kMfPresets);
    return name == "paper-eq46" ? fuzzy::paper_eq46_partition() : fuzzy::paper_eq46_partition5();
  }
  std::vector<fuzzy::MembershipFunction> mfs;
  for (auto& item : sec.section_list(key)) {
    fuzzy::MembershipFunction mf;
    mf.name = item.text("name", "MF" + std::to_string(mfs.size() + 1));
    const std::string shape =
        item.choice("shape", "gaussian", {"gaussian", "triangular", "sigmoid-left", "sigmoid-right"});
    const std::size_t np = shape == "triangular" ? 3 : 2;
    const auto p = item.vector("params", {}, np);
    mf.shape = shape == "gaussian"       ? fuzzy::MfShape::Gaussian
               : shape == "triangular"   ? fuzzy::MfShape::Triangular
               : shape == "sigmoid-left" ? fuzzy::MfShape::SigmoidLeft
                                         : fuzzy::MfShape::SigmoidRight;
    for (std::size_t i = 0; i < np; ++i) mf.p[i] = p[i];
    try {
      mf.validate();
    } catch (const std::invalid_argument& e) {
      item.fail("params", e.what());
    }
    item.finish();
    mfs.push_back(mf);
  }
  return fuzzy::InputPartition(std::move(mfs));
}

constexpr double kMaxGridValues = 16777216.0;  // 2^24 doubles (128 MiB) of EAFSMC grid consequents

void read_eafsmc(ConfigSection& sec, EafsmcConfig& c, std::size_t n) {
  // Without parameter_set the plant's defaults stay (the tuned preset, or the rig's own set).
  const std::string set =
      sec.choice("parameter_set", c.parameter_set, {"tuned", "paper-corrected", "paper-literal", "rig"});
  if (set == "rig" && c.parameter_set != "rig")
    sec.fail("parameter_set", "'rig' is the PAM rig's own set (plant type pam-rig)");
  if (set != c.parameter_set || sec.has("parameter_set")) c = set == "rig" ? c : eafsmc_preset(set);
  if (static_cast<std::size_t>(c.lambda.size()) != n) {  // presets are written for two joints
    for (auto* v : {&c.lambda, &c.chi_f, &c.chi_h, &c.robust_K, &c.robust_phi}) *v = repeat(*v, n);
    c.chi_b = repeat_diag(c.chi_b, n);
    c.B0 = repeat_diag(c.B0, n);
  }
  c.lambda = to_eigen(sec.vector("lambda", to_std(c.lambda), n, Range::positive()));
  c.mf_grid = read_partition(sec, "mf_grid", "paper-eq46");
  // k functions on n joints make k^n grid rules of n + n^2 consequents each; refuse what the probe
  // below could not allocate (fuzz/fuzz_scenario: 7 functions on 8 joints asked for 3.3 GB).
  const double grid_values =
      std::pow(static_cast<double>(c.mf_grid.size()), static_cast<double>(n)) * static_cast<double>(n + n * n);
  if (grid_values > kMaxGridValues) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4g", grid_values);
    sec.fail("mf_grid", std::to_string(c.mf_grid.size()) + " membership functions on " + std::to_string(n) +
                            " joints make " + buf + " grid consequents; at most 2^24 (use fewer functions or joints)");
  }
  c.mf_single = read_partition(sec, "mf_single", "paper-eq46");
  c.chi_f = to_eigen(sec.vector("chi_f", to_std(c.chi_f), n, Range::non_negative()));
  c.chi_b = square(sec, "chi_b", c.chi_b, n, Range::non_negative());
  c.chi_h = to_eigen(sec.vector("chi_h", to_std(c.chi_h), n, Range::non_negative()));
  c.B0 = square(sec, "B0", c.B0, n, Range::any());
  c.theta_f0 = sec.number("theta_f0", c.theta_f0);
  c.theta_h0 = sec.number("theta_h0", c.theta_h0);
  c.printed_sign =
      sec.choice("adaptation_sign", c.printed_sign ? "printed" : "corrected", {"corrected", "printed"}) == "printed";
  c.tau_in_b_law = sec.boolean("tau_in_b_law", c.tau_in_b_law);
  auto pr = sec.section("projection");
  c.projection = pr.boolean("enabled", c.projection);
  c.sigma_min = pr.number("sigma_min", c.sigma_min, Range::positive());
  c.sigma_max = pr.number("sigma_max", c.sigma_max, Range::positive());
  c.theta_f_max = pr.number("theta_f_max", c.theta_f_max, Range::non_negative());
  c.theta_h_max = pr.number("theta_h_max", c.theta_h_max, Range::non_negative());
  c.skew_max = pr.number("skew_max", c.skew_max, Range::non_negative());
  if (c.projection && c.sigma_max <= c.sigma_min) pr.fail("sigma_max", "must be greater than sigma_min");
  pr.finish();
  auto rb = sec.section("robust");
  c.robust_K = to_eigen(rb.vector("K", to_std(c.robust_K), n, Range::non_negative()));
  c.robust_phi = to_eigen(rb.vector("boundary_layer", to_std(c.robust_phi), n, Range::positive()));
  rb.finish();
  c.lyapunov_s_bound = sec.number("lyapunov_s_bound", c.lyapunov_s_bound, Range::positive());
  c.log_lyapunov = sec.boolean("log_lyapunov", c.log_lyapunov);
  c.sparse_threshold = sec.number("sparse_threshold", c.sparse_threshold, {0.0, 1.0, false, true});
  c.sparse_rule_threshold = sec.number("sparse_rule_threshold", c.sparse_rule_threshold, {0.0, 1.0, false, true});
  try {
    Eafsmc probe(c);  // validates cross-key constraints (B0 inside the projection set, ...)
  } catch (const std::invalid_argument& e) {
    sec.fail("B0", e.what());
  }
}

void read_smc(ConfigSection& sec, ControllerConfig& c, std::size_t n) {
  auto& s = c.smc;
  s.lambda = to_eigen(sec.vector("lambda", to_std(s.lambda), n, Range::positive()));
  s.A = to_eigen(sec.vector("A", to_std(s.A), n, Range::non_negative()));
  s.K = to_eigen(sec.vector("K", to_std(s.K), n, Range::non_negative()));
  s.switching =
      sec.choice("switching", s.switching == Switching::Sign ? "sign" : "saturation", {"sign", "saturation"}) == "sign"
          ? Switching::Sign
          : Switching::Saturation;
  s.phi = to_eigen(sec.vector("boundary_layer", to_std(s.phi), n, Range::positive()));
}

void read_estimate(ConfigSection& sec, ControllerConfig& c) {
  auto est = sec.section("estimate");
  read_two_link(est, c.estimate);
  est.finish();
}

void read_pid(ConfigSection& sec, PidConfig& p, std::size_t n) {
  p.lambda = to_eigen(sec.vector("lambda", to_std(p.lambda), n, Range::positive()));
  p.Kp = to_eigen(sec.vector("Kp", to_std(p.Kp), n, Range::non_negative()));
  p.Ki = to_eigen(sec.vector("Ki", to_std(p.Ki), n, Range::non_negative()));
  p.Kd = to_eigen(sec.vector("Kd", to_std(p.Kd), n, Range::non_negative()));
  p.derivative = sec.choice("derivative", p.derivative == PidDerivative::Velocity ? "velocity" : "filtered-difference",
                            {"velocity", "filtered-difference"}) == "velocity"
                     ? PidDerivative::Velocity
                     : PidDerivative::FilteredDifference;
  p.Tf = sec.number("Tf", p.Tf, Range::positive());
  p.u_max = to_eigen(sec.vector("u_max", to_std(p.u_max), n, Range::positive()));
}

void read_ctc(ConfigSection& sec, ControllerConfig& c, std::size_t n) {
  auto& k = c.ctc;
  k.lambda = to_eigen(sec.vector("lambda", to_std(k.lambda), n, Range::positive()));
  k.Kp = to_eigen(sec.vector("Kp", to_std(k.Kp), n, Range::non_negative()));
  k.Kd = to_eigen(sec.vector("Kd", to_std(k.Kd), n, Range::non_negative()));
  read_estimate(sec, c);
}

void read_fsmc(ConfigSection& sec, FsmcConfig& f, const std::string& type, std::size_t n) {
  f.mode = type == "fsmc" ? FsmcMode::Static : type == "sofsmc" ? FsmcMode::SelfOrganizing : FsmcMode::Adaptive;
  f.lambda = to_eigen(sec.vector("lambda", to_std(f.lambda), n, Range::positive()));
  f.inputs =
      sec.choice("input_set", f.inputs == FsmcInputs::SurfacePair ? "s-ds" : "e-de-all", {"s-ds", "e-de-all"}) == "s-ds"
          ? FsmcInputs::SurfacePair
          : FsmcInputs::AllJointErrors;
  f.mfs = static_cast<int>(sec.integer("mfs", f.mfs, 3, 15));
  if (f.mfs % 2 == 0) sec.fail("mfs", "expected an odd number of membership functions (3, 5, 7, ...)");
  f.G_s = sec.number("G_s", f.G_s, Range::positive());
  f.G_ds = sec.number("G_ds", f.G_ds, Range::positive());
  f.G_e = sec.number("G_e", f.G_e, Range::positive());
  f.G_de = sec.number("G_de", f.G_de, Range::positive());
  f.G_u = to_eigen(sec.vector("G_u", to_std(f.G_u), n, Range::positive()));
  f.ds_cutoff_hz = sec.number("ds_cutoff", f.ds_cutoff_hz, Range::positive());
  f.warm_start =
      sec.choice("table_init", f.warm_start ? "anti-diagonal" : "zero", {"anti-diagonal", "zero"}) == "anti-diagonal";
  if (f.mode != FsmcMode::Static) {
    f.eta = sec.number("eta", f.eta, Range::non_negative());
    f.W_s = sec.number("W_s", f.W_s, Range::closed(0.0, 1.0));
    f.delay = static_cast<int>(sec.integer("delay", f.delay, 0, 1000));
    f.dead_zone = sec.number("dead_zone", f.dead_zone, Range::non_negative());
  }
  if (f.mode == FsmcMode::Adaptive) {
    f.gamma_eta = sec.number("gamma_eta", f.gamma_eta, Range::non_negative());
    f.gamma_W = sec.number("gamma_W", f.gamma_W, Range::non_negative());
    f.eta_min = sec.number("eta_min", f.eta_min, Range::non_negative());
    f.eta_max = sec.number("eta_max", f.eta_max, Range::non_negative());
    if (f.eta_max < f.eta_min) sec.fail("eta_max", "must be >= eta_min");
  }
}

void read_fcmac(ConfigSection& sec, FcmacSmcConfig& f, std::size_t n) {
  f.lambda = to_eigen(sec.vector("lambda", to_std(f.lambda), n, Range::positive()));
  f.G_s = to_eigen(sec.vector("G_s", to_std(f.G_s), n, Range::positive()));
  f.G_ds = to_eigen(sec.vector("G_ds", to_std(f.G_ds), n, Range::non_negative()));
  f.ds_cutoff_hz = sec.number("ds_cutoff", f.ds_cutoff_hz, Range::positive());
  f.n_layers = static_cast<int>(sec.integer("layers", f.n_layers, 1, 64));
  f.n_fields = static_cast<int>(sec.integer("fields", f.n_fields, 2, 256));
  f.width = sec.number("width", f.width, Range::non_negative());
  f.support_widths = sec.number("support_widths", f.support_widths, Range::positive());
  f.K_s = to_eigen(sec.vector("K_s", to_std(f.K_s), n, Range::non_negative()));
  f.phi = to_eigen(sec.vector("boundary_layer", to_std(f.phi), n, Range::positive()));
  f.A = to_eigen(sec.vector("A", to_std(f.A), n, Range::non_negative()));
  f.learning = sec.boolean("learning", f.learning);
  f.law = sec.choice("law", f.law == FcmacLaw::FeedbackError ? "feedback-error" : "lyapunov",
                     {"feedback-error", "lyapunov"}) == "feedback-error"
              ? FcmacLaw::FeedbackError
              : FcmacLaw::Lyapunov;
  f.eta = sec.number("eta", f.eta, Range::non_negative());
  f.gamma = sec.number("gamma", f.gamma, Range::non_negative());
  f.sigma = sec.number("sigma", f.sigma, Range::non_negative());
  f.sigma_modification = sec.boolean("sigma_modification", f.sigma_modification);
  f.w_max = sec.number("w_max", f.w_max, Range::positive());
  f.w0 = sec.number("w0", f.w0);
  try {
    FcmacSmc probe(f);
  } catch (const std::invalid_argument& e) {
    sec.fail("layers", e.what());
  }
}

void broadcast_defaults(ControllerConfig& c, std::size_t n) {
  for (auto* v : {&c.smc.lambda,        &c.smc.A,        &c.smc.K,        &c.smc.phi,
                  &c.eafsmc.lambda,     &c.eafsmc.chi_f, &c.eafsmc.chi_h, &c.eafsmc.robust_K,
                  &c.eafsmc.robust_phi, &c.fsmc.lambda,  &c.fsmc.G_u,     &c.fcmac.lambda,
                  &c.fcmac.G_s,         &c.fcmac.G_ds,   &c.fcmac.K_s,    &c.fcmac.phi,
                  &c.fcmac.A,           &c.pid.Kp,       &c.pid.Ki,       &c.pid.Kd,
                  &c.pid.u_max,         &c.pid.lambda,   &c.ctc.Kp,       &c.ctc.Kd,
                  &c.ctc.lambda})
    *v = repeat(*v, n);
  c.eafsmc.chi_b = repeat_diag(c.eafsmc.chi_b, n);
  c.eafsmc.B0 = repeat_diag(c.eafsmc.B0, n);
}

/// Default gains of every controller on the PAM rig's arm: the paper's torque gains scaled by
/// the same 1/20 as the arm, the model estimates 1.5 × the true arm as in the paper (SPEC §2).
void rig_controller_defaults(ControllerConfig& c) {
  constexpr double k = 1.0 / 20.0;
  c.estimate = TwoLinkParams{0.075, 0.15, 0.25, false, 9.81};
  // SMC: the paper's λ = 2 is too slow against the rig's hysteresis, and its Φ = 0.05 rad/s
  // chatters on the encoder-difference velocity. From a 96-point sweep on the nominal rig
  // (λ ∈ {2, 5, 10, 20}, K ∈ {2, 4}, A ∈ {0.05, 0.5}, Φ ∈ {0.05, 0.5, 2}; docs/pam-model.md):
  // λ = 20, K = 2, A = 0.5, Φ = 2 gives 0.018 / 0.017 rad RMSE (scaled paper gains: 0.095 / 0.17).
  c.smc.lambda = Eigen::Vector2d::Constant(20.0);
  c.smc.K = Eigen::Vector2d::Constant(2.0);
  c.smc.A = Eigen::Vector2d::Constant(0.5);
  c.smc.phi = Eigen::Vector2d::Constant(2.0);
  c.pid.Kp *= k;
  c.pid.Ki *= k;
  c.pid.Kd *= k;
  c.pid.u_max = Eigen::Vector2d::Constant(9.0);  // ≈ what a muscle pair delivers at 4 bar
  // CTC: ω = 30 rad/s, ζ = 1. A 16-point sweep on the nominal rig (Kp ∈ {100, 400, 900, 1600},
  // Kd ∈ {20, 40, 60, 80}): 900 / 60 gives 0.0098 / 0.021 rad RMSE and its Kd neighbours 40 and 80
  // stay below 0.021 / 0.041, while Kp = 1600 needs Kd = 80 not to ring; ω = 10 (100 / 20) gave
  // 0.082 / 0.18.
  c.ctc.Kp = Eigen::Vector2d::Constant(900.0);
  c.ctc.Kd = Eigen::Vector2d::Constant(60.0);
  // FSMC family: λ = 20 (the paper's 2 is as slow as SMC's) and the output scale at 1/40 of the
  // paper's; from 24 runs on the nominal rig (λ ∈ {2, 10, 20, 30}, G_u ∈ paper × {1/40, 1/20,
  // 1/10}, G_s ∈ {2, 10}): 0.012–0.020 rad RMSE for fsmc, sofsmc and asofsmc (scaled paper
  // gains: 0.18–0.25). λ = 30 is no better on asofsmc's max |e|.
  c.fsmc.lambda = Eigen::Vector2d::Constant(20.0);
  c.fsmc.G_u *= k / 2.0;
  // Fuzzy-CMAC + SMC: λ = 10 and Φ = 2 rad/s (12 runs on the nominal rig, λ ∈ {2, 10, 20},
  // Φ ∈ {0.1, 2}, K_s ∈ {1, 2.25} N m on joint 1): 0.015 / 0.017 rad RMSE (λ = 2, Φ = 0.1:
  // 0.14 / 0.18).
  c.fcmac.lambda = Eigen::Vector2d::Constant(10.0);
  c.fcmac.phi = Eigen::Vector2d::Constant(2.0);
  c.fcmac.K_s *= k;
  c.fcmac.A *= k;
  c.fcmac.w_max *= k;
  // EAFSMC: B = M⁻¹ is 20 × the paper's, so B0 and the projection set scale with it; χ_f is
  // lowered from 2e4 to 500 because the encoder-difference velocity puts noise into s (at
  // 2e4 F̂ chatters: RMSE 0.3 rad; at 500: 0.019 / 0.027 rad on the nominal rig).
  c.eafsmc.parameter_set = "rig";
  c.eafsmc.chi_f = Eigen::Vector2d::Constant(500.0);
  c.eafsmc.B0 = (Eigen::Matrix2d() << 20.0, 0.0, 0.0, 40.0).finished();
  c.eafsmc.sigma_min = 1.0;
  c.eafsmc.sigma_max = 1000.0;
  c.drive_config.torque_gain = Eigen::Vector2d(1.2, 1.2);
}

void read_drive(ConfigSection& sec, ControllerConfig& c, std::size_t n, bool rig) {
  for (const char* k : {"drive", "volt_gain", "torque_gain", "dead_band_compensation", "dead_band_torque"})
    if (!rig && sec.has(k)) sec.fail(k, "valve drive settings need plant type pam-rig");
  if (!rig) return;
  c.drive = sec.choice("drive", c.drive, {"auto", "volts", "inverse"});
  auto& d = c.drive_config;
  d.volt_gain = to_eigen(sec.vector("volt_gain", to_std(d.volt_gain), n, Range::positive()));
  d.torque_gain = to_eigen(sec.vector("torque_gain", to_std(d.torque_gain), n, Range::positive()));
  d.dead_band_compensation = sec.number("dead_band_compensation", d.dead_band_compensation, Range::closed(0.0, 5.0));
  d.dead_band_torque = sec.number("dead_band_torque", d.dead_band_torque, Range::positive());
}

void read_controller(ConfigSection sec, ControllerConfig& c, std::size_t n,
                     const std::map<std::string, ControllerConfig>& defaults, bool rig,
                     const std::string& forced = "") {
  c.type = forced.empty() ? sec.choice("type", c.type, controller_types()) : forced;
  if (!forced.empty() && sec.has("type") && sec.choice("type", forced, controller_types()) != forced)
    sec.fail("type", "must be " + forced + " inside controllers." + forced);
  if (const auto it = defaults.find(c.type); it != defaults.end()) {
    const std::string t = c.type;
    c = it->second;
    c.type = t;
  }
  read_drive(sec, c, n, rig);
  if (c.type == "eafsmc") {
    read_eafsmc(sec, c.eafsmc, n);
  } else if (c.type == "smc") {
    read_smc(sec, c, n);
    read_estimate(sec, c);
  } else if (c.type == "pid") {
    read_pid(sec, c.pid, n);
  } else if (c.type == "ctc") {
    read_ctc(sec, c, n);
  } else if (c.type == "fcmac-smc") {
    read_fcmac(sec, c.fcmac, n);
  } else {
    read_fsmc(sec, c.fsmc, c.type, n);
  }
  sec.finish();
}

void read_simulation(ConfigSection sec, SimulationConfig& s) {
  s.duration = sec.number("duration", s.duration, {0.0, 1e7, true, false});
  s.period = sec.number("period", s.period, {0.0, 1.0, true, false});
  s.integrator =
      sec.choice("integrator", s.integrator == Integrator::Rk4 ? "rk4" : "dopri5", {"rk4", "dopri5"}) == "rk4"
          ? Integrator::Rk4
          : Integrator::Dopri5;
  s.substeps = static_cast<int>(sec.integer("substeps", s.substeps, 1, 100000));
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

void read_metrics(ConfigSection sec, MetricsConfig& m, const ConfigSection& sim, double duration) {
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
  sec.finish();
}

// Every key a scenario can hold, for "did you mean" on a key in the wrong section: recorded from
// probe documents that together reach every reader (each plant, reference and controller type).
const KeyCatalogue& scenario_keys() {
  static const KeyCatalogue keys([] {
    std::string each_type;
    for (const auto& t : controller_types()) each_type += (each_type.empty() ? "" : ", ") + t + ": {}";
    std::vector<std::string> docs{
        "plant: {disturbances: [{torque: 1}]}\nfaults: [{type: actuator-stuck, value: 0}]\ncontrollers: {" + each_type +
            "}\nsimulation: {max_log_mib: 2048}\n",
        "plant: {type: pam-rig, supply_schedule: {t: [0], p: [4.0e5]}}\nreference: {type: sinusoid}\n",
        "plant: {type: serial, links: [{length: 1}, {length: 1}]}\ncontroller: {type: pid}\n",
        "reference: {type: ellipse}\n",
        "reference: {type: csv, file: probe.csv}\n",
        "controller: {type: eafsmc, mf_grid: [{params: [-1, 1]}, {params: [1, 1]}], mf_single: [{params: [0, 1]}]}\n"};
    for (const auto& t : controller_types()) docs.push_back("controller: {type: " + t + "}\n");
    for (const auto& d : docs) (void)parse_scenario(d, "<key catalogue probe>");
  });
  return keys;
}

// Where each YAML document of the text starts, read with yaml-cpp's event parser rather than
// YAML::LoadAll(): yaml-cpp 0.7 (Debian 12) never returns from LoadAll() on a token no node can
// start with (a ',' outside a flow collection; jbeder/yaml-cpp#1040, found by fuzz/fuzz_scenario):
// every pass yields an empty document at the same place and memory grows without bound. Reads at
// most three documents; one that starts where the previous one did is that stuck token.
std::vector<YAML::Mark> document_starts(const std::string& text, const std::string& source) {
  struct Starts final : YAML::EventHandler {
    std::vector<YAML::Mark> marks;
    void OnDocumentStart(const YAML::Mark& m) override { marks.push_back(m); }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
  } h;
  std::istringstream in(text);
  YAML::Parser parser(in);
  while (h.marks.size() < 3 && parser.HandleNextDocument(h)) {
    const std::size_t k = h.marks.size();
    if (k >= 2 && h.marks[k - 1].pos == h.marks[k - 2].pos) {
      const YAML::Mark& m = h.marks[k - 1];
      const auto at = static_cast<std::size_t>(m.pos);
      throw InputError(source + ":" + std::to_string(m.line + 1) + ": YAML syntax error: unexpected '" +
                       (at < text.size() ? text.substr(at, 1) : std::string("?")) + "'");
    }
  }
  return h.marks;
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& source, const std::filesystem::path& base_dir,
                        const std::string& default_name) {
  YAML::Node root;
  try {
    const std::vector<YAML::Mark> docs = document_starts(yaml_text, source);
    if (docs.size() > 1) {
      // Line of the separator that opens the second document: the first "---" at a line start,
      // or the second one when the text itself opens with "---".
      std::vector<std::size_t> marks;
      for (std::size_t p = yaml_text.find("---"); p != std::string::npos; p = yaml_text.find("---", p + 3))
        if (p == 0 || yaml_text[p - 1] == '\n') marks.push_back(p);
      const std::size_t at = !marks.empty() && marks[0] == 0 && marks.size() > 1 ? marks[1]
                             : !marks.empty() && marks[0] != 0                   ? marks[0]
                                                                                 : std::string::npos;
      const std::size_t line = at == std::string::npos
                                   ? static_cast<std::size_t>(docs[1].line + 1)
                                   : static_cast<std::size_t>(std::count(
                                         yaml_text.begin(), yaml_text.begin() + static_cast<long>(at), '\n')) +
                                         1;
      throw InputError(source + ":" + std::to_string(line) +
                       ": a second YAML document ('---') is not allowed: a scenario is one document");
    }
    if (!docs.empty()) root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  Scenario s;
  s.source = source;
  s.base_dir = base_dir;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff, &scenario_keys());
  s.name = top.text("name", default_name);
  if (const std::string bad = result_name_problem(s.name); !bad.empty())
    top.fail("name", bad + " (allowed: " + kResultNameRule + "; the default output folder is results/<name>/)");
  s.description = top.text("description", s.description);
  read_plant(top.section("plant"), s.plant);
  const std::size_t n = s.plant.dof();
  const bool rig = s.plant.type == "pam-rig";
  if (n != 2) s.reference.steps.initial.clear();
  for (const auto& t : controller_types()) {
    ControllerConfig d;
    d.type = t;
    if (n != 2) broadcast_defaults(d, n);  // per-joint defaults are written for two joints: repeat joint 1's
    if (rig) rig_controller_defaults(d);
    if (n != 2) {
      d.drive_config.volt_gain = repeat(d.drive_config.volt_gain, n);
      d.drive_config.torque_gain = repeat(d.drive_config.torque_gain, n);
    }
    s.controller_defaults[t] = d;
  }
  s.controller = s.controller_defaults.at("smc");
  if (rig) {  // the rig's sensing and actuation (SPEC §1): 14400-count encoders, 12-bit D/A
    s.simulation.sensors.encoder_counts = 14400;
    s.simulation.sensors.velocity = VelocitySource::Difference;
    s.simulation.sensors.velocity_cutoff_hz = 20.0;
    s.simulation.sensors.pressure = true;
    s.simulation.supervisor.tracking_limit = 0.75;  // deviation watchdog [rad] (1 s)
    s.simulation.actuator.dac_bits = 12;
    s.simulation.substeps = 5;  // RK4 h = 200 µs: stable, metrics within 0.3 % of 40 substeps (pam-model.md)
  }
  read_reference(top.section("reference"), s.reference, n, base_dir);
  read_controller(top.section("controller"), s.controller, n, s.controller_defaults, rig);
  if (s.plant.type == "serial" && (s.controller.type == "smc" || s.controller.type == "ctc"))
    throw InputError(s.source + ": key 'controller.type': " + s.controller.type +
                     " needs an estimated model and supports plant type two-link only (for serial plants use "
                     "eafsmc, fsmc, sofsmc, asofsmc, fcmac-smc or pid)");
  if (n != 2 && s.reference.type == "ellipse")
    throw InputError(s.source + ": key 'reference.type': ellipse needs the two-link plant");
  top.allow("controllers");
  if (top.has("controllers")) {
    auto cs = top.section("controllers");
    for (const auto& t : controller_types()) {
      cs.allow(t);
      if (cs.has(t)) read_controller(cs.section(t), s.controllers[t], n, s.controller_defaults, rig, t);
    }
    cs.finish();
  }
  const ConfigSection sim = top.section("simulation");
  read_simulation(sim, s.simulation);
  read_sensors(top.section("sensors"), s.simulation.sensors, rig);
  read_actuator(top.section("actuator"), s.simulation.actuator, rig);
  read_supervisor(top.section("supervisor"), s.simulation.supervisor);
  read_faults(top, s.simulation.faults, n, rig, s.simulation.duration);
  read_metrics(top.section("metrics"), s.metrics, sim, s.simulation.duration);
  top.finish();
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << eff;
  s.effective_yaml = std::string(out.c_str()) + "\n";
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  check_input_file(file, "scenario file", kMaxBytes);  // a FIFO, /dev/zero, a directory: refused unopened
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find('\0') != std::string::npos) throw InputError(file.string() + ": not a text file (contains NUL bytes)");
  if (text.size() > kMaxBytes) throw InputError(file.string() + ": scenario file larger than 16 MiB");
  bool content = false;  // anything but blank lines and comments?
  for (std::size_t p = 0; p < text.size() && !content;) {
    const std::size_t e = std::min(text.find('\n', p), text.size());
    const std::size_t f = text.find_first_not_of(" \t\r", p);
    content = f < e && text[f] != '#';
    p = e + 1;
  }
  if (!content)
    throw InputError(file.string() +
                     ": empty scenario file (only blank lines or comments; run pamctl without a file "
                     "for the built-in default)");
  std::string stem = file.stem().string();
  if (!result_name_problem(stem).empty()) stem = "scenario";
  return parse_scenario(text, file.string(), file.parent_path().empty() ? "." : file.parent_path(), stem);
}

std::vector<std::string> builtin_scenario_names() { return {"paper-steps", "paper-ellipse"}; }

Scenario builtin_scenario(const std::string& name) {
  if (name == "paper-steps")
    return parse_scenario("name: paper-steps\ndescription: SMC on the paper's filtered step sequence (Figures 4-7)\n",
                          "<built-in paper-steps>");
  if (name == "paper-ellipse")
    return parse_scenario(
        "name: paper-ellipse\n"
        "description: end-effector ellipse of Figure 13, two laps, starting on the path\n"
        "plant: {start_on_reference: true}\n"
        "reference: {type: ellipse, link_length: 1, centre: [1, 1], semi_axes: [0.4, 0.2], period: 10, "
        "elbow: down}\n",
        "<built-in paper-ellipse>");
  std::string list;
  for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in scenario '" + name + "' (available: " + list + ")");
}

std::unique_ptr<RigidArm> make_arm(const TwoLinkParams& p) { return std::make_unique<TwoLinkArm>(p); }

std::unique_ptr<Plant> make_plant(const Scenario& s) {
  // Initial joint state: plant.initial_q/dq, or the reference at t = 0 (start_on_reference).
  Eigen::VectorXd q0 = to_eigen(s.plant.q0), dq0 = to_eigen(s.plant.dq0);
  if (s.plant.start_on_reference) {
    const auto ref = make_reference(s);
    ReferenceSample r(ref->dof());
    ref->sample(0.0, r);
    q0 = r.q;
    dq0 = r.dq;
  }
  if (s.plant.type == "pam-rig") {
    PamRigConfig cfg = s.plant.rig;
    cfg.q0 = to_std(q0);
    cfg.dq0 = to_std(dq0);
    std::vector<Fault> loss;
    for (const auto& f : s.simulation.faults)
      if (f.type == FaultType::SupplyLoss) loss.push_back(f);
    if (!loss.empty()) {  // supply-loss faults override the supply (schedule) while active
      const PamRigConfig base = cfg;
      cfg.supply_hook = [base, loss](double t) {
        for (const auto& f : loss)
          if (f.active(t)) return f.value;
        return base.supply_at(t);
      };
    }
    try {
      return std::make_unique<PamArmPlant>(std::move(cfg));
    } catch (const std::invalid_argument& e) {
      throw InputError(s.source + ": key 'plant': invalid PAM rig: " + e.what());
    }
  }
  auto arm = [&]() -> std::unique_ptr<RigidArm> {
    if (s.plant.type == "serial") return std::make_unique<SerialArm>(s.plant.serial);
    return make_arm(s.plant.arm);
  };
  return std::make_unique<RigidArmPlant>(arm(), q0, dq0, s.plant.disturbances);
}

std::unique_ptr<Reference> make_reference(const Scenario& s) {
  const auto& r = s.reference;
  if (r.type == "steps") return std::make_unique<StepSequenceReference>(r.steps);
  if (r.type == "sinusoid") return std::make_unique<SinusoidReference>(r.sinusoid);
  if (r.type == "ellipse") return std::make_unique<EllipseReference>(r.ellipse);
  return std::make_unique<CsvReference>(r.csv_file, s.plant.dof());
}

const std::vector<std::string>& controller_types() {
  static const std::vector<std::string> types{"smc", "eafsmc", "fsmc", "sofsmc", "asofsmc", "fcmac-smc", "pid", "ctc"};
  return types;
}

std::unique_ptr<Controller> make_controller(const ControllerConfig& c) {
  if (c.type == "eafsmc") return std::make_unique<Eafsmc>(c.eafsmc);
  if (c.type == "smc") return std::make_unique<SlidingModeController>(c.smc, make_arm(c.estimate));
  if (c.type == "pid") return std::make_unique<PidController>(c.pid);
  if (c.type == "fcmac-smc") return std::make_unique<FcmacSmc>(c.fcmac);
  if (c.type == "ctc") return std::make_unique<ComputedTorqueController>(c.ctc, make_arm(c.estimate));
  if (c.type == "fsmc" || c.type == "sofsmc" || c.type == "asofsmc") {
    FsmcConfig f = c.fsmc;
    f.mode = c.type == "fsmc" ? FsmcMode::Static : c.type == "sofsmc" ? FsmcMode::SelfOrganizing : FsmcMode::Adaptive;
    return std::make_unique<FuzzySlidingModeController>(f);
  }
  throw InputError("unknown controller type '" + c.type + "'");
}

std::unique_ptr<Controller> make_controller(const Scenario& s) {
  if (s.plant.type != "pam-rig") return make_controller(s.controller);
  PamDriveConfig d = s.controller.drive_config;
  d.mode = s.controller.drive == "volts" ? DriveMode::Volts : DriveMode::Inverse;  // "auto" = inverse
  if (d.mode == DriveMode::Inverse && !s.simulation.sensors.pressure)
    throw InputError(s.source + ": key 'sensors.pressure': controller " + s.controller.type +
                     " drives the rig through the actuator inverse, which needs the chamber pressures (set "
                     "sensors.pressure: true, or controller.drive: volts)");
  return std::make_unique<PamDrive>(make_controller(s.controller), d, s.plant.rig);
}

void check_log_budget(const Scenario& s) {
  Scenario probe = s;
  probe.plant.start_on_reference = false;  // the initial state changes no column; no reference is read
  const auto plant = make_plant(probe);
  const auto ctrl = make_controller(probe);
  try {
    check_log_budget(*plant, *ctrl, s.simulation);
  } catch (const InputError& e) {
    throw InputError(s.source + ": " + e.what());
  }
}

Scenario with_controller(const Scenario& s, const std::string& type) {
  const auto& types = controller_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    std::string list;
    for (const auto& t : types) list += (list.empty() ? "" : ", ") + t;
    throw InputError("unknown controller '" + type + "' (available: " + list + ")");
  }
  if (s.controller.type == type) return s;
  // The controllers.<type> entry as it was resolved (effective), else the type's defaults.
  const YAML::Node eff = YAML::Load(s.effective_yaml);
  YAML::Node section(YAML::NodeType::Map);
  section["type"] = type;
  if (const YAML::Node entry = eff["controllers"] ? eff["controllers"][type] : YAML::Node(); entry && entry.IsMap())
    for (const auto& kv : entry)
      if (kv.first.as<std::string>() != "type") section[kv.first.as<std::string>()] = kv.second;
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Flow << section;
  return with_controller_section(s, e.c_str());
}

Scenario with_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                       const std::string& origin) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  for (const auto& [key, value] : settings) {
    std::vector<YAML::Node> chain{root};
    std::size_t a = 0;
    for (std::size_t b; (b = key.find('.', a)) != std::string::npos; a = b + 1)
      chain.push_back(chain.back()[key.substr(a, b - a)]);
    try {
      chain.back()[key.substr(a)] = YAML::Load(value);
    } catch (const YAML::Exception& ex) {
      throw InputError(origin + ": not a YAML value ('" + value + "'): " + ex.msg);
    }
  }
  YAML::Emitter e;
  e << root;
  return parse_scenario(e.c_str(), s.source + " (effective configuration, with " + origin + ")", s.base_dir, s.name);
}

Scenario with_controller_section(const Scenario& s, const std::string& controller_yaml) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  try {
    root["controller"] = YAML::Load(controller_yaml);
  } catch (const YAML::Exception& ex) {
    throw InputError("controller section '" + controller_yaml + "': YAML syntax error: " + ex.msg);
  }
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  return parse_scenario(e.c_str(), s.source, s.base_dir, s.name);
}

EafsmcConfig eafsmc_preset(const std::string& name) {
  // The struct defaults are the tuned set: from the sweep in docs/paper.md, a faster F̂
  // (χ_f = 2e4) and a slow B̂ (χ_b = 5) reach max |e| < 1.3e-3 rad for t >= 5 s, while
  // χ_b = 4.5e3 diverges in long runs. The paper sets restore the printed gains
  // (χ_f = χ_b = 4.5e3; χ_h = 0.02 and B0 = diag(1, 2) are printed values in every set).
  EafsmcConfig c;
  c.parameter_set = name;
  if (name == "paper-literal" || name == "paper-corrected") {
    c.chi_f.setConstant(4.5e3);
    c.chi_b.setConstant(4.5e3);
  }
  if (name == "paper-literal") {
    c.printed_sign = true;
    c.tau_in_b_law = false;
    c.projection = false;
  } else if (name != "paper-corrected" && name != "tuned") {
    throw InputError("unknown EAFSMC parameter set '" + name + "' (available: tuned, paper-corrected, paper-literal)");
  }
  return c;
}

}  // namespace pamctl
