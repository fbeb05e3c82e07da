#pragma once
/// @file muscle.hpp
/// One pneumatic artificial muscle (docs/pam-model.md): its parameters, the Tondu–Lopez static
/// force, the chamber volume law, the soft wall beyond the nominal length and the force
/// hysteresis (smooth Maxwell-slip elements), with the prepared kernels PamArmPlant's
/// derivative() calls (model/pam/plant.hpp).
///   F_TL(P, ε) = π r0² P_g [a (1 − k ε)² − b],  a = 3/tan²α0, b = 1/sin²α0   (Tondu–Lopez)
///   F = max(0, F_TL(P_g, clamp(ε, 0, ε_max)) − (P_g/p_ref) F_h(z)) + F_wall(ε, ε̇)
///   V = V_m(clamp(ε, 0, ε_max)) + V_dead,  V_m = π r0² l0 [1 + a (1 − (1 − k_v ε)³)/(3 k_v) − b ε]
///   ż_i = ε̇ (1 − H(ε̇ z_i) |z_i/Δ_i|^p)                          (smooth Maxwell-slip elements)

#include <algorithm>
#include <cstddef>
#include <vector>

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
  [[nodiscard]] const std::vector<double>& inverse_thresholds() const noexcept { return inv_delta_; }  ///< 1/Δ_i
  [[nodiscard]] double inverse_p_ref() const noexcept { return inv_p_ref_; }  ///< 1/p_ref [1/Pa]
  [[nodiscard]] const std::vector<double>& stiffnesses() const noexcept { return k_; }
  [[nodiscard]] int sharpness() const noexcept { return p_; }  ///< p

 private:
  std::vector<double> delta_, k_, inv_delta_;
  double inv_p_ref_ = 0.0;
  int p_ = 8;
};

/// The plant's prepared kernels (docs/pam-accuracy.md "Simulation speed"): the formulas of the
/// functions above with their configuration-only factors computed once, a division by such a
/// factor as a multiplication by its reciprocal (issue 35). The public functions call the
/// kernels with freshly computed factors: one arithmetic for both.
namespace kernel {

/// Muscle products: π r0² l0, 3 k_v, force_scale π r0², a / (3 k_v).
struct MuscleFactors {
  double area_l0 = 0, three_kv = 0, scaled_area = 0, a_three_kv = 0;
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
  return m.area_l0 * (1.0 + m.a_three_kv * (1.0 - s * s * s) - c.b * e);
}
inline double muscle_volume_slope(const MuscleConstants& c, const MuscleFactors& m, double eps) noexcept {
  if (eps <= 0.0 || eps >= c.eps_max) return 0.0;
  const double s = 1.0 - c.kv * eps;
  return m.area_l0 * (c.a * s * s - c.b);
}

}  // namespace kernel

}  // namespace pam

}  // namespace pamctl
