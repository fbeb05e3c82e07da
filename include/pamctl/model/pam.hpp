#pragma once
/// @file pam.hpp
/// The PAM rig as a plant (SPEC §7): a rigid arm whose joints are each driven by an
/// antagonistic pair of pneumatic artificial muscles (FESTO MAS-10-N-220) on a pulley, fed by
/// one 5/3 proportional flow valve (FESTO MPYE-5-1/8HF-710B) per joint, or (valve.type pressure)
/// one proportional pressure regulator (VPPM-like) per muscle. Input: one voltage per joint.
///
/// Per joint j (θ = q_j − neutral_angle), per muscle m ∈ {ag, an}:
///   ε_ag = κ0 + R θ / l0,  ε_an = κ0 − R θ / l0            (l = l0 (1 − κ0) ∓ R θ, ε = (l0 − l)/l0)
///   F_TL(P, ε) = π r0² P_g [a (1 − k ε)² − b],  a = 3/tan²α0, b = 1/sin²α0   (Tondu–Lopez)
///   F = max(0, F_TL(P_g, clamp(ε, 0, ε_max)) − (P_g/p_ref) F_h(z)) + F_wall(ε, ε̇)
///   V = V_m(clamp(ε, 0, ε_max)) + V_dead,  V_m = π r0² l0 [1 + a (1 − (1 − k_v ε)³)/(3 k_v) − b ε]
///   Ṗ = (n / V) (R_gas T ṁ − P V̇)                              (polytropic chamber)
///   valve.type flow (default, MPYE-like 5/3 proportional flow valve):
///     ṁ = ISO 6358 flow through the valve's supply and exhaust edges (opening from the spool ξ)
///     ξ̇ = ω_v ((u − 5)/5 − ξ)                                   (first-order spool)
///   valve.type pressure (one VPPM-like proportional pressure regulator per muscle):
///     x = (u − u_min)/(u_max − u_min) to the agonist's regulator, 1 − x to the antagonist's
///     P_set = min(p_range · max(0, (c − d)/(1 − d)), P_s(t)) gauge, c = x (order 1) or ξ (order 2)
///     ξ̇ = (x − ξ)/τ2 (order 2; ξ̇ = 0 for order 1)
///     Ṗ = −n P V̇/V + dz(P_set − P_g, h/2)/τ1                    (dz: C¹ dead zone = hysteresis)
///   ż_i = ε̇ (1 − H(ε̇ z_i) |z_i/Δ_i|^p)                          (smooth Maxwell-slip elements)
///   τ_j = R (F_ag − F_an) − τ_friction(q̇_j);   M(q) q̈ + C1 q̇ + G(q) = τ
/// docs/pam-model.md derives every equation and gives every default with its source.
///
/// State x = [q (n), q̇ (n), then per joint j: P_ag, P_an (absolute, Pa), ξ, z_ag (N_j), z_an (N_j)];
/// ξ is the spool (flow) or the lagged normalised agonist command (pressure, order 2; constant for order 1).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pamctl/model/plant.hpp"
#include "pamctl/model/rigid_arm.hpp"

