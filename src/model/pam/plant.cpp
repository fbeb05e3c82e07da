/// @file plant.cpp
/// PamArmPlant (model/pam/plant.hpp): the initial state, the derivative and the logged signals.

#include "pamctl/model/pam/plant.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "local.hpp"

namespace pamctl {

using pam::local::bad;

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
  two_ = dynamic_cast<const TwoLinkArm*>(arm_.get());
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
    d.leak_flow = pam::kernel::flow_shape(0.5, 0.999);  // a sharp-edged hole (muscle-leak, muscle-burst)
    d.rl0 = J.pulley_radius / d.mc.l0;
    d.inv_vs = 1.0 / J.friction.stribeck_velocity;
    d.inv_ve = 1.0 / J.friction.smoothing_velocity;
    d.inv_up = 1.0 / (J.valve.u_max - J.valve.u_centre);
    d.inv_dn = 1.0 / (J.valve.u_centre - J.valve.u_min);
    off += 3 + 2 * d.slip.size();
  }
  size_ = off;
  const auto& sv = cfg_.safety_valve;
  safety_flow_ = pam::kernel::flow_shape(sv.critical_ratio, 0.999);
  safety_scale_ = sv.sonic_conductance * gas_.rho0 * std::sqrt(gas_.T0 / gas_.T);
  p_equalise_ = sv.equalise_pressure > 0.0 ? sv.equalise_pressure : 0.5 * cfg_.supply_at(0.0);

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
    d.xi0 = V.type == ValveType::Pressure
                ? pam::local::regulator_command_for(V.regulator.dead_band, d.p_range, d.p0_ag - d.p0_an)
                : 0.0;
  }
}

void PamArmPlant::initial_state(std::span<double> x) const {
  safety_.fill(SafeAction::Hold);  // a run starts with the safety valves closed
  any_safety_ = false;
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
                             const double* z) noexcept {
  const double pg = p_abs - patm;
  double f = pam::kernel::tondu_lopez_force(mc, mf, pg, eps);
  if (slip.size() > 0) f -= std::max(0.0, pg) * slip.inverse_p_ref() * pam::local::slip_force(slip, z);
  return std::max(0.0, f) + pam::local::wall_force(mc, eps, deps);
}

// The contractions of a joint's muscles and their rates at pulley angle th (from θ = 0) [-].
struct Strain {
  double ag = 0.0, an = 0.0, d_ag = 0.0, d_an = 0.0;
};
inline Strain strain(const PamJointConfig& J, double rl0, double th, double dth) noexcept {
  const double de_ag = dth * rl0;
  return {J.kappa0 + th * rl0, J.kappa0 - th * rl0, de_ag, -de_ag};
}

// A joint's muscles this instant: absolute pressures [Pa], volumes with the dead volume [m³], V̇ [m³/s].
struct Chambers {
  double p_ag, p_an, V_ag, V_an, Vd_ag, Vd_an;
};

// The air: atmosphere and supply (absolute) [Pa], polytropic index n, R_gas T, ρ0.
struct Air {
  double patm, ps, npoly, RT, rho0;
};

// The plant faults acting on one joint at one instant (PamRigConfig::faults; docs/rig-robustness.md).
struct JointFault {
  double leak_ag = 0.0, leak_an = 0.0;  // C ρ0 sqrt(T0/T) of the muscles' leak orifices [kg/(s Pa)]
  double scale = 1.0;                   // valve conductance (regulator rate) scale
  double gap = 0.0;                     // backlash width [rad]
  bool safe = false;                    // regulators: the safe action's set point replaces the command's
  double safe_set = 0.0;                // that set point, gauge [Pa]
};
JointFault joint_fault(const std::vector<PamPlantFault>& faults, std::size_t j, double t, double rho0_sq) noexcept {
  JointFault f;
  for (const auto& pf : faults) {
    if (pf.joint != j || !(t >= pf.start && t < pf.end)) continue;
    if (pf.kind == PamPlantFault::Kind::Leak) {
      const double grown = pf.ramp > 0.0 ? std::min(1.0, (t - pf.start) / pf.ramp) : 1.0;
      (pf.antagonist ? f.leak_an : f.leak_ag) += pf.value * grown * rho0_sq;
    } else if (pf.kind == PamPlantFault::Kind::Blockage) {
      f.scale *= pf.value;
    } else {
      f.gap = std::max(f.gap, pf.value);
    }
  }
  return f;
}

