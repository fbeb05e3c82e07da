#include "pamctl/model/pam.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace pamctl {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("PamRigConfig." + field + ": " + why);
}

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) bad(field, why);
}

bool finite(double v) { return std::isfinite(v); }

// Pressure regulators: s(c) = max(0, (c − d)/(1 − d)).
double regulator_shape(double c, double d) noexcept { return std::max(0.0, (c - d) / (1.0 - d)); }

// The agonist's normalised command x (after `invert`) for volts u.
double regulator_command(const ValveParams& v, double u) noexcept {
  const double x = (std::clamp(u, v.u_min, v.u_max) - v.u_min) / (v.u_max - v.u_min);
  return v.invert ? 1.0 - x : x;
}

// The agonist's normalised command whose setpoints differ by dp (clamped to ±p_range).
double regulator_command_for(double d, double p_range, double dp) noexcept {
  if (!(p_range > 0.0)) return 0.5;
  const double D = std::clamp(dp / p_range, -1.0, 1.0) * (1.0 - d);
  if (D > 1.0 - 2.0 * d) return D + d;           // antagonist at 0
  if (D < -(1.0 - 2.0 * d)) return D + 1.0 - d;  // agonist at 0
  return 0.5 * (D + 1.0);                        // both active
}

}  // namespace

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