namespace pamctl {

/// How the muscle volume depends on contraction.
enum class MuscleVolumeModel {
  /// V_m with k_v = k: the volume whose virtual work −P dV = F dl reproduces the Tondu–Lopez
  /// force exactly (closed chambers are conservative). Default.
  EnergyConsistent,
  /// V_m with k_v = 1: the ideal braided cylinder of Chou–Hannaford (V = π D² L / 4 with
  /// D = b_t sin α / (n π), L = b_t cos α), which ignores the end-effect factor k.
  BraidCylinder,
};

/// One muscle type (both muscles of a pair use it). Defaults: FESTO MAS-10-N-220.
struct MuscleParams {
  double l0 = 0.22;             ///< nominal length [m] (type code "-220")
  double r0 = 0.005;            ///< nominal inner radius [m] (10 mm inner diameter)
  double alpha0_deg = 20.0;     ///< braid angle at rest [deg] (research note §3.2, [R]); < 54.7356°
  double eps_max = 0.25;        ///< contraction at which the force vanishes [-] (Festo: ≈ 25 % stroke); sets k
  double dead_volume = 1.0e-5;  ///< tube + fittings volume per muscle [m³] (assumption: ≈ 0.8 m of 4 mm-ID tube)
  MuscleVolumeModel volume_model = MuscleVolumeModel::EnergyConsistent;
  double wall_stiffness = 2.0e4;  ///< tension per unit strain when stretched beyond l0 (ε < 0) [N] (assumption)
  double wall_damping = 2.0e5;    ///< Hunt–Crossley damping of that wall: F += d δ δ̇ [N s] (assumption)
  /// Multiplies the static (Tondu–Lopez) force of the *true* muscle: 1.3 / 0.7 model a ±30 %
  /// force-parameter error against the nominal model a controller's actuator inverse uses.
  double force_scale = 1.0;
};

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

/// Joint friction τ_f = [τ_c + (τ_s − τ_c) exp(−(q̇/ω_s)²)] tanh(q̇/v_ε) + b q̇ (assumptions).
struct FrictionParams {
  double coulomb = 0.02;             ///< τ_c [N m]
  double stiction = 0.03;            ///< τ_s [N m] (Stribeck peak)
  double stribeck_velocity = 0.1;    ///< ω_s [rad/s]
  double viscous = 0.1;              ///< b [N m s/rad]
  double smoothing_velocity = 1e-3;  ///< v_ε of the tanh [rad/s] (research note §3.5 [R])
};

/// Force hysteresis of each muscle: N smooth Maxwell-slip elements on the contraction ε.
/// Element i: threshold Δ_i = (i/N) slip_range, stiffness k_i = width / (2 N Δ_i), so the
/// saturated element forces sum to ±width/2 and the loop is `width` wide at pressure p_ref
/// (the force term scales with P_gauge/p_ref). Contracting lowers the force, extending raises it.
struct HysteresisParams {
  bool enabled = true;
  int elements = 5;  ///< N
  double width =
      25.0;  ///< total loop width at p_ref [N] (≈ 5.6 % of F_TL(4 bar, ε = 0) = 443 N; research note: 5–10 %)
  double p_ref = 4.0e5;      ///< gauge pressure at which the width holds [Pa]
  double slip_range = 0.02;  ///< Δ_N, largest element threshold in contraction [-] (assumption)
  int sharpness = 8;         ///< p ≥ 1: how abruptly an element saturates (∞ = ideal elasto-slide)
};

struct PamJointConfig {
  double pulley_radius = 0.02;  ///< R [m] (research note §3.5: 0.015–0.02 [R])
  double kappa0 = 0.125;        ///< pre-contraction of both muscles at θ = 0 [-] (half the stroke)
  double neutral_angle = 0.0;   ///< joint angle q at which θ = 0 (symmetric pair) [rad]
  MuscleParams muscle;
  ValveParams valve;
  FrictionParams friction;
  HysteresisParams hysteresis;
};

/// Piecewise-linear schedule v(t) through (t_i, v_i); constant before the first and after the
/// last point. Empty = not set.
struct PiecewiseLinear {
  std::vector<double> t;  ///< strictly increasing [s]
  std::vector<double> v;
  [[nodiscard]] bool empty() const noexcept { return t.empty(); }
  [[nodiscard]] double operator()(double time) const noexcept;
};

enum class InitialPressure {
  /// Mean gauge pressure `initial_pressure`, split between the two muscles so that the net
  /// muscle torque balances gravity at q0 (zero torque without gravity). Default.
  Balanced,
  /// Both muscles at `initial_pressure` (zero torque only where the pair is symmetric).
  Equal,
};

/// Every parameter of the rig. validate() (called by PamArmPlant) throws std::invalid_argument
/// naming the offending field.
struct PamRigConfig {
  TwoLinkParams arm{};   ///< the paper's arm (P1 = 1, P2 = 2 kg m², l = 1 m, no gravity)
  double payload = 0.0;  ///< extra point mass at the tip of link 2 [kg]: P2 += payload l², gravity follows
  std::vector<PamJointConfig> joints = std::vector<PamJointConfig>(2);
  double supply_pressure = 4.0e5;             ///< supply gauge pressure P_s [Pa] (paper: 4 bar)
  PiecewiseLinear supply_schedule;            ///< if set, P_s(t) gauge [Pa] overrides supply_pressure
  std::function<double(double)> supply_hook;  ///< if set, P_s(t) gauge [Pa] overrides both (must be noexcept-safe)
  double atmospheric_pressure = 101325.0;     ///< exhaust and gauge reference [Pa]
  double temperature = 293.0;                 ///< T of the air in the muscles and upstream [K]
  double polytropic_index = 1.2;              ///< n (1 isothermal … 1.4 adiabatic)
  double gas_constant = 287.0;                ///< R_gas of air [J/(kg K)]
  double reference_density = 1.185;           ///< ρ0 of ISO 6358 (ANR) [kg/m³]
  double reference_temperature = 293.15;      ///< T0 of ISO 6358 (ANR) [K]
  std::vector<double> q0{0.5, 0.5};           ///< initial joint angles [rad] (SPEC §2)
  std::vector<double> dq0{0.0, 0.0};          ///< initial joint velocities [rad/s]
  InitialPressure initial_mode = InitialPressure::Balanced;
  double initial_pressure = 2.0e5;        ///< initial (mean) muscle gauge pressure [Pa]
  std::vector<TorquePulse> disturbances;  ///< external torque pulses on the joints