// Backlash of width `gap` between the (massless) pulley and the joint: the pulley sits at
// θ_p = θ + δ, |δ| ≤ gap/2, where the muscle pair's torque τ_m(θ_p) (decreasing in θ_p) balances
// the contact. τ_m(θ + gap/2) ≥ 0: pressed on the upper edge, τ_m(θ − gap/2) ≤ 0: on the lower
// one (both transmit τ_m there; the pulley moves with the joint); else it floats inside the band
// at the secant zero of τ_m between the edges, at rest, and transmits nothing. Returns whether
// the torque is transmitted; `s` gets the pulley's strains.
bool backlash(const PamJointConfig& J, const pam::MuscleConstants& mc, const pam::kernel::MuscleFactors& mf, double rl0,
              const pam::MaxwellSlip& slip, double patm, double gap, double th, double dth, const Chambers& c,
              const double* z_ag, const double* z_an, Strain& s) noexcept {
  const auto torque = [&](double thp) {
    const Strain e = strain(J, rl0, thp, dth);
    return J.pulley_radius * (muscle_tension(mc, mf, slip, patm, c.p_ag, e.ag, e.d_ag, z_ag) -
                              muscle_tension(mc, mf, slip, patm, c.p_an, e.an, e.d_an, z_an));
  };
  const double h = 0.5 * gap, hi = torque(th + h), lo = torque(th - h);
  if (hi >= 0.0 || lo <= 0.0) {
    s = strain(J, rl0, hi >= 0.0 ? th + h : th - h, dth);
    return true;
  }
  s = strain(J, rl0, th - h + gap * lo / (lo - hi), 0.0);
  return false;
}

// Pressure regulators: setpoint from the (lagged) command, lag τ1 with a hysteresis band (rate
// scaled by a blockage), minus a leak. out: Ṗ_ag, Ṗ_an, ξ̇.
inline void regulator_rates(const ValveParams& V, double p_range, const pam::kernel::FlowShape& leak_flow, const Air& a,
                            double u, double xi, const Chambers& c, const JointFault& f, double* out) noexcept {
  const auto& G = V.regulator;
  const double xc = pam::local::regulator_command(V, u);
  out[2] = G.order == 2 ? (xc - xi) / G.command_time_constant : 0.0;
  const double cmd = G.order == 2 ? xi : xc;
  const double cap = std::max(0.0, a.ps - a.patm), pr = p_range;
  double set_ag = std::min(pr * pam::local::regulator_shape(cmd, G.dead_band), cap);
  double set_an = std::min(pr * pam::local::regulator_shape(1.0 - cmd, G.dead_band), cap);
  if (f.safe) set_ag = set_an = std::min(f.safe_set, cap);  // vent (0) or equalise (Plant::set_safety)
  const double half = 0.5 * G.hysteresis * pr, w = G.blend * pr;
  double r_ag = pam::smooth_dead_zone(set_ag - (c.p_ag - a.patm), half, w) / G.time_constant;
  double r_an = pam::smooth_dead_zone(set_an - (c.p_an - a.patm), half, w) / G.time_constant;
  r_ag = f.scale * r_ag - a.npoly / c.V_ag * (a.RT * pam::kernel::mass_flow(f.leak_ag, c.p_ag, a.patm, leak_flow));
  r_an = f.scale * r_an - a.npoly / c.V_an * (a.RT * pam::kernel::mass_flow(f.leak_an, c.p_an, a.patm, leak_flow));
  out[0] = r_ag - a.npoly * c.p_ag * c.Vd_ag / c.V_ag;
  out[1] = r_an - a.npoly * c.p_an * c.Vd_an / c.V_an;
}

