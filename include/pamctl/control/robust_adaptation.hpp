#pragma once
/// @file robust_adaptation.hpp
/// The standard robust modifications of an adaptive law (Ioannou & Sun, Robust Adaptive
/// Control, ch. 8; Slotine & Li, Applied Nonlinear Control, §8.5), one part every adaptive
/// controller shares (EAFSMC, SOFSMC/ASOFSMC, fuzzy-CMAC), declared once under the key
/// `controller.adaptation`. With θ̇ = Γ s φ the nominal law of a consequent θ (φ its regressor):
///
///   dead zone     s is replaced in the law by s_Δ = s − δ sat(s/δ)  (the continuous dead zone
///                 of Slotine & Li): no learning while |s| ≤ δ, the law unchanged in its slope
///                 outside. δ per joint is set (`dead_zone: width`, `dead_zone_width`) or
///                 derived from the sensing noise (`dead_zone: noise`): δ_j = k σ_s,j with
///                 σ_s,j = √(σ_v² + λ_j² σ_q² + 2 λ_j c) the std the sensing chain puts on s_j
///                 (SensingNoise, measured by the loop before the run) and k = dead_zone_sigmas.
///   leakage       θ̇ = Γ s_Δ φ − ρ (θ − θ_0), a pull toward the nominal θ_0 (the initial
///                 consequents):
///                   sigma  ρ = σ                  [1/s]    (σ-modification, Ioannou & Kokotović)
///                   e      ρ = ν |s|              [ν: 1 per unit of s] (e-modification, Narendra
///                                                  & Annaswamy)
///                 discretised like the law (forward Euler at the control period Ts):
///                 θ ← θ_0 + max(0, 1 − Ts ρ) (θ − θ_0).
///
/// What each does to a Lyapunov argument V = ½ s² + θ̃ᵀθ̃/(2Γ) (θ̃ = θ* − θ) whose nominal
/// derivative is V̇ ≤ −k s² + s·(ε + n) (ε the approximation error, n the sensing noise):
/// the dead zone removes the adaptation term while |s| ≤ δ, so V̇ ≤ 0 outside the zone holds as
/// before and θ does not move inside it (noise inside the band cannot make θ drift); leakage adds
/// −ρ θ̃ᵀ(θ − θ_0) ≤ −ρ/2 |θ̃|² + ρ/2 |θ* − θ_0|², so V̇ < 0 outside a ball: θ is bounded
/// whatever the noise (uniform ultimate boundedness) at the price of a bias toward θ_0.
/// docs/paper.md ("Robust adaptation") states it for eq 36–40.

#include <Eigen/Core>

#include "pamctl/params.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

enum class DeadZoneMode { Off, Width, Noise };
enum class LeakageMode { Off, Sigma, E };

struct RobustAdaptationConfig {
  DeadZoneMode dead_zone = DeadZoneMode::Off;
  Eigen::VectorXd dead_zone_width = Eigen::Vector2d::Zero();  ///< δ_j in `width` mode [unit of s]
  double dead_zone_sigmas = 2.0;                              ///< k in `noise` mode: δ_j = k σ_s,j
  LeakageMode leakage = LeakageMode::Off;
  double leakage_rate = 0.0;  ///< σ [1/s] (sigma) or ν [1/unit of s] (e)
};

/// The section `adaptation` of a controller's parameters. `s_unit` names the unit of the
/// surface the law adapts on ("rad/s"; SOFSMC's normalised s_n: "").
void visit_params(ParamVisitor& v, RobustAdaptationConfig& c, const char* s_unit = "rad/s");

/// The modifications for one run: widths resolved at reset(), the per-step factors without
/// allocation (real-time safe after configure()).
class RobustAdaptation {
 public:
  RobustAdaptation() = default;
  /// Validates (throws ParamError at `adaptation.<key>`) and sizes for `joints` joints.
  RobustAdaptation(const RobustAdaptationConfig& c, Eigen::Index joints);
  /// Resolves δ_j: the set widths, or k σ_s,j from the sensing noise for the surface
  /// s_j = ė_j + λ_j e_j scaled by `s_scale_j` (1 for s itself; G_s for a normalised s_n).
  /// An empty `s_scale` means 1 for every joint.
  void resolve(const SensingNoise& noise, const Eigen::VectorXd& lambda, const Eigen::VectorXd& s_scale = {});
  /// s − δ_j sat(s/δ_j): s itself when δ_j = 0.
  [[nodiscard]] double dead_zone(Eigen::Index j, double s) const noexcept {
    const double d = width_[j];
    if (!(d > 0.0)) return s;
    return s > d ? s - d : (s < -d ? s + d : 0.0);
  }
  /// True when |s| ≤ δ_j (no learning).
  [[nodiscard]] bool inside(Eigen::Index j, double s) const noexcept {
    return width_[j] > 0.0 && std::abs(s) <= width_[j];
  }
  /// The leakage factor max(0, 1 − dt ρ) for this step (|s| for e-modification); 1 without leakage.
  [[nodiscard]] double leak_factor(double dt, double abs_s) const noexcept {
    double rho = 0.0;
    if (c_.leakage == LeakageMode::Sigma) rho = c_.leakage_rate;
    if (c_.leakage == LeakageMode::E) rho = c_.leakage_rate * abs_s;
    const double a = 1.0 - dt * rho;
    return a > 0.0 ? a : 0.0;
  }
  [[nodiscard]] bool leaks() const noexcept { return c_.leakage != LeakageMode::Off && c_.leakage_rate > 0.0; }
  [[nodiscard]] bool has_dead_zone() const noexcept { return c_.dead_zone != DeadZoneMode::Off; }
  /// δ_j per joint after resolve() [unit of s].
  [[nodiscard]] const Eigen::VectorXd& width() const noexcept { return width_; }
  [[nodiscard]] const RobustAdaptationConfig& config() const noexcept { return c_; }

 private:
  RobustAdaptationConfig c_;
  Eigen::VectorXd width_;
};

}  // namespace pamctl
