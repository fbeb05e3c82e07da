#pragma once
/// @file pneumatics.hpp
/// The air side of a joint (docs/pam-model.md): the valve that feeds its muscle pair — one 5/3
/// proportional flow valve (FESTO MPYE-5-1/8HF-710B, ISO 6358 metering edges) or one
/// proportional pressure regulator per muscle (VPPM-like) — and the polytropic chamber.
///   Ṗ = (n / V) (R_gas T ṁ − P V̇)                              (polytropic chamber)
///   valve.type flow (default, MPYE-like 5/3 proportional flow valve):
///     ṁ = ISO 6358 flow through the valve's supply and exhaust edges (opening from the spool ξ)
///     ξ̇ = ω_v ((u − 5)/5 − ξ)                                   (first-order spool)
///   valve.type pressure (one VPPM-like proportional pressure regulator per muscle):
///     x = (u − u_min)/(u_max − u_min) to the agonist's regulator, 1 − x to the antagonist's
///     P_set = min(p_range · max(0, (c − d)/(1 − d)), P_s(t)) gauge, c = x (order 1) or ξ (order 2)
///     ξ̇ = (x − ξ)/τ2 (order 2; ξ̇ = 0 for order 1)
///     Ṗ = −n P V̇/V + dz(P_set − P_g, h/2)/τ1                    (dz: C¹ dead zone = hysteresis)

#include <algorithm>
#include <cmath>

