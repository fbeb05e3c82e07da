#pragma once
/// @file fcmac_smc.hpp
/// Hybrid fuzzy-CMAC + sliding mode controller, the Shi & Shen comparator of Table 2 (SPEC §6,
/// research/comparators-and-pam-models.md §2).
///
/// RECONSTRUCTION (Shi & Shen's text not available): the network sizes, the inputs, the
/// normalisation and both learning laws below are the standard "SMC + adaptive FCMAC" hybrid
/// of the literature, not verified against the paper. Every choice is a configuration field.
///
/// @system
///   inputs:  q, q̇ [rad, rad/s] (Measurement); q_d, q̇_d (ReferenceSample; q̈_d is not used)
///   output:  τ [N m]
///   state:   per joint j: the FCMAC memory w_j (n_l · n_e² cells), the filtered ṡ_j estimate,
///            the previous sample's s_j and the previous sample's basis (for the learning step)
///   law:     e = q − q_d, s = ė + λ e                                      (per joint)
///            ṡ_raw,k = (s_k − s_{k−1}) / dt,  dt = the control period (update's dt),
///            ṡ_k = ṡ_{k−1} + α (ṡ_raw,k − ṡ_{k−1}),  α = 1 − exp(−2π f_c dt)
///            (first-order low-pass, exact for a held input; ṡ = 0 at the first update)
///            x = (s_n, ṡ_n) = (sat(G_s s_j), sat(G_ds ṡ_j)) ∈ [−1, 1]²
///            FCMAC: layer ℓ = 0..n_l−1 has n_e fields per input with centres
///              c_ℓa = −1 + (a + ℓ/n_l) Δ,  Δ = 2/(n_e − 1),  a = 0..n_e−1
///            and cells (a, b) with basis b_k(x) = μ((x1 − c_ℓa)/v) μ((x2 − c_ℓb)/v), where
///              μ(z) = exp(−z²) − exp(−R²) for |z| < R, 0 otherwise   (R = support_widths)
///            u_FCMAC,j = Σ_k w_jk b_k(x) / Σ_k b_k(x)                      (normalised output)
///            u_SMC,j  = −K_s,j sat(s_j/Φ_j) − A_j s_j
///            τ_j      = u_FCMAC,j + u_SMC,j
///   learning (law, applied at update k with the sample k−1 values held over [t_{k−1}, t_k],
///            i.e. forward Euler at the period dt, the same zero-order hold as τ):
///            FeedbackError: w_jk += (η / n_l) · u_SMC,j · b̄_k(x)            (per sample)
///            Lyapunov:      w_jk += dt Γ (−s_j b̄_k(x) − σ w_jk)    (−σ w only with sigma_modification)
///            b̄ = b / Σ b; every weight is then clamped to [−w_max, w_max].
///   robust modifications (section `adaptation`, robust_adaptation.hpp; all off by default, the
///   laws above unchanged), on s in rad/s (δ_j = k σ_s,j with `dead_zone: noise`):
///            dead zone: no learning while |s_j| ≤ δ_j (s_j of sample k−1, the one the step is
///              for); outside, s_j is replaced by s_Δ = s_j − δ_j sat(s_j/δ_j) in the law:
///              Lyapunov:      w_jk += dt Γ (−s_Δ b̄_k(x))
///              FeedbackError: the teacher is u_SMC evaluated at s_Δ,
///                             −K_s,j sat(s_Δ/Φ_j) − A_j s_Δ (the command keeps u_SMC(s)),
///                             so the learning rate goes continuously to 0 at the zone's edge
///                             instead of jumping there
///            leakage (both laws): every learning step, after the σ-modification and before the
///              increment, w_j ← w0 + max(0, 1 − dt ρ) (w_j − w0) on every cell of joint j,
///              ρ = leakage_rate (`sigma`) or leakage_rate · |s_j| (`e`, s_j of sample k−1);
///              also while the dead zone stops the increment.
/// @endsystem
///
/// Choices made here (documented because the source does not fix them):
/// * Normalised output Σ w b / Σ b rather than Σ w b: the output is a convex combination of
///   the weights, so |u_FCMAC| ≤ w_max whatever the input, and its scale does not depend on
///   how many cells fire (which varies with the layer shifts near the edges of [−1, 1]).
/// * Compact support: μ is the Gaussian lowered by its value at R widths and cut there, so only
///   the fields within ±R widths of the input are evaluated (R = 3 by default: the lowering is
///   exp(−9) ≈ 1.2e-4) and the output stays continuous (μ is 0 at the cut-off, no jump; the
///   tests bound the output's Lipschitz constant and probe every cut-off point). A large R
///   gives the plain Gaussian over every field. All layers' centres of one input lie on one
///   grid of step Δ/n_l, so the memberships come from a ratio recurrence along that grid: two
///   exponentials per input and joint instead of one per field.
/// * The SMC part has no model-based equivalent-control term (u_SMC is the switching term only):
///   the FCMAC is what supplies the equivalent control.
/// * Sign: e = q − q_d, so s > 0 needs negative torque. In V = ½ Σ M s² + Σ w̃ᵀw̃/(2Γ) the FCMAC
///   enters V̇ as s w̃ᵀb̄, hence ẇ = −Γ s b̄ (SPEC §6 prints +Γ s b for the opposite sign of e):
///   with s > 0 the learned output decreases. Feedback-error learning moves w along
///   u_SMC = −K_s sat(s/Φ), which has the same sign as −s.
/// * Learning and the ṡ filter step are skipped when update's dt ≤ 0 (no period: the contract
///   asks for dt > 0, so only a misbehaving caller gets there);
///   the σ-modification factor 1 − dt Γ σ is floored at 0 (it only matters for dt Γ σ > 1).
/// * The Lyapunov law's σ-modification (`sigma`, `sigma_modification`) is the published law's
///   own leakage: toward 0 at the rate Γσ, Lyapunov law only, kept as it is. `adaptation.leakage`
///   is the shared one (robust_adaptation.hpp): toward the initial weight w0, at the rate
///   σ [1/s] (or ν |s|), for both laws. With both on and w0 = 0 they pull toward the same point
///   and the per-step factors multiply, (1 − dt Γσ)(1 − dt ρ); with w0 ≠ 0 the weights settle
///   between 0 and w0.