void PamRigConfig::validate() const {
  require(finite(payload) && payload >= 0.0, "payload", "must be >= 0 kg");
  require(finite(arm.P1) && arm.P1 > 0.0, "arm.P1", "must be > 0");
  require(finite(arm.P2) && arm.P2 > 0.0, "arm.P2", "must be > 0");
  require(finite(arm.length) && arm.length > 0.0, "arm.length", "must be > 0");
  require(finite(arm.g), "arm.g", "must be finite");
  require(!joints.empty() && joints.size() <= PamArmPlant::kMaxJoints, "joints",
          "needs 1.." + std::to_string(PamArmPlant::kMaxJoints) + " entries");
  require(finite(supply_pressure) && supply_pressure >= 0.0, "supply_pressure", "must be >= 0 Pa (gauge)");
  if (!supply_schedule.empty()) {
    require(supply_schedule.t.size() == supply_schedule.v.size(), "supply_schedule", "t and v differ in size");
    for (std::size_t i = 0; i < supply_schedule.t.size(); ++i) {
      require(finite(supply_schedule.t[i]), "supply_schedule.t", "must be finite");
      require(i == 0 || supply_schedule.t[i] > supply_schedule.t[i - 1], "supply_schedule.t",
              "must be strictly increasing");
      require(finite(supply_schedule.v[i]) && supply_schedule.v[i] >= 0.0, "supply_schedule.v",
              "must be >= 0 Pa (gauge)");
    }
  } else {
    require(supply_schedule.v.empty(), "supply_schedule", "t and v differ in size");
  }
  require(finite(atmospheric_pressure) && atmospheric_pressure > 0.0, "atmospheric_pressure", "must be > 0 Pa");
  require(finite(temperature) && temperature > 0.0, "temperature", "must be > 0 K");
  require(finite(polytropic_index) && polytropic_index >= 1.0 && polytropic_index <= 1.4, "polytropic_index",
          "must lie in [1, 1.4]");
  require(finite(gas_constant) && gas_constant > 0.0, "gas_constant", "must be > 0");
  require(finite(reference_density) && reference_density > 0.0, "reference_density", "must be > 0");
  require(finite(reference_temperature) && reference_temperature > 0.0, "reference_temperature", "must be > 0");
  require(q0.size() == joints.size(), "q0", "needs one entry per joint");
  require(dq0.size() == joints.size(), "dq0", "needs one entry per joint");
  require(finite(initial_pressure) && initial_pressure >= 0.0 && initial_pressure <= supply_at(0.0), "initial_pressure",
          "must lie in [0, supply pressure at t = 0] (gauge)");

  for (std::size_t i = 0; i < disturbances.size(); ++i) {
    const auto& d = disturbances[i];
    const std::string f = "disturbances[" + std::to_string(i) + "]";
    require(d.joint < joints.size(), f + ".joint", "must name one of the " + std::to_string(joints.size()) + " joints");
    require(finite(d.start) && finite(d.torque) && finite(d.duration) && d.duration >= 0.0, f,
            "start, duration (>= 0) and torque must be finite");
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const auto& J = joints[j];
    const std::string p = "joints[" + std::to_string(j) + "].";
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
    const auto& v = J.valve;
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
    if (v.type == ValveType::Pressure) {
      const auto& g = v.regulator;
      require(finite(g.pressure_range) && g.pressure_range >= 0.0, p + "valve.pressure_range",
              "must be >= 0 Pa (gauge; 0 = the supply pressure)");
      require(pam::regulator_range(v, supply_at(0.0)) > 0.0, p + "valve.pressure_range",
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
    const auto& f = J.friction;
    require(finite(f.coulomb) && f.coulomb >= 0.0, p + "friction.coulomb", "must be >= 0");
    require(finite(f.stiction) && f.stiction >= 0.0, p + "friction.stiction", "must be >= 0");
    require(finite(f.stribeck_velocity) && f.stribeck_velocity > 0.0, p + "friction.stribeck_velocity", "must be > 0");
    require(finite(f.viscous) && f.viscous >= 0.0, p + "friction.viscous", "must be >= 0");
    require(finite(f.smoothing_velocity) && f.smoothing_velocity > 0.0, p + "friction.smoothing_velocity",
            "must be > 0");
    const auto& h = J.hysteresis;
    if (h.enabled) {
      require(h.elements >= 1 && h.elements <= 64, p + "hysteresis.elements", "must lie in [1, 64]");
      require(finite(h.width) && h.width >= 0.0, p + "hysteresis.width", "must be >= 0 N");
      require(finite(h.p_ref) && h.p_ref > 0.0, p + "hysteresis.p_ref", "must be > 0 Pa");
      require(finite(h.slip_range) && h.slip_range > 0.0, p + "hysteresis.slip_range", "must be > 0");
      require(h.sharpness >= 1 && h.sharpness <= 64, p + "hysteresis.sharpness", "must lie in [1, 64]");
    }
    // Initial state inside the muscles' domain 0 <= eps < eps_max.
    const double th = q0[j] - J.neutral_angle;
    const double e_ag = J.kappa0 + J.pulley_radius * th / m.l0, e_an = J.kappa0 - J.pulley_radius * th / m.l0;
    require(finite(q0[j]) && e_ag >= 0.0 && e_ag < m.eps_max && e_an >= 0.0 && e_an < m.eps_max,
            "q0[" + std::to_string(j) + "]", "puts a muscle outside 0 <= eps < eps_max");
    require(finite(dq0[j]), "dq0[" + std::to_string(j) + "]", "must be finite");
  }
}

// ---- muscle physics -------------------------------------------------------------

namespace pam {

// File-local inline bodies of the public functions the plant's derivative() calls: the public
// functions are interposable in the shared-library build (-fPIC), so the compiler may not inline
// them into derivative(); these copies it may (the public functions call them: one definition).
namespace local {

inline double wall_force(const MuscleConstants& c, double eps, double deps) noexcept {
  if (eps >= 0.0) return 0.0;
  const double d = -eps, dd = -deps;  // penetration and its rate
  return std::max(0.0, c.wall_stiffness * d + c.wall_damping * d * dd);
}

// Joint friction (docs/pam-friction-hysteresis.md "Joint friction"):
//   τ_f = (F_c + (F_s − F_c) exp(−w²)) tanh(v) + b q̇,  w = q̇ / v_s,  v = q̇ / v_ε,
// with tanh(v) = sign(v) (1 − e)/(1 + e), e = exp(−2|v|): two calls of glibc's exp instead of
// exp and tanh (whose expm1 costs more), within 4 ulp of 1 of std::tanh (absolute; tests/test_rig_accuracy.cpp). The
// exponentials are skipped where their double result is exact without them: exp(−w²) is +0 for
// w² > 746 (underflow), tanh(v) is ±1 for |v| ≥ 22.
inline double joint_friction(const FrictionParams& f, double dq) noexcept {
  const double w = dq / f.stribeck_velocity, v = dq / f.smoothing_velocity;
  const double stribeck = w * w > 746.0 ? 0.0 : std::exp(-w * w);
  double smooth = v >= 22.0 ? 1.0 : -1.0;
  if (std::abs(v) < 22.0) {
    const double e = std::exp(-2.0 * std::abs(v));
    smooth = std::copysign((1.0 - e) / (1.0 + e), v);
  }
  return (f.coulomb + (f.stiction - f.coulomb) * stribeck) * smooth + f.viscous * dq;
}

// r^p by squaring (p = 8: three multiplications); rp starts at 1 as before, so 1 · r^8 = r^8.
inline double power(double base, int p) noexcept {
  double rp = 1.0;
  for (int e = p; e > 0; e >>= 1) {
    if (e & 1) rp *= base;
    base *= base;
  }
  return rp;
}

// dz_i = dx (1 − |z_i/Δ_i|^P) when loading towards the slip threshold (dx z_i > 0), dx when
// unloading or at rest (the element is elastic). Written without a branch on the element so the
// compiler can vectorise it (the |z|/Δ of an unloading element is computed and not used); P is a
// template parameter for the default sharpness so the power unrolls.
template <int P>
inline void slip_rates_p(const double* delta, std::size_t n, int p, const double* z, double dx, double* dz) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::abs(z[i]) / delta[i];
    double rp;
    if constexpr (P == 8) {  // power(r, 8) step for step: 1 · ((r²)²)²
      const double r2 = r * r, r4 = r2 * r2;
      rp = r4 * r4;
    } else {
      rp = power(r, p);
    }
    const double loading = dx * (1.0 - rp);
    dz[i] = dx * z[i] > 0.0 ? loading : dx;
  }
}

inline void slip_rates(const MaxwellSlip& m, const double* z, double dx, double* dz) noexcept {
  const auto& delta = m.thresholds();
  if (m.sharpness() == 8)
    slip_rates_p<8>(delta.data(), delta.size(), 8, z, dx, dz);
  else
    slip_rates_p<0>(delta.data(), delta.size(), m.sharpness(), z, dx, dz);
}

inline double slip_force(const MaxwellSlip& m, const double* z) noexcept {
  const auto& k = m.stiffnesses();
  double f = 0.0;
  for (std::size_t i = 0; i < k.size(); ++i) f += k[i] * z[i];
  return f;
}

}  // namespace local

// ---- prepared kernels -------------------------------------------------------------
// The formulas of the public functions below with their configuration-only sub-expressions
// passed in precomputed (docs/pam-accuracy.md "Simulation speed"). Each kernel performs the public
// function's floating-point operations in the same order, and a precomputed constant is the
// value the plain formula computes on the fly, so PamArmPlant::derivative(), which calls the
// kernels with constants prepared once in init(), gives bit for bit the plain formulas' results.
namespace kernel {

FlowShape flow_shape(double b, double r_lam) noexcept {
  FlowShape f{b, 1.0 - b, r_lam, 1.0, 1.0 - r_lam};
  f.phi_lam = flow_sub(r_lam, f);
  return f;
}

Opening opening(double dead_band, double blend) noexcept {
  Opening o{dead_band, dead_band + blend, 2.0 * blend, 0.5 * blend, 1.0};
  o.full = opening_raw(1.0, o);
  return o;
}

MuscleFactors muscle_factors(const MuscleConstants& c) noexcept {
  return {c.area * c.l0, 3.0 * c.kv, c.force_scale * c.area};
}

}  // namespace kernel

MuscleConstants muscle_constants(const MuscleParams& p) {
  MuscleConstants c;
  const double a0 = p.alpha0_deg * kDeg;
  c.l0 = p.l0;
  c.r0 = p.r0;
  c.area = std::numbers::pi * p.r0 * p.r0;
  c.a = 3.0 / std::pow(std::tan(a0), 2);
  c.b = 1.0 / std::pow(std::sin(a0), 2);
  c.k = (1.0 - std::sqrt(c.b / c.a)) / p.eps_max;  // a (1 − k ε_max)² = b
  c.kv = p.volume_model == MuscleVolumeModel::EnergyConsistent ? c.k : 1.0;
  c.eps_max = p.eps_max;
  c.dead_volume = p.dead_volume;
  c.force_scale = p.force_scale;
  c.wall_stiffness = p.wall_stiffness;
  c.wall_damping = p.wall_damping;
  return c;
}

double tondu_lopez_force(const MuscleConstants& c, double p_gauge, double eps) noexcept {
  return kernel::tondu_lopez_force(c, kernel::muscle_factors(c), p_gauge, eps);
}

double muscle_volume(const MuscleConstants& c, double eps) noexcept {
  return kernel::muscle_volume(c, kernel::muscle_factors(c), eps);
}

double muscle_volume_slope(const MuscleConstants& c, double eps) noexcept {
  return kernel::muscle_volume_slope(c, kernel::muscle_factors(c), eps);
}

double wall_force(const MuscleConstants& c, double eps, double deps) noexcept {
  return local::wall_force(c, eps, deps);
}

double flow_function(double r, double b, double r_lam) noexcept {
  return kernel::flow_function(r, kernel::flow_shape(b, r_lam));
}

double iso6358_mass_flow(double C, double p_a, double p_b, double b, double r_lam, const GasConstants& g) noexcept {
  return kernel::mass_flow(C * g.rho0 * std::sqrt(g.T0 / g.T), p_a, p_b, kernel::flow_shape(b, r_lam));
}

double valve_opening(double xi, double dead_band, double blend) noexcept {
  return kernel::valve_opening(xi, kernel::opening(dead_band, blend));
}

double regulator_range(const ValveParams& v, double supply) noexcept {
  return v.regulator.pressure_range > 0.0 ? v.regulator.pressure_range : supply;
}

RegulatorSetpoints regulator_setpoints(const ValveParams& v, double p_range, double u) noexcept {
  const double x = regulator_command(v, u), d = v.regulator.dead_band;
  return {p_range * regulator_shape(x, d), p_range * regulator_shape(1.0 - x, d)};
}

double regulator_volts(const ValveParams& v, double p_range, double dp) noexcept {
  const double xa = regulator_command_for(v.regulator.dead_band, p_range, dp);
  const double x = v.invert ? 1.0 - xa : xa;
  return std::clamp(v.u_min + x * (v.u_max - v.u_min), v.u_min, v.u_max);
}

double smooth_dead_zone(double e, double a, double w) noexcept {
  const double m = std::abs(e) - a;
  if (m <= 0.0) return 0.0;
  const double r = m < w ? m * m / (2.0 * w) : m - 0.5 * w;
  return e > 0.0 ? r : -r;
}

double joint_friction(const FrictionParams& f, double dq) noexcept { return local::joint_friction(f, dq); }

MaxwellSlip::MaxwellSlip(const HysteresisParams& p) : p_(p.sharpness) {
  const auto N = static_cast<std::size_t>(p.elements);
  delta_.resize(N);
  k_.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    delta_[i] = static_cast<double>(i + 1) / static_cast<double>(N) * p.slip_range;
    k_[i] = p.width / (2.0 * static_cast<double>(N) * delta_[i]);
  }
}