// Flow valve: the spool (first order towards the normalised command) and the ISO 6358 flows
// through its metering edges (ξ > 0 opens supply → agonist and antagonist → exhaust, ξ < 0 the
// others; conductance scaled by a blockage), minus the leaks, into the polytropic chambers.
inline void flow_rates(const ValveParams& V, double spool_rate, double inv_up, double inv_dn,
                       const pam::kernel::Opening& open, const pam::kernel::FlowShape& flow,
                       const pam::kernel::FlowShape& leak_flow, double sq, const Air& a, double u, double xi,
                       const Chambers& c, const JointFault& f, double* out) noexcept {
  const double uc = std::clamp(u, V.u_min, V.u_max) - V.u_centre;
  double s = uc * (uc >= 0.0 ? inv_up : inv_dn);
  if (V.invert) s = -s;
  out[2] = spool_rate * (s - xi);
  const double op = pam::kernel::valve_opening(xi, open), on = pam::kernel::valve_opening(-xi, open);
  const double Cm = V.sonic_conductance, Cl = V.leakage_conductance, rho0 = a.rho0;
  const double sc_p = (Cm * op + Cl) * rho0 * sq * f.scale, sc_n = (Cm * on + Cl) * rho0 * sq * f.scale;
  const double ps = a.ps, patm = a.patm;
  const double md_ag = pam::kernel::mass_flow(sc_p, ps, c.p_ag, flow) -
                       pam::kernel::mass_flow(sc_n, c.p_ag, patm, flow) -
                       pam::kernel::mass_flow(f.leak_ag, c.p_ag, patm, leak_flow);
  const double md_an = pam::kernel::mass_flow(sc_n, ps, c.p_an, flow) -
                       pam::kernel::mass_flow(sc_p, c.p_an, patm, flow) -
                       pam::kernel::mass_flow(f.leak_an, c.p_an, patm, leak_flow);
  out[0] = a.npoly / c.V_ag * (a.RT * md_ag - c.p_ag * c.Vd_ag);  // pam::pressure_rate with R_gas T prepared
  out[1] = a.npoly / c.V_an * (a.RT * md_an - c.p_an * c.Vd_an);
}

}  // namespace

double PamArmPlant::force(const JointData& d, double p_abs, double eps, double deps, const double* z) const noexcept {
  return muscle_tension(d.mc, d.mf, d.slip, cfg_.atmospheric_pressure, p_abs, eps, deps, z);
}