#include <cstdint>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/control/robust_adaptation.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class FcmacLaw : std::uint8_t {
  FeedbackError,  ///< w += η/n_l · u_SMC · b̄ (the SMC term is the teacher)
  Lyapunov,       ///< ẇ = Γ (−s b̄ − σ w)
};

/// Defaults suit the paper's 2-DOF arm (P1 = 1, P2 = 2 kg m², filtered ±1 rad steps, torques
/// up to ~50 N m, Ts = 1 ms):
/// * λ = 2 and K_s = (45, 21) N m are the SMC preset's (SmcConfig), so the comparison with the
///   paper's SMC differs only in the FCMAC part (this u_SMC has no model-based term).
/// * G_s = 1, G_ds = 0.1: on the paper-steps run |s| ≤ 1 rad/s (its maximum is the initial
///   s = λ e(0) = 1) and G_ds |ṡ| reaches 1 in < 0.3 % of the samples (short spikes at the
///   steps), so both inputs use [−1, 1] and rarely saturate.
/// * Φ = 0.1 rad/s: the boundary-layer gain K_s/Φ = 450 N m s/rad keeps |e| after the initial
///   transient at ~1e-2 rad without the FCMAC; Φ = 0.2 doubles that error.
/// * n_l = 4, n_e = 7, v = Δ: 196 cells per joint (the research note's 200–500 range, low end).
/// * η = 0.5: Σ b̄² ≈ 0.04 inside [−1, 1]² with these fields, so one sample moves the output at
///   the current input by η/n_l · Σ b̄² ≈ 0.5 % of u_SMC, a 0.2 s time constant at 1 kHz
///   (η = 0.1 is too slow to matter within a 5 s hold, η = 2 doubles the torque variation).
/// * Γ = 2e4 N m/rad gives the Lyapunov law a comparable rate (the 1–20 of the research note is
///   for unnormalised bases and valve volts); σ = 2.5e-5 makes the leak Γ σ = 0.5 /s, so memory
///   that no longer matches fades within one 5 s hold.
/// * w_max = 20 N m: the FCMAC is to supply the smooth part of the equivalent torque; the
///   reference's inverse-dynamics torque is below 5 / 2.5 N m (joint 1 / 2) 90 % of the time
///   and peaks at 41 / 20 N m in the step transients, which K_s covers. The command stays
///   within K_s + w_max (65 / 41 N m).
struct FcmacSmcConfig {
  Eigen::VectorXd lambda = Eigen::Vector2d(2.0, 2.0);  ///< λ [1/s]
  Eigen::VectorXd G_s = Eigen::Vector2d(1.0, 1.0);     ///< s normalisation [s/rad]: s_n = sat(G_s s)
  Eigen::VectorXd G_ds = Eigen::Vector2d(0.1, 0.1);  ///< ṡ normalisation [s²/rad]: ṡ_n = sat(G_ds ṡ); 0 ignores ṡ
  double ds_cutoff_hz = 20.0;                        ///< low-pass cut-off of the ṡ estimate f_c [Hz]
  int n_layers = 4;                                  ///< n_l
  int n_fields = 7;                                  ///< n_e fields per input per layer
  double width = 0.0;                                ///< Gaussian width v; 0 = the grid spacing 2/(n_e − 1)
  double support_widths = 3.0;                       ///< R: fields beyond R widths are not evaluated
  Eigen::VectorXd K_s = Eigen::Vector2d(45.0, 21.0);  ///< switching gain [N m]
  Eigen::VectorXd phi = Eigen::Vector2d(0.1, 0.1);    ///< boundary layer Φ [rad/s]
  Eigen::VectorXd A = Eigen::Vector2d(0.0, 0.0);      ///< optional linear term [N m s/rad]
  bool learning = true;                               ///< false: the memory stays at its initial weights
  FcmacLaw law = FcmacLaw::FeedbackError;
  double eta = 0.5;                   ///< η, feedback-error learning rate (per sample)
  double gamma = 2.0e4;               ///< Γ, Lyapunov adaptation gain [N m/rad]
  double sigma = 2.5e-5;              ///< σ of the σ-modification [rad/s]
  bool sigma_modification = true;     ///< Lyapunov law: include −σ w
  double w_max = 20.0;                ///< weights are clamped to [−w_max, w_max] [N m]
  double w0 = 0.0;                    ///< initial weight of every cell [N m]
  RobustAdaptationConfig adaptation;  ///< dead zone and leakage on s [rad/s] (off by default)
};