void MaxwellSlip::rates(const double* z, double dx, double* dz) const noexcept { local::slip_rates(*this, z, dx, dz); }

double MaxwellSlip::force(const double* z) const noexcept { return local::slip_force(*this, z); }

}  // namespace pam

// ---- the plant -------------------------------------------------------------------

PamArmPlant::PamArmPlant(PamRigConfig cfg) : cfg_(std::move(cfg)) {
  if (cfg_.joints.size() != 2) bad("joints", "the TwoLinkArm needs exactly 2 joints");
  cfg_.validate();
  TwoLinkParams ap = cfg_.arm;
  ap.P2 += cfg_.payload * ap.length * ap.length;  // point mass at the tip of link 2
  arm_ = std::make_unique<TwoLinkArm>(ap);
  init();
}

PamArmPlant::PamArmPlant(PamRigConfig cfg, std::unique_ptr<RigidArm> arm) : cfg_(std::move(cfg)), arm_(std::move(arm)) {
  cfg_.validate();
  if (!arm_) throw std::invalid_argument("PamArmPlant: no arm");
  if (arm_->dof() != cfg_.joints.size()) bad("joints", "needs one entry per arm joint");
  init();
}

void PamArmPlant::init() {
  n_ = cfg_.joints.size();
  gas_ = {cfg_.reference_density, cfg_.reference_temperature, cfg_.temperature};
  jd_.resize(n_);
  std::size_t off = 2 * n_;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto& J = cfg_.joints[j];
    auto& d = jd_[j];
    d.mc = pam::muscle_constants(J.muscle);
    if (J.hysteresis.enabled) d.slip = pam::MaxwellSlip(J.hysteresis);
    d.offset = off;
    d.p_range = pam::regulator_range(J.valve, cfg_.supply_at(0.0));
    d.mf = pam::kernel::muscle_factors(d.mc);
    d.flow = pam::kernel::flow_shape(J.valve.critical_ratio, J.valve.laminar_ratio);
    d.open = pam::kernel::opening(J.valve.dead_band, J.valve.blend);
    d.spool_rate = 2.0 * std::numbers::pi * J.valve.bandwidth_hz;
    d.sqrt_temp = std::sqrt(gas_.T0 / gas_.T);
    off += 3 + 2 * d.slip.size();
  }
  size_ = off;

  // Initial pressures: at rest at q0 (hysteresis states 0, valve centred).
  Eigen::VectorXd G = Eigen::VectorXd::Zero(idx(n_));
  Eigen::VectorXd q0(idx(n_));
  for (std::size_t j = 0; j < n_; ++j) q0[idx(j)] = cfg_.q0[j];
  arm_->gravity(q0, G);
  const double ps = cfg_.supply_at(0.0), pm = cfg_.initial_pressure, patm = cfg_.atmospheric_pressure;
  for (std::size_t j = 0; j < n_; ++j) {
    const auto& J = cfg_.joints[j];
    auto& d = jd_[j];
    if (cfg_.initial_mode == InitialPressure::Equal) {
      d.p0_ag = d.p0_an = patm + pm;
      continue;
    }
    const double th = cfg_.q0[j] - J.neutral_angle, R = J.pulley_radius;
    const double e_ag = J.kappa0 + R * th / d.mc.l0, e_an = J.kappa0 - R * th / d.mc.l0;
    // F = A P_g with A = π r0² [a (1 − k ε)² − b] ≥ 0; A_ag P_ag − A_an P_an = G_j / R, P_ag + P_an = 2 P_m.
    const double A_ag = pam::tondu_lopez_force(d.mc, 1.0, e_ag), A_an = pam::tondu_lopez_force(d.mc, 1.0, e_an);
    const std::string field = "initial_pressure (joint " + std::to_string(j) + ")";
    if (!(A_ag + A_an > 0.0)) bad(field, "both muscles slack at q0: no balancing pressure");
    const double pg_ag = (G[idx(j)] / R + 2.0 * pm * A_an) / (A_ag + A_an);
    const double pg_an = 2.0 * pm - pg_ag;
    if (pg_ag < 0.0 || pg_an < 0.0 || pg_ag > ps || pg_an > ps)
      bad(field, "the torque balance at q0 needs gauge pressures outside [0, supply] (" + std::to_string(pg_ag) + ", " +
                     std::to_string(pg_an) + " Pa)");
    d.p0_ag = patm + pg_ag;
    d.p0_an = patm + pg_an;
  }
  // Pressure regulators: ξ starts at the command whose setpoints differ as the initial pressures do.
  for (std::size_t j = 0; j < n_; ++j) {
    const auto& V = cfg_.joints[j].valve;
    auto& d = jd_[j];
    d.xi0 = V.type == ValveType::Pressure ? regulator_command_for(V.regulator.dead_band, d.p_range, d.p0_ag - d.p0_an)
                                          : 0.0;
  }
}