// derivative() with the plant faults of cfg_.faults (docs/rig-robustness.md "Fault models"): the
// healthy terms with the leaks' flows, the blockage's scale and the backlash's pulley added.
void PamArmPlant::faulty_rates(double t, std::span<const double> x, std::span<const double> u,
                               std::span<double> dx) const noexcept {
  const std::size_t n = n_;
  const double patm = cfg_.atmospheric_pressure;
  const Air air{patm, patm + cfg_.supply_at(t), cfg_.polytropic_index, cfg_.gas_constant * cfg_.temperature, gas_.rho0};
  std::array<double, kMaxJoints> tau{};
  for (std::size_t j = 0; j < n; ++j) {
    const auto& J = cfg_.joints[j];
    const auto& d = jd_[j];
    const std::size_t o = d.offset, N = d.slip.size();
    const double th = x[j] - J.neutral_angle, dth = x[n + j];
    Chambers c{std::max(x[o], 1.0), std::max(x[o + 1], 1.0), 0.0, 0.0, 0.0, 0.0};
    const double* z_ag = x.data() + o + 3;
    const double* z_an = z_ag + N;
    Strain e = strain(J, d.rl0, th, dth);
    JointFault f = joint_fault(cfg_.faults, j, t, gas_.rho0 * d.sqrt_temp);
    bool transmit = true;
    if (f.gap > 0.0) transmit = backlash(J, d.mc, d.mf, d.rl0, d.slip, patm, f.gap, th, dth, c, z_ag, z_an, e);
    c.V_ag = pam::kernel::muscle_volume(d.mc, d.mf, e.ag) + d.mc.dead_volume;
    c.V_an = pam::kernel::muscle_volume(d.mc, d.mf, e.an) + d.mc.dead_volume;
    c.Vd_ag = pam::kernel::muscle_volume_slope(d.mc, d.mf, e.ag) * e.d_ag;
    c.Vd_an = pam::kernel::muscle_volume_slope(d.mc, d.mf, e.an) * e.d_an;
    const SafeAction sa = safety_[j];  // the safety valve (Plant::set_safety)
    const double line = sa == SafeAction::Vent ? 0.0 : std::min(p_equalise_, std::max(0.0, air.ps - patm));
    if (J.valve.type == ValveType::Pressure) {
      f.safe = sa != SafeAction::Hold;
      f.safe_set = line;
      regulator_rates(J.valve, d.p_range, d.leak_flow, air, u[j], x[o + 2], c, f, dx.data() + o);
    } else {
      flow_rates(J.valve, d.spool_rate, d.inv_up, d.inv_dn, d.open, d.flow, d.leak_flow, d.sqrt_temp, air, u[j],
                 x[o + 2], c, f, dx.data() + o);
      if (sa != SafeAction::Hold) safety_rates(patm + line, c.p_ag, c.p_an, c.V_ag, c.V_an, dx.data() + o);
    }
    if (N > 0) {
      pam::local::slip_rates(d.slip, z_ag, e.d_ag, dx.data() + o + 3);
      pam::local::slip_rates(d.slip, z_an, e.d_an, dx.data() + o + 3 + N);
    }
    const double F_ag = muscle_tension(d.mc, d.mf, d.slip, patm, c.p_ag, e.ag, e.d_ag, z_ag);
    const double F_an = muscle_tension(d.mc, d.mf, d.slip, patm, c.p_an, e.an, e.d_an, z_an);
    tau[j] = (transmit ? J.pulley_radius * (F_ag - F_an) : 0.0) -
             pam::local::joint_friction(J.friction, d.inv_vs, d.inv_ve, dth);
    if (!cfg_.disturbances.empty()) tau[j] += disturbance_torque(cfg_.disturbances, j, t);
    dx[j] = dth;
  }
  arm_accelerations(x, tau.data(), dx);
}

void PamArmPlant::arm_accelerations(std::span<const double> x, const double* tau, std::span<double> dx) const noexcept {
  const std::size_t n = n_;
  if (two_) {  // TwoLinkArm::forward_dynamics's arithmetic, called directly
    two_->accelerations(x[0], x[1], x[2], x[3], tau[0], tau[1], dx.data() + 2);
    return;
  }
  const auto ni = idx(n);
  const Eigen::Map<const Eigen::VectorXd> q(x.data(), ni), dq(x.data() + n, ni), tv(tau, ni);
  Eigen::Map<Eigen::VectorXd> ddq(dx.data() + n, ni);
  arm_->forward_dynamics(q, dq, tv, ddq);
}

void PamArmPlant::safety_rates(double p_line, double p_ag, double p_an, double V_ag, double V_an,
                               double* dx) const noexcept {
  const double k = cfg_.polytropic_index * cfg_.gas_constant * cfg_.temperature;  // n R T: Ṗ = n R T ṁ / V
  dx[0] += k / V_ag * pam::kernel::mass_flow(safety_scale_, p_line, p_ag, safety_flow_);
  dx[1] += k / V_an * pam::kernel::mass_flow(safety_scale_, p_line, p_an, safety_flow_);
}

bool PamArmPlant::set_safety(std::size_t j, SafeAction a) const noexcept {
  if (j >= n_) return false;
  safety_[j] = a;
  any_safety_ = std::any_of(safety_.begin(), safety_.begin() + static_cast<std::ptrdiff_t>(n_),
                            [](SafeAction s) { return s != SafeAction::Hold; });
  return true;
}

void PamArmPlant::derivative(double t, std::span<const double> x, std::span<const double> u,
                             std::span<double> dx) const noexcept {
  // Faults or a switched safety valve: the general path (the healthy rig's operations below, unchanged).
  if (!cfg_.faults.empty() || any_safety_) return faulty_rates(t, x, u, dx);
  healthy_rates<true>(t, x, u, dx);
}