void visit_params(ParamVisitor& v, FcmacSmcConfig& c);  ///< params.hpp
/// The defaults on a plant type ("two-link", "serial", "pam-rig"), with where they come from.
[[nodiscard]] FcmacSmcConfig fcmac_smc_defaults(std::string_view plant);

class FcmacSmc final : public Controller, public ControllerIntrospection {
 public:
  /// Validates and preallocates; throws std::invalid_argument naming the offending field.
  explicit FcmacSmc(const FcmacSmcConfig& c);
  [[nodiscard]] std::string_view name() const noexcept override { return "fcmac-smc"; }
  /// Clears the memory to the initial weights and the ṡ estimator; the next update is the first.
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  /// Per joint: u_fcmac, u_smc, ds (filtered ṡ), sn, dsn (FCMAC inputs), wabs (max |w|).
  void internals(double* out) const noexcept override;
  /// The study hooks are this law's own (introspection.hpp).
  [[nodiscard]] const ControllerIntrospection* introspection() const noexcept override { return this; }
  /// Memory cells per joint, n_l · n_e² (the contract's per-joint count, as Table 2 counts
  /// rules); rules_total() = n_l · n_e² · m.
  [[nodiscard]] std::size_t rule_count() const noexcept override { return cells_; }
  [[nodiscard]] std::size_t rules_total() const noexcept override { return rule_count() * dof(); }
  [[nodiscard]] std::string_view adapts() const noexcept override;
  [[nodiscard]] std::size_t cells_per_joint() const noexcept { return cells_; }