void PamArmPlant::initial_state(std::span<double> x) const {
  std::fill(x.begin(), x.end(), 0.0);
  for (std::size_t j = 0; j < n_; ++j) {
    x[j] = cfg_.q0[j];
    x[n_ + j] = cfg_.dq0[j];
    const auto& d = jd_[j];
    x[d.offset] = d.p0_ag;
    x[d.offset + 1] = d.p0_an;
    x[d.offset + 2] = d.xi0;  // flow: spool centred (0); hysteresis elements relaxed (z = 0)
  }
}

namespace {

// PamArmPlant::force() as a local inline function, for derivative() (see pam::local).
inline double muscle_tension(const pam::MuscleConstants& mc, const pam::kernel::MuscleFactors& mf,
                             const pam::MaxwellSlip& slip, double patm, double p_abs, double eps, double deps,
                             const double* z, const HysteresisParams& h) noexcept {
  const double pg = p_abs - patm;
  double f = pam::kernel::tondu_lopez_force(mc, mf, pg, eps);
  if (slip.size() > 0) f -= std::max(0.0, pg) / h.p_ref * pam::local::slip_force(slip, z);
  return std::max(0.0, f) + pam::local::wall_force(mc, eps, deps);
}

}  // namespace

double PamArmPlant::force(const JointData& d, double p_abs, double eps, double deps, const double* z,
                          const HysteresisParams& h) const noexcept {
  return muscle_tension(d.mc, d.mf, d.slip, cfg_.atmospheric_pressure, p_abs, eps, deps, z, h);
}