void PamArmPlant::chamber_rates(double t, std::span<const double> x, std::span<const double> u,
                                std::span<double> dx) const noexcept {
  if (!cfg_.faults.empty() || any_safety_) return faulty_rates(t, x, u, dx);
  healthy_rates<false>(t, x, u, dx);
}

template <bool Mechanics>
void PamArmPlant::healthy_rates(double t, std::span<const double> x, std::span<const double> u,
                                std::span<double> dx) const noexcept {
  const std::size_t n = n_;
  const double patm = cfg_.atmospheric_pressure;
  const double ps = patm + cfg_.supply_at(t);
  const double npoly = cfg_.polytropic_index, RT = cfg_.gas_constant * cfg_.temperature;
  [[maybe_unused]] std::array<double, kMaxJoints> tau{};
  for (std::size_t j = 0; j < n; ++j) {
    const auto& J = cfg_.joints[j];
    const auto& d = jd_[j];
    const auto& V = J.valve;
    const std::size_t o = d.offset, N = d.slip.size();
    [[maybe_unused]] const double R = J.pulley_radius;
    const double th = x[j] - J.neutral_angle, dth = x[n + j];
    const double e_ag = J.kappa0 + th * d.rl0, e_an = J.kappa0 - th * d.rl0;
    const double de_ag = dth * d.rl0, de_an = -de_ag;
    const double p_ag = std::max(x[o], 1.0), p_an = std::max(x[o + 1], 1.0), xi = x[o + 2];
    const double* z_ag = x.data() + o + 3;
    const double* z_an = z_ag + N;

    if (V.type == ValveType::Pressure) {
      // One regulator per muscle: setpoint from the (lagged) command, lag τ1 with a hysteresis band.
      const auto& G = V.regulator;
      const double xc = pam::local::regulator_command(V, u[j]);
      dx[o + 2] = G.order == 2 ? (xc - xi) / G.command_time_constant : 0.0;
      const double c = G.order == 2 ? xi : xc;
      const double cap = std::max(0.0, ps - patm), pr = d.p_range;
      const double set_ag = std::min(pr * pam::local::regulator_shape(c, G.dead_band), cap);
      const double set_an = std::min(pr * pam::local::regulator_shape(1.0 - c, G.dead_band), cap);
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
      double s = uc * (uc >= 0.0 ? d.inv_up : d.inv_dn);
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
    if constexpr (Mechanics) {
      const double F_ag = muscle_tension(d.mc, d.mf, d.slip, patm, p_ag, e_ag, de_ag, z_ag);
      const double F_an = muscle_tension(d.mc, d.mf, d.slip, patm, p_an, e_an, de_an, z_an);
      tau[j] = R * (F_ag - F_an) - pam::local::joint_friction(J.friction, d.inv_vs, d.inv_ve, dth);
      if (!cfg_.disturbances.empty()) tau[j] += disturbance_torque(cfg_.disturbances, j, t);
      dx[j] = dth;
    }
  }
  if constexpr (Mechanics) arm_accelerations(x, tau.data(), dx);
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
  const double r = (x[j] - J.neutral_angle) * jd_[j].rl0;
  return {J.kappa0 + r, J.kappa0 - r};
}

PamArmPlant::Pair PamArmPlant::volumes(std::span<const double> x, std::size_t j) const noexcept {
  const auto e = contractions(x, j);
  const auto& mc = jd_[j].mc;
  return {pam::muscle_volume(mc, e.ag) + mc.dead_volume, pam::muscle_volume(mc, e.an) + mc.dead_volume};
}

PamArmPlant::Pair PamArmPlant::muscle_forces(std::span<const double> x, std::size_t j) const noexcept {
  const auto& d = jd_[j];
  const auto e = contractions(x, j);
  const double de = x[n_ + j] * d.rl0;
  const double* z = x.data() + d.offset + 3;
  return {force(d, std::max(x[d.offset], 1.0), e.ag, de, z),
          force(d, std::max(x[d.offset + 1], 1.0), e.an, -de, z + d.slip.size())};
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
    out[8 * n + j] = pam::local::joint_friction(cfg_.joints[j].friction, jd_[j].inv_vs, jd_[j].inv_ve, x[n + j]);
  }
}

}  // namespace pamctl