  void validate() const;
  /// P_s(t), gauge [Pa].
  [[nodiscard]] double supply_at(double t) const noexcept;
};

namespace pam {

/// Constants derived from MuscleParams.
struct MuscleConstants {
  double l0 = 0, r0 = 0, area = 0;  ///< area = π r0² [m²]
  double a = 0, b = 0, k = 0;       ///< Tondu–Lopez
  double kv = 0;                    ///< k of the volume law (k or 1)
  double eps_max = 0;
  double dead_volume = 0;
  double force_scale = 1;
  double wall_stiffness = 0, wall_damping = 0;
};
[[nodiscard]] MuscleConstants muscle_constants(const MuscleParams& p);

/// Tondu–Lopez static force [N] at gauge pressure p_gauge [Pa] and contraction eps, with ε
/// clamped to [0, ε_max] and the result to ≥ 0 (no wall, no hysteresis).
[[nodiscard]] double tondu_lopez_force(const MuscleConstants& c, double p_gauge, double eps) noexcept;
/// Muscle volume V_m(ε) without dead volume [m³], ε clamped to [0, ε_max].
[[nodiscard]] double muscle_volume(const MuscleConstants& c, double eps) noexcept;
/// dV_m/dε [m³] (0 outside (0, ε_max)).
[[nodiscard]] double muscle_volume_slope(const MuscleConstants& c, double eps) noexcept;
/// Tension of the soft wall for ε < 0 (muscle stretched beyond l0) [N], Hunt–Crossley form.
[[nodiscard]] double wall_force(const MuscleConstants& c, double eps, double deps) noexcept;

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

/// Joint friction torque [N m] at velocity dq [rad/s].
[[nodiscard]] double joint_friction(const FrictionParams& f, double dq) noexcept;

/// Polytropic chamber: Ṗ = (n/V)(R T ṁ − P V̇) [Pa/s].
[[nodiscard]] inline double pressure_rate(double n, double R, double T, double P, double V, double Vdot,
                                          double mdot) noexcept {
  return n / V * (R * T * mdot - P * Vdot);
}

/// N smooth Maxwell-slip (elasto-slide) elements driven by a displacement x (here ε).
class MaxwellSlip {
 public:
  MaxwellSlip() = default;
  explicit MaxwellSlip(const HysteresisParams& p);
  [[nodiscard]] std::size_t size() const noexcept { return delta_.size(); }
  /// dz_i/dt for element deflections z (size()) at input rate dx.
  void rates(const double* z, double dx, double* dz) const noexcept;
  /// Σ k_i z_i [N] (at p_ref); bounded by ±width/2.
  [[nodiscard]] double force(const double* z) const noexcept;
  [[nodiscard]] const std::vector<double>& thresholds() const noexcept { return delta_; }
  [[nodiscard]] const std::vector<double>& stiffnesses() const noexcept { return k_; }
  [[nodiscard]] int sharpness() const noexcept { return p_; }  ///< p