void PamArmPlant::derivative(double t, std::span<const double> x, std::span<const double> u,
                             std::span<double> dx) const noexcept {
  const std::size_t n = n_;
  const double patm = cfg_.atmospheric_pressure;
  const double ps = patm + cfg_.supply_at(t);
  const double npoly = cfg_.polytropic_index, RT = cfg_.gas_constant * cfg_.temperature;
  std::array<double, kMaxJoints> tau{};
  for (std::size_t j = 0; j < n; ++j) {
    const auto& J = cfg_.joints[j];
    const auto& d = jd_[j];
    const auto& V = J.valve;
    const std::size_t o = d.offset, N = d.slip.size();
    const double R = J.pulley_radius, l0 = d.mc.l0;
    const double th = x[j] - J.neutral_angle, dth = x[n + j];
    const double e_ag = J.kappa0 + R * th / l0, e_an = J.kappa0 - R * th / l0;
    const double de_ag = R * dth / l0, de_an = -de_ag;
    const double p_ag = std::max(x[o], 1.0), p_an = std::max(x[o + 1], 1.0), xi = x[o + 2];
    const double* z_ag = x.data() + o + 3;
    const double* z_an = z_ag + N;

    if (V.type == ValveType::Pressure) {
      // One regulator per muscle: setpoint from the (lagged) command, lag τ1 with a hysteresis band.
      const auto& G = V.regulator;
      const double xc = regulator_command(V, u[j]);
      dx[o + 2] = G.order == 2 ? (xc - xi) / G.command_time_constant : 0.0;
      const double c = G.order == 2 ? xi : xc;
      const double cap = std::max(0.0, ps - patm), pr = d.p_range;
      const double set_ag = std::min(pr * regulator_shape(c, G.dead_band), cap);
      const double set_an = std::min(pr * regulator_shape(1.0 - c, G.dead_band), cap);
      const double half = 0.5 * G.hysteresis * pr, w = G.blend * pr;
      const double V_ag = pam::kernel::muscle_volume(d.mc, d.mf, e_ag) + d.mc.dead_volume;
      const double V_an = pam::kernel::muscle_volume(d.mc, d.mf, e_an) + d.mc.dead_volume;
      const double Vd_ag = pam::kernel::muscle_volume_slope(d.mc, d.mf, e_ag) * de_ag;
      const double Vd_an = pam::kernel::muscle_volume_slope(d.mc, d.mf, e_an) * de_an;
      dx[o] = pam::smooth_dead_zone(set_ag - (p_ag - patm), half, w) / G.time_constant - npoly * p_ag * Vd_ag / V_ag;
      dx[o + 1] =
          pam::smooth_dead_zone(set_an - (p_an - patm), half, w) / G.time_constant - npoly * p_an * Vd_an / V_an;
    } else {
      // Spool: first order towards the normalised command.
      const double uc = std::clamp(u[j], V.u_min, V.u_max) - V.u_centre;
      double s = uc >= 0.0 ? uc / (V.u_max - V.u_centre) : uc / (V.u_centre - V.u_min);
      if (V.invert) s = -s;
      dx[o + 2] = d.spool_rate * (s - xi);

      // Metering edges: ξ > 0 opens supply → agonist and antagonist → exhaust, ξ < 0 the others.
      const double op = pam::kernel::valve_opening(xi, d.open);
      const double on = pam::kernel::valve_opening(-xi, d.open);
      const double Cm = V.sonic_conductance, Cl = V.leakage_conductance, rho0 = gas_.rho0, sq = d.sqrt_temp;
      const double sc_p = (Cm * op + Cl) * rho0 * sq, sc_n = (Cm * on + Cl) * rho0 * sq;  // C ρ0 sqrt(T0/T)
      const double md_ag =
          pam::kernel::mass_flow(sc_p, ps, p_ag, d.flow) - pam::kernel::mass_flow(sc_n, p_ag, patm, d.flow);
      const double md_an =
          pam::kernel::mass_flow(sc_n, ps, p_an, d.flow) - pam::kernel::mass_flow(sc_p, p_an, patm, d.flow);

      const double V_ag = pam::kernel::muscle_volume(d.mc, d.mf, e_ag) + d.mc.dead_volume;
      const double V_an = pam::kernel::muscle_volume(d.mc, d.mf, e_an) + d.mc.dead_volume;
      const double Vd_ag = pam::kernel::muscle_volume_slope(d.mc, d.mf, e_ag) * de_ag;
      const double Vd_an = pam::kernel::muscle_volume_slope(d.mc, d.mf, e_an) * de_an;
      dx[o] = npoly / V_ag * (RT * md_ag - p_ag * Vd_ag);  // pam::pressure_rate with R_gas T prepared
      dx[o + 1] = npoly / V_an * (RT * md_an - p_an * Vd_an);
    }

    if (N > 0) {
      pam::local::slip_rates(d.slip, z_ag, de_ag, dx.data() + o + 3);
      pam::local::slip_rates(d.slip, z_an, de_an, dx.data() + o + 3 + N);
    }
    const double F_ag = muscle_tension(d.mc, d.mf, d.slip, patm, p_ag, e_ag, de_ag, z_ag, J.hysteresis);
    const double F_an = muscle_tension(d.mc, d.mf, d.slip, patm, p_an, e_an, de_an, z_an, J.hysteresis);
    tau[j] = R * (F_ag - F_an) - pam::local::joint_friction(J.friction, dth);
    if (!cfg_.disturbances.empty()) tau[j] += disturbance_torque(cfg_.disturbances, j, t);
    dx[j] = dth;
  }
  const auto ni = idx(n);
  const Eigen::Map<const Eigen::VectorXd> q(x.data(), ni), dq(x.data() + n, ni), tv(tau.data(), ni);
  Eigen::Map<Eigen::VectorXd> ddq(dx.data() + n, ni);
  arm_->forward_dynamics(q, dq, tv, ddq);
}