  [[nodiscard]] const FcmacSmcConfig& config() const noexcept { return c_; }
  /// The memory: column j holds joint j's cells, cell index (ℓ n_e + a) n_e + b.
  [[nodiscard]] const Eigen::MatrixXd& weights() const noexcept { return w_; }
  /// Replaces the memory (for tests and warm starts); throws std::invalid_argument on a wrong
  /// shape, a non-finite weight or |w| > w_max.
  void set_weights(const Eigen::MatrixXd& w);
  /// Number of weight clamps to ±w_max since reset.
  [[nodiscard]] std::size_t clamp_events() const noexcept { return clamps_; }
  /// u_FCMAC of joint j at the normalised input (s_n, ṡ_n) (inputs are saturated to [−1, 1]).
  /// Allocates scratch: not for the real-time path.
  [[nodiscard]] double evaluate(std::size_t joint, double sn, double dsn) const;
  /// Grid spacing Δ and Gaussian width v in use.
  [[nodiscard]] double spacing() const noexcept { return spacing_; }
  [[nodiscard]] double field_width() const noexcept { return width_; }
  /// The dead zone and leakage in use; widths [rad/s] resolved at reset().
  [[nodiscard]] const RobustAdaptation& robust_adaptation() const noexcept { return robust_; }

 private:
  /// Memberships of one input: all layers' centres lie on the fine grid c_i = −1 + i Δ/n_l
  /// (i = a n_l + ℓ: field a of layer ℓ); the fields within R widths of x, fine indices
  /// [lo, hi], are evaluated and written layer-major to mu[ℓ n_e + a].
  void memberships(double x, double* mu, int& lo, int& hi) const noexcept;
  /// Fills the memberships of (x1, x2) and the per-layer field ranges rng[4ℓ..4ℓ+3] =
  /// (a_lo, a_hi, b_lo, b_hi); returns Σ_k b_k.
  double basis(double x1, double x2, double* mu1, double* mu2, int* rng) const noexcept;
  /// Σ_k w_k b_k over the active cells (unnormalised).
  double weighted_sum(const double* w, const double* mu1, const double* mu2, const int* rng) const noexcept;
  /// Adds scale · b_k to the active cells of joint j's memory and clamps them.
  void add_to_active(Eigen::Index j, double scale) noexcept;

  FcmacSmcConfig c_;
  RobustAdaptation robust_;
  int nl_ = 0, ne_ = 0;
  std::size_t cells_ = 0;
  int fine_ = 0;  ///< n_l · n_e centres per input on the fine grid
  double spacing_ = 0, width_ = 0, floor_ = 0, r2_ = 0;
  double d_ = 0, p_ = 0, q_ = 0;  ///< fine step in widths d = Δ/(n_l v), exp(−d²), exp(−2d²)
  Eigen::MatrixXd w_;             ///< cells × m
  Eigen::MatrixXd mu1_, mu2_;     ///< (n_l n_e) × m: memberships of the last evaluation, layer-major
  std::vector<int> ranges_;       ///< 4 n_l per joint: active field ranges of the last evaluation
  Eigen::VectorXd bsum_;          ///< Σ b of the last evaluation per joint
  Eigen::VectorXd e_, de_;        ///< workspace
  Eigen::VectorXd s_prev_, ds_;   ///< previous sample's s, filtered ṡ
  Eigen::VectorXd sn_, dsn_;      ///< FCMAC inputs
  Eigen::VectorXd u_fcmac_, u_smc_;
  Eigen::VectorXd tau_;
  bool started_ = false;  ///< false until the first update after reset(): ṡ = 0, no learning
  std::size_t clamps_ = 0;
};

}  // namespace pamctl