 private:
  std::vector<double> delta_, k_;
  int p_ = 8;
};

/// The plant's prepared kernels (docs/pam-accuracy.md "Simulation speed"): the formulas of the
/// functions above with their configuration-only factors computed once. Every kernel performs
/// the plain function's floating-point operations in the same order, so its result is bit for
/// bit the plain function's (the public functions call the kernels with freshly computed factors).
namespace kernel {

/// ISO 6358 flow-function constants: b, 1 − b, r_lam, φ(r_lam), 1 − r_lam.
struct FlowShape {
  double b = 0, omb = 1, r_lam = 0, phi_lam = 1, omr = 1;
};
[[nodiscard]] FlowShape flow_shape(double b, double r_lam) noexcept;

inline double flow_sub(double x, const FlowShape& f) noexcept {
  const double s = (x - f.b) / f.omb;
  return std::sqrt(std::max(0.0, 1.0 - s * s));
}
inline double flow_function(double r, const FlowShape& f) noexcept {
  if (r <= f.b) return 1.0;
  if (r >= 1.0) return 0.0;
  if (r <= f.r_lam) return flow_sub(r, f);
  return f.phi_lam * (1.0 - r) / f.omr;  // laminar end: linear to 0 (finite slope at r = 1)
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

/// Metering-edge opening constants: dead band d, d + w, 2w, w/2, raw opening at ξ = 1.
struct Opening {
  double db = 0, db_bl = 0, two_bl = 0, half_bl = 0, full = 1;
};
[[nodiscard]] Opening opening(double dead_band, double blend) noexcept;
inline double opening_raw(double x, const Opening& o) noexcept {
  if (x <= o.db) return 0.0;
  if (x < o.db_bl) return (x - o.db) * (x - o.db) / o.two_bl;
  return x - o.db - o.half_bl;
}
inline double valve_opening(double xi, const Opening& o) noexcept { return opening_raw(std::min(xi, 1.0), o) / o.full; }

/// Muscle products: π r0² l0, 3 k_v, force_scale π r0².
struct MuscleFactors {
  double area_l0 = 0, three_kv = 0, scaled_area = 0;
};
[[nodiscard]] MuscleFactors muscle_factors(const MuscleConstants& c) noexcept;

inline double tondu_lopez_force(const MuscleConstants& c, const MuscleFactors& m, double p_gauge, double eps) noexcept {
  const double e = std::clamp(eps, 0.0, c.eps_max);
  const double s = 1.0 - c.k * e;
  return std::max(0.0, m.scaled_area * p_gauge * (c.a * s * s - c.b));
}
inline double muscle_volume(const MuscleConstants& c, const MuscleFactors& m, double eps) noexcept {
  const double e = std::clamp(eps, 0.0, c.eps_max);
  const double s = 1.0 - c.kv * e;
  return m.area_l0 * (1.0 + c.a * (1.0 - s * s * s) / m.three_kv - c.b * e);
}
inline double muscle_volume_slope(const MuscleConstants& c, const MuscleFactors& m, double eps) noexcept {
  if (eps <= 0.0 || eps >= c.eps_max) return 0.0;
  const double s = 1.0 - c.kv * eps;
  return m.area_l0 * (c.a * s * s - c.b);
}

}  // namespace kernel

}  // namespace pam

/// The rig as a plant: u = valve voltages (one per joint), input_name() "u".
class PamArmPlant final : public Plant {
 public:
  static constexpr std::size_t kMaxJoints = 8;

  /// Builds the paper's TwoLinkArm from cfg.arm (+ payload). Validates cfg.
  explicit PamArmPlant(PamRigConfig cfg);
  /// Uses `arm` (dof() == cfg.joints.size() ≤ kMaxJoints) instead; cfg.arm/payload unused.
  PamArmPlant(PamRigConfig cfg, std::unique_ptr<RigidArm> arm);