void PamArmPlant::joints(std::span<const double> x, Measurement& m) const noexcept {
  for (std::size_t i = 0; i < n_; ++i) {
    m.q[idx(i)] = x[i];
    m.dq[idx(i)] = x[n_ + i];
  }
}

void PamArmPlant::sense_pressures(std::span<const double> x, double* out) const noexcept {
  for (std::size_t j = 0; j < n_; ++j) {
    out[2 * j] = x[jd_[j].offset];
    out[2 * j + 1] = x[jd_[j].offset + 1];
  }
}

PamArmPlant::Pair PamArmPlant::pressures(std::span<const double> x, std::size_t j) const noexcept {
  return {x[jd_[j].offset], x[jd_[j].offset + 1]};
}

PamArmPlant::Pair PamArmPlant::contractions(std::span<const double> x, std::size_t j) const noexcept {
  const auto& J = cfg_.joints[j];
  const double r = J.pulley_radius * (x[j] - J.neutral_angle) / jd_[j].mc.l0;
  return {J.kappa0 + r, J.kappa0 - r};
}

PamArmPlant::Pair PamArmPlant::volumes(std::span<const double> x, std::size_t j) const noexcept {
  const auto e = contractions(x, j);
  const auto& mc = jd_[j].mc;
  return {pam::muscle_volume(mc, e.ag) + mc.dead_volume, pam::muscle_volume(mc, e.an) + mc.dead_volume};
}