namespace pamctl {

/// Which valve drives a joint's muscle pair (`plant.valve.type`).
enum class ValveType {
  /// One 5/3 proportional flow valve per joint (MPYE-like): volts set the spool ξ, the muscles
  /// fill and exhaust through its ISO 6358 metering edges. Default.
  Flow,
  /// One proportional pressure regulator per muscle (VPPM-like): volts set each muscle's
  /// pressure through a first- or second-order lag with a dead band and a hysteresis band.
  Pressure,
};

/// Proportional pressure regulators (ValveType::Pressure), one per muscle, both fed from the one
/// D/A channel of the joint: the agonist's regulator gets the normalised command
/// x = (u − u_min)/(u_max − u_min), the antagonist's 1 − x (an inverting amplifier), so the
/// mid-range command (u_centre = 5 V with the defaults) sets both to the same setpoint
/// (co-contraction). Setpoint (gauge):
///   P_set = min(p_range · max(0, (c − d)/(1 − d)), P_s(t)),   c = x (order 1) or ξ (order 2)
/// Output: Ṗ = −n P V̇/V + dz(P_set − P_g)/τ1, dz = 0 within ±h/2 (the regulator's valve is
/// closed there: the chamber is closed), C¹ quadratic over `blend`, then slope 1. The regulator
/// compensates the muscle's volume changes through its own loop (the −n P V̇/V term is what its
/// lag lets through); its output flow limit is not modelled. docs/pam-pneumatics.md "Valve types".
struct PressureRegulatorParams {
  /// Setpoint at full command, gauge [Pa]; 0 = the supply pressure at t = 0. The setpoint is
  /// always capped at the supply pressure P_s(t).
  double pressure_range = 0.0;
  int order = 1;                         ///< 1: lag τ1 only; 2: a command lag τ2 (state ξ) before it
  double time_constant = 0.02;           ///< τ1 of the pressure lag [s] (assumption)
  double command_time_constant = 0.005;  ///< τ2 of the command lag, order 2 only [s] (assumption)
  double dead_band = 0.01;    ///< d: commands below this fraction of the input range set 0 (assumption, 0.1 V)
  double hysteresis = 0.005;  ///< h / p_range: the band's full width as a fraction of full scale ([M] 0.5 % FS)
  double blend = 0.001;       ///< w / p_range: width of the C¹ blend at the band edges (assumption)
};

/// The valve of one joint. Defaults: MPYE-5-1/8HF-710B (flow) as the research note gives it.
struct ValveParams {
  ValveType type = ValveType::Flow;
  double sonic_conductance =
      2.75e-8;  ///< C per metering edge, fully open [m³/(s Pa)] (= 2.75 dm³/(s bar), [R] from 700 l/min [M])
  double critical_ratio = 0.3;  ///< b [-] (spool valves 0.2–0.45 [M])
  double laminar_ratio =
      0.999;  ///< above this p_down/p_up the flow function falls linearly to 0 [-] (ISO 6358-1:2013 [M])
  double leakage_conductance =
      2.75e-11;  ///< C of every edge at any opening (centre leakage) [m³/(s Pa)] (assumption: 0.1 % of C)
  double bandwidth_hz = 100.0;  ///< first-order spool bandwidth [Hz] (≈ 100 Hz class [M])
  double dead_band = 0.02;      ///< spool overlap: an edge opens for ξ > dead_band [-] (assumption, = 0.1 V)
  double blend = 0.02;          ///< width of the C¹ quadratic opening blend past the overlap [-] (assumption)
  double u_min = 0.0, u_centre = 5.0, u_max = 10.0;  ///< command range and centre [V]
  /// Flow: false = u > 5 V connects the agonist (port 2) to supply, the antagonist (port 4) to
  /// exhaust. Pressure: false = the agonist's regulator gets x, the antagonist's 1 − x.
  bool invert = false;
  PressureRegulatorParams regulator;  ///< used only with type Pressure
};

namespace pam {

/// ISO 6358 flow function φ(r), r = p_down/p_up ∈ [0, 1]: 1 for r ≤ b (choked),
/// sqrt(1 − ((r − b)/(1 − b))²) up to r_lam, then linear to 0 at r = 1.
[[nodiscard]] double flow_function(double r, double b, double r_lam) noexcept;

struct GasConstants {
  double rho0 = 1.185, T0 = 293.15, T = 293.0;
};
/// Mass flow [kg/s] from a to b through an edge of sonic conductance C [m³/(s Pa)]:
/// C ρ0 p_up sqrt(T0/T) φ(p_down/p_up), positive when p_a > p_b, negative (reversed) otherwise.
[[nodiscard]] double iso6358_mass_flow(double C, double p_a, double p_b, double b, double r_lam,
                                       const GasConstants& g) noexcept;

/// Normalised opening of a metering edge (0 … 1) for spool position xi: exactly 0 for
/// xi ≤ dead_band, quadratic over `blend`, then linear, 1 at xi = 1 (C¹).
[[nodiscard]] double valve_opening(double xi, double dead_band, double blend) noexcept;

/// The pressure regulators' static map and its inverse (ValveType::Pressure), for a
/// controller-side drive. `p_range` is the full-scale setpoint, gauge [Pa]: regulator_range()
/// gives the plant's. The map ignores the lag, the hysteresis band and the cap at the supply.
///
///   x = clamp((u − u_min)/(u_max − u_min), 0, 1), swapped to 1 − x when `invert`;
///   P_set,ag = p_range s(x), P_set,an = p_range s(1 − x), s(c) = max(0, (c − d)/(1 − d)).
///
/// ΔP = P_set,ag − P_set,an is continuous and strictly increasing in x (d < 1/2): slope
/// 2 p_range/(1 − d) for d ≤ x ≤ 1 − d (both regulators active, P_ag + P_an = p_range (1 − 2d)/(1 − d)),
/// p_range/(1 − d) beyond (one regulator at 0); ΔP(0) = −p_range, ΔP(1) = +p_range.
struct RegulatorSetpoints {
  double ag = 0.0, an = 0.0;  ///< gauge [Pa]
};
/// Full-scale setpoint [Pa gauge] of a regulator for supply gauge pressure `supply`:
/// `regulator.pressure_range`, or `supply` when that is 0.
[[nodiscard]] double regulator_range(const ValveParams& v, double supply) noexcept;
/// Volts → setpoint gauge pressures of the agonist's and the antagonist's regulator.
[[nodiscard]] RegulatorSetpoints regulator_setpoints(const ValveParams& v, double p_range, double u) noexcept;
/// A desired setpoint difference ΔP = P_ag − P_an [Pa] → volts: the inverse of
/// regulator_setpoints() on [−p_range, p_range] (ΔP outside is clamped to it, so the result
/// lies in [u_min, u_max]). regulator_setpoints(v, p, regulator_volts(v, p, ΔP)) gives ΔP back.
[[nodiscard]] double regulator_volts(const ValveParams& v, double p_range, double dp) noexcept;
/// The C¹ dead zone of the regulator's output: 0 for |e| ≤ a, sign(e) (|e| − a)²/(2w) for
/// a < |e| < a + w, sign(e) (|e| − a − w/2) beyond (w = 0: the plain dead zone).
[[nodiscard]] double smooth_dead_zone(double e, double a, double w) noexcept;

/// Polytropic chamber: Ṗ = (n/V)(R T ṁ − P V̇) [Pa/s].
[[nodiscard]] inline double pressure_rate(double n, double R, double T, double P, double V, double Vdot,
                                          double mdot) noexcept {
  return n / V * (R * T * mdot - P * Vdot);
}

/// The plant's prepared kernels (docs/pam-accuracy.md "Simulation speed"): the formulas of the
/// functions above with their configuration-only factors computed once, and a division by such a
/// factor as a multiplication by its reciprocal (issue 35: within an ulp or two of the quotient).
/// The public functions call the kernels with freshly computed factors: one arithmetic for both.
namespace kernel {

/// ISO 6358 flow-function constants: b, 1 − b, r_lam, φ(r_lam), 1 − r_lam, 1/(1 − b) and the
/// laminar end's slope φ(r_lam)/(1 − r_lam) (multiplications where the plain formula divides).
struct FlowShape {
  double b = 0, omb = 1, r_lam = 0, phi_lam = 1, omr = 1, inv_omb = 1, lam_slope = 1;
};
[[nodiscard]] FlowShape flow_shape(double b, double r_lam) noexcept;

inline double flow_sub(double x, const FlowShape& f) noexcept {
  const double s = (x - f.b) * f.inv_omb;
  return std::sqrt(std::max(0.0, 1.0 - s * s));
}
inline double flow_function(double r, const FlowShape& f) noexcept {
  if (r <= f.b) return 1.0;
  if (r >= 1.0) return 0.0;
  if (r <= f.r_lam) return flow_sub(r, f);
  return f.lam_slope * (1.0 - r);  // laminar end: linear to 0 (finite slope at r = 1)
}
/// iso6358_mass_flow() with scale = C ρ0 sqrt(T0/T).
inline double mass_flow(double scale, double p_a, double p_b, const FlowShape& f) noexcept {
  if (p_a >= p_b) {
    if (p_a <= 0.0) return 0.0;
    return scale * p_a * flow_function(p_b / p_a, f);
  }
  if (p_b <= 0.0) return 0.0;
  return -scale * p_b * flow_function(p_a / p_b, f);
}

/// Metering-edge opening constants: dead band d, d + w, 2w, w/2, raw opening at ξ = 1, and the
/// reciprocals of 2w and of that opening.
struct Opening {
  double db = 0, db_bl = 0, two_bl = 0, half_bl = 0, full = 1, inv_two_bl = 0, inv_full = 1;
};
[[nodiscard]] Opening opening(double dead_band, double blend) noexcept;
inline double opening_raw(double x, const Opening& o) noexcept {
  if (x <= o.db) return 0.0;
  if (x < o.db_bl) return (x - o.db) * (x - o.db) * o.inv_two_bl;
  return x - o.db - o.half_bl;
}
inline double valve_opening(double xi, const Opening& o) noexcept {
  return opening_raw(std::min(xi, 1.0), o) * o.inv_full;
}

}  // namespace kernel

}  // namespace pam

}  // namespace pamctl