  [[nodiscard]] std::size_t dof() const noexcept override { return n_; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return size_; }
  [[nodiscard]] std::size_t input_size() const noexcept override { return n_; }
  [[nodiscard]] std::string input_name() const override { return "u"; }
  void initial_state(std::span<double> x) const override;
  void derivative(double t, std::span<const double> x, std::span<const double> u,
                  std::span<double> dx) const noexcept override;
  void joints(std::span<const double> x, Measurement& m) const noexcept override;
  [[nodiscard]] double input_min(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_min; }
  [[nodiscard]] double input_max(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_max; }
  [[nodiscard]] double neutral_input(std::size_t i) const noexcept override { return cfg_.joints[i].valve.u_centre; }
  [[nodiscard]] std::size_t pressure_count() const noexcept override { return 2 * n_; }
  /// out[2j] = P_ag of joint j, out[2j + 1] = P_an [Pa, absolute].
  void sense_pressures(std::span<const double> x, double* out) const noexcept override;

  struct Pair {
    double ag = 0.0, an = 0.0;
  };
  /// Absolute muscle pressures of joint j [Pa].
  [[nodiscard]] Pair pressures(std::span<const double> x, std::size_t j) const noexcept;
  /// Muscle tensions of joint j [N] (static force − hysteresis, ≥ 0, + wall).
  [[nodiscard]] Pair muscle_forces(std::span<const double> x, std::size_t j) const noexcept;
  /// Contractions ε of joint j [-] (unclamped).
  [[nodiscard]] Pair contractions(std::span<const double> x, std::size_t j) const noexcept;
  /// Muscle volumes incl. dead volume of joint j [m³].
  [[nodiscard]] Pair volumes(std::span<const double> x, std::size_t j) const noexcept;
  /// Net muscle torque R (F_ag − F_an) of joint j [N m].
  [[nodiscard]] double muscle_torque(std::span<const double> x, std::size_t j) const noexcept;

  /// State indices of joint j: P_ag at offset(j), P_an at +1, ξ at +2, z_ag at +3, z_an at +3+N_j.
  [[nodiscard]] std::size_t offset(std::size_t j) const noexcept { return jd_[j].offset; }
  [[nodiscard]] std::size_t hysteresis_elements(std::size_t j) const noexcept { return jd_[j].slip.size(); }

  /// Internal signals for logging, per joint j = 1..n: P_ag<j>, P_an<j> (absolute Pa), xi<j>,
  /// eps_ag<j>, eps_an<j>, F_ag<j>, F_an<j> [N], tau_m<j>, tau_f<j> [N m].
  [[nodiscard]] std::vector<std::string> internal_names() const override;
  /// Writes internal_names().size() values for state x. No allocation.
  void internals(std::span<const double> x, double* out) const noexcept override;

  [[nodiscard]] const PamRigConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const RigidArm& arm() const noexcept { return *arm_; }
  [[nodiscard]] const pam::MuscleConstants& muscle(std::size_t j) const noexcept { return jd_[j].mc; }

 private:
  struct JointData {
    pam::MuscleConstants mc;
    pam::MaxwellSlip slip;
    std::size_t offset = 0;
    double p0_ag = 0.0, p0_an = 0.0;  ///< initial absolute pressures
    double xi0 = 0.0;                 ///< initial ξ (flow: 0; pressure: the command matching p0_ag − p0_an)
    double p_range = 0.0;             ///< pressure regulators' full-scale setpoint, gauge [Pa]
    // derivative()'s configuration-only factors (pam::kernel), prepared in init().
    pam::kernel::MuscleFactors mf;
    pam::kernel::FlowShape flow;
    pam::kernel::Opening open;
    double spool_rate = 0.0;  ///< 2π · valve bandwidth [1/s]
    double sqrt_temp = 1.0;   ///< sqrt(T0/T) of the ISO 6358 mass flow C ρ0 sqrt(T0/T)
  };
  void init();
  [[nodiscard]] double force(const JointData& d, double p_abs, double eps, double deps, const double* z,
                             const HysteresisParams& h) const noexcept;

  PamRigConfig cfg_;
  std::unique_ptr<RigidArm> arm_;
  std::vector<JointData> jd_;
  std::size_t n_ = 0, size_ = 0;
  pam::GasConstants gas_;
};

}  // namespace pamctl