PamArmPlant::Pair PamArmPlant::muscle_forces(std::span<const double> x, std::size_t j) const noexcept {
  const auto& J = cfg_.joints[j];
  const auto& d = jd_[j];
  const auto e = contractions(x, j);
  const double de = J.pulley_radius * x[n_ + j] / d.mc.l0;
  const double* z = x.data() + d.offset + 3;
  return {force(d, std::max(x[d.offset], 1.0), e.ag, de, z, J.hysteresis),
          force(d, std::max(x[d.offset + 1], 1.0), e.an, -de, z + d.slip.size(), J.hysteresis)};
}

double PamArmPlant::muscle_torque(std::span<const double> x, std::size_t j) const noexcept {
  const auto f = muscle_forces(x, j);
  return cfg_.joints[j].pulley_radius * (f.ag - f.an);
}

std::vector<std::string> PamArmPlant::internal_names() const {
  std::vector<std::string> names;
  for (const char* base : {"P_ag", "P_an", "xi", "eps_ag", "eps_an", "F_ag", "F_an", "tau_m", "tau_f"})
    for (std::size_t j = 0; j < n_; ++j) names.push_back(base + std::to_string(j + 1));
  return names;
}

void PamArmPlant::internals(std::span<const double> x, double* out) const noexcept {
  const std::size_t n = n_;
  for (std::size_t j = 0; j < n; ++j) {
    const auto p = pressures(x, j);
    const auto e = contractions(x, j);
    const auto f = muscle_forces(x, j);
    out[0 * n + j] = p.ag;
    out[1 * n + j] = p.an;
    out[2 * n + j] = x[jd_[j].offset + 2];
    out[3 * n + j] = e.ag;
    out[4 * n + j] = e.an;
    out[5 * n + j] = f.ag;
    out[6 * n + j] = f.an;
    out[7 * n + j] = cfg_.joints[j].pulley_radius * (f.ag - f.an);
    out[8 * n + j] = pam::joint_friction(cfg_.joints[j].friction, x[n + j]);
  }
}

}  // namespace pamctl
