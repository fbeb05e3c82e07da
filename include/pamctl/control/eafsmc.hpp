#pragma once
/// @file eafsmc.hpp
/// Enhanced adaptive fuzzy sliding mode controller, the paper's controller (eq 22–31, 46;
/// SPEC §5), with errata E3/E4 corrected and gap G1 closed by a projection.
///
/// @system
///   inputs:  q, q̇ [rad, rad/s]; q_d, q̇_d, q̈_d
///   output:  τ [N m]
///   state:   θ_f (m × R), θ_b (m·m × R), θ_h (m × k): the adaptive singleton consequents,
///            R = k^m rules of the grid over (s_1..s_m), k rules per single-input system
///   law:     e = q − q_d, s = ė + λ e                                      (eq 23)
///            F̂_j(s) = θ_fjᵀ ξ(s),  b̂_jk(s) = θ_bjkᵀ ξ(s),  ĥ_j(s_j) = θ_hjᵀ ξ_j(s_j)   (eq 27–30)
///            τ = B̂(s)⁻¹ (q̈_d − F̂(s) − λ ė − Ĥ(s)) − K_r sat(s/Φ_r)        (eq 26; K_r = 0 in the paper)
///   adaptation (corrected, E3/E4), integrated by forward Euler at the control period Ts with
///   the rates sampled at t_k and held over the period (the same zero-order hold as τ):
///            θ_fj  += Ts χ_fj  s_j ξ(s)
///            θ_bjk += Ts χ_bjk s_j τ_k ξ(s)
///            θ_hj  += Ts χ_hj  s_j ξ_j(s_j)
///   robust modifications (optional, off in the paper; robust_adaptation.hpp): s_j in the three
///            laws replaced by the dead-zoned s_Δj = s_j − δ_j sat(s_j/δ_j); leakage
///            θ ← θ_0 + max(0, 1 − Ts ρ)(θ − θ_0) before the step (ρ = σ, or ν|s_j|; the B block
///            with the joints' smallest factor). Premise input gain: ξ is evaluated at g ∘ s.
///   projection (G1): every rule's m×m matrix B_l (its consequents of b̂_jk) is kept in
///            P = { B : σ_min I ⪯ sym(B) ⪯ σ_max I,  ‖skew(B)‖_F ≤ κ }
///   by the exact Euclidean projection onto P (eigenvalue clipping of the symmetric part,
///   radial clipping of the skew part). P is convex and ξ(s) is a convex weight vector, so
///   B̂(s) = Σ_l ξ_l B_l ∈ P for every s: xᵀB̂x ≥ σ_min |x|², hence B̂(s) is invertible with
///   ‖B̂(s)⁻¹‖₂ ≤ 1/σ_min. The true B = M⁻¹ is symmetric positive definite, so θ_b* ∈ P for
///   suitable bounds and the projection does not break eq 39 (standard projection argument).
///   Membership test without work (implementation): every rule keeps a lower bound μ_l on its
///   distance to the boundary of P, d(B) = min(λ_min(sym B) − σ_min, σ_max − λ_max(sym B),
///   κ − ‖skew B‖_F): B + Δ ∈ P whenever ‖Δ‖_F ≤ d(B) (Weyl: |Δλ_i(sym)| ≤ ‖sym Δ‖₂ ≤ ‖Δ‖_F;
///   ‖skew Δ‖_F ≤ ‖Δ‖_F). An update moves rule l by ξ_l·G_b (G_b the m×m block of the gains), so
///   μ_l −= ξ_l ‖G_b‖_F (plus a rounding allowance); only a rule whose bound runs out is tested
///   exactly (and projected if outside), which also recomputes μ_l. Same decisions as testing
///   every rule every step, except within rounding of the boundary, where both test exactly.
/// @endsystem
///
/// `paper-literal` keeps the printed law: θ̇ = −χ s ξ (eq 31), no τ_k in the b law, no
/// projection. It diverges; the simulator detects and reports it.

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <filesystem>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/control/robust_adaptation.hpp"
#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "pamctl/fuzzy/sparse.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

namespace detail::eafsmc {
struct Kernels;
struct RuleSettle;
struct ProjectHook;
}  // namespace detail::eafsmc

struct EafsmcConfig {
  std::string parameter_set = "tuned";  ///< tuned | paper-corrected | paper-literal (labels the preset)
  Eigen::VectorXd lambda = Eigen::Vector2d(2.0, 2.0);
  fuzzy::InputPartition mf_grid = fuzzy::paper_eq46_partition();    ///< MFs of each s_i in ξ(s)
  fuzzy::InputPartition mf_single = fuzzy::paper_eq46_partition();  ///< MFs of s_j in ξ_j(s_j)
  // Defaults = the "tuned" preset (docs/paper.md); the paper prints χ_f = χ_b = 4.5e3.
  Eigen::VectorXd chi_f = Eigen::Vector2d(2.0e4, 2.0e4);                      ///< χ_fj
  Eigen::MatrixXd chi_b = Eigen::Matrix2d::Constant(5.0);                     ///< χ_bjk
  Eigen::VectorXd chi_h = Eigen::Vector2d(0.02, 0.02);                        ///< χ_hj
  Eigen::MatrixXd B0 = (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 2.0).finished();  ///< every rule's initial B_l
  double theta_f0 = 0.0, theta_h0 = 0.0;                                      ///< initial consequents of F̂ and Ĥ
  bool printed_sign = false;                                   ///< E3: true = θ̇ = −χ s ξ as printed (diverges)
  bool tau_in_b_law = true;                                    ///< E4: false = printed law without τ_k
  bool projection = true;                                      ///< G1
  double sigma_min = 0.05, sigma_max = 50.0, skew_max = 50.0;  ///< projection set P
  /// Box projection of the F̂ and Ĥ consequents: after every adaptation step each θ_f entry
  /// is clamped to [−theta_f_max, theta_f_max] and each θ_h entry to ±theta_h_max (0 = off,
  /// the paper). Keeps θ bounded under noise (parameter drift; `pamctl soak`) as long as the
  /// ideal consequents lie inside the box.
  double theta_f_max = 0.0, theta_h_max = 0.0;
  Eigen::VectorXd robust_K = Eigen::Vector2d::Zero();  ///< optional K_r (extension, 0 = paper)
  Eigen::VectorXd robust_phi = Eigen::Vector2d(0.1, 0.1);
  /// Surface of ±|s| outside which the Lyapunov monitor counts V̇_j > 0 as a violation [rad/s].
  double lyapunov_s_bound = 0.01;
  /// Input gain g_j of the premise: the membership functions (eq 46 spans [−1, 1]) see g_j s_j,
  /// so the same partition covers a plant whose |s| is ~1/g_j of the paper arm's (1 = the paper).
  Eigen::VectorXd premise_gain = Eigen::Vector2d::Ones();
  /// Dead zone and leakage of the adaptation (robust_adaptation.hpp; off = the paper). Leakage
  /// pulls θ_f toward theta_f0, every B_l toward B0 (one factor for the whole B block, so B_l
  /// moves along the segment to B0 and stays in the projection set P) and θ_h toward theta_h0.
  /// Not with sparse_threshold > 0 (it would touch every rule every step).
  RobustAdaptationConfig adaptation;
  /// Log V_j of eq 38 (ctrl.V*) every sample: a pass over every consequent, which dominates a
  /// logged run at 6 joints (4.9 M consequents). false drops the columns and the check.
  bool log_lyapunov = true;
  /// > 0: sparse evaluation of the grid (fuzzy/sparse.hpp): per input only the MFs whose
  /// normalised membership is ≥ this threshold; only those rules are evaluated, adapted and
  /// projected. ‖ξ_sparse − ξ‖₁ = 2D with D < threshold · Σ_i (k_i − 1). 0 = dense (the paper).
  double sparse_threshold = 0.0;
  /// > 0 (with sparse_threshold > 0): also drop rules whose product firing is below this
  /// (fuzzy::eval_sparse_pruned; the dropped mass D is exact but has no a-priori bound).
  double sparse_rule_threshold = 0.0;
  /// Warm start (`controller.warm_start: DIR`, docs/interop.md): initial consequents read from the
  /// FLL/FIS files of an earlier run (fuzzy/import.hpp: read_consequents) instead of theta_f0, B0
  /// and theta_h0: warm_grid is R × (m + m²) in the layout of EafsmcState::grid, warm_h k × m.
  /// Empty = cold. Leakage still pulls toward theta_f0, B0, theta_h0. warm_start is the folder
  /// as given (for the effective configuration).
  std::string warm_start;
  Eigen::MatrixXd warm_grid, warm_h;
};

/// Reads `dir`'s F_j, B_jk and H_j files (.fll, else .fis; `dir` or `dir/fuzzy`, a run's folder)
/// into c.warm_grid and c.warm_h for c's partitions and premise gains. Throws InputError naming
/// the file and what does not fit.
void eafsmc_warm_start(EafsmcConfig& c, const std::filesystem::path& dir);

/// Every parameter, declared once (params.hpp). A given `parameter_set` first replaces the
/// values with that preset (eafsmc_preset), then the other keys apply.
void visit_params(ParamVisitor& v, EafsmcConfig& c);
/// EAFSMC parameter presets (SPEC §5): "paper-literal" (printed signs and gains, no τ_k, no
/// projection: diverges), "paper-corrected" (printed gains, corrected laws, projection),
/// "tuned" (the project default). Throws InputError for unknown names.
[[nodiscard]] EafsmcConfig eafsmc_preset(const std::string& name);
/// The defaults on a plant type: the tuned preset, or on "pam-rig" the rig's own set "rig".
[[nodiscard]] EafsmcConfig eafsmc_defaults(std::string_view plant);

/// Θ storage: row-major, so that a rule's m + m² consequents are contiguous (one or a few cache
/// lines per rule instead of m + m² strided ones; this is what makes the sparse m = 6 step cheap).
using ThetaMatrix = fuzzy::RowMatrixXd;

/// The adaptive state θ (explicit, resettable, serialisable). Column j of `grid` is θ_fj for
/// j < m and θ_bjk for column m + j·m + k: every grid-rule consequent of F̂ and B̂ in one R × (m + m²)
/// matrix, so the estimates are one product Θᵀ ξ and the adaptation one rank-1 update.
struct EafsmcState {
  ThetaMatrix grid;         ///< R × (m + m²): [θ_f1 .. θ_fm | θ_b11 θ_b12 .. θ_bmm], row l = rule l
  Eigen::MatrixXd theta_h;  ///< k × m: column j is θ_hj
  [[nodiscard]] auto theta_f(Eigen::Index j) const { return grid.col(j); }
  [[nodiscard]] auto theta_b(Eigen::Index j, Eigen::Index k, Eigen::Index m) const { return grid.col(m + j * m + k); }
};

class Eafsmc final : public Controller, public ControllerIntrospection {
 public:
  explicit Eafsmc(const EafsmcConfig& c);  ///< validates and allocates; throws std::invalid_argument
  [[nodiscard]] std::string_view name() const noexcept override { return "eafsmc"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  /// The study hooks are this law's own (introspection.hpp).
  [[nodiscard]] const ControllerIntrospection* introspection() const noexcept override { return this; }
  /// Rules per joint, counted from the fuzzy systems: F̂_j + b̂_j1..b̂_jm (grid) + ĥ_j (single).
  [[nodiscard]] std::size_t rule_count() const noexcept override;
  [[nodiscard]] std::size_t rules_total() const noexcept override { return rule_count() * dof(); }
  [[nodiscard]] std::string_view adapts() const noexcept override {
    return "consequents of F, B, H (the paper gives no premise law: docs/paper.md, gap G2)";
  }
  // Study hooks (introspection.hpp; src/control/eafsmc/hooks.cpp).
  [[nodiscard]] std::string rule_breakdown() const override;
  [[nodiscard]] StateSummary adapted_state_summary() const override;
  /// A fresh EAFSMC of this configuration with θ* = this θ for the monitor of eq 38 (null when
  /// log_lyapunov is off).
  [[nodiscard]] LyapunovRerun lyapunov_rerun() const override;
  [[nodiscard]] bool ended_at_lyapunov_reference() const noexcept override;
  /// Figure 8: the MFs of the grid systems F̂, B̂ (eq 46) and of the single-input systems ĥ_j.
  [[nodiscard]] std::vector<MembershipFigure> membership_figures() const override;
  /// F̂_j, b̂_jk (over s_1..s_m) and ĥ_j (over s_j) as they stand (hooks.cpp).
  [[nodiscard]] std::vector<fuzzy::FuzzySystem> fuzzy_systems() const override;
  /// F̂_j(s) and b̂_jk(s) (eq 27–29) over (s1, s2): F1, F2, B11, B12, B21, B22 (2 joints only).
  [[nodiscard]] std::vector<std::string> adapted_surface_names() const override;
  void adapted_surface(const Eigen::VectorXd& s, double* out) const override;

  [[nodiscard]] std::size_t grid_rules() const noexcept { return grid_.rule_count(); }
  [[nodiscard]] std::size_t single_rules() const noexcept { return single_.rule_count(); }

  [[nodiscard]] const EafsmcState& state() const noexcept { return st_; }
  [[nodiscard]] const EafsmcConfig& config() const noexcept { return c_; }
  /// Reference consequents θ* for the Lyapunov monitor (eq 38); default: θ(0).
  void set_lyapunov_reference(const EafsmcState& theta_star);

  /// Evaluates the adapted estimates at an arbitrary surface value (for plots and tests).
  void evaluate(const Eigen::VectorXd& s, Eigen::VectorXd& F, Eigen::MatrixXd& B, Eigen::VectorXd& H) const;
  /// Smallest eigenvalue of sym(B_l) over all rules (≥ sigma_min with the projection on).
  [[nodiscard]] double min_rule_sym_eigenvalue() const;
  /// Number of projections applied since reset.
  [[nodiscard]] std::size_t projections() const noexcept { return projections_; }
  /// True when update() takes the fixed-size 2-joint dense path (m = 2, sparse_threshold = 0).
  [[nodiscard]] bool fixed_two_path() const noexcept { return fixed_two_; }
  /// For tests and benchmarks: false forces the general m-joint path (dynamic sizes) even where
  /// the fixed-size 2-joint path applies; true restores the default choice. Real-time safe.
  void allow_fixed_two_path(bool allow) noexcept { fixed_two_ = allow && lambda_.size() == 2 && !sparse_; }
  /// Register width of the passes over Θ, detected at construction: 2 = 512-bit AVX-512F (the
  /// dense 2-joint pass and the sparse pass for m ≤ 6), 1 = 256-bit AVX2 (the dense 2-joint pass),
  /// 0 = scalar/128-bit; levels 1 and 2 need FMA. One summation order, and for the dense grid's
  /// update and estimate the same multiply-add (fused when fma_enabled()) at every width and on
  /// the general path, so every level gives bitwise the same result on a given CPU (tests:
  /// Eafsmc.SimdKernelsAreBitwiseEqual, SparseSimdPassIsBitwiseTheScalarPass).
  [[nodiscard]] int simd_level() const noexcept;
  /// Name of the kernel table in use (src/control/eafsmc/kernels.hpp): "scalar", "scalar-fma",
  /// "avx2" or "avx512".
  [[nodiscard]] std::string_view kernel_name() const noexcept;
  /// For tests and benchmarks: use at most this level (never more than the CPU has; 0 while FMA
  /// is off).
  void limit_simd(int level) noexcept;
  /// True when the dense grid's θ_l += ξ_l g and Θᵀξ use fused multiply-add (one rounding per
  /// term): the default on CPUs with FMA3.
  [[nodiscard]] bool fma_enabled() const noexcept;
  /// For tests: false switches to separate multiply and add (the arithmetic of CPUs without
  /// FMA), which also limits the SIMD level to 0; true restores FMA where the CPU has it.
  void use_fma(bool on) noexcept;

 private:
  // ---- construction, in steps (src/control/eafsmc/construct.cpp) ----------------------------
  void check_config();                                          ///< the values alone, before allocating
  void allocate_state(Eigen::Index R, Eigen::Index k);          ///< θ, margins, rates, estimates
  void check_warm_start(Eigen::Index R, Eigen::Index k) const;  ///< the warm start's shape and box
  void allocate_workspace(Eigen::Index R, Eigen::Index k);      ///< the update's vectors, kernels, sparse bases
  void name_internals();

  // ---- the law (src/control/eafsmc/eafsmc.cpp) ------------------------------------------------
  /// update(), general path, step 1: the adaptation rates (gain_) and θ_h; false when non-finite.
  bool adapt_rates(double dt) noexcept;
  /// Step 2: the fuzzy bases at t_k from s_; false when no rule fires (the pending sparse update
  /// then applied alone).
  bool evaluate_bases(bool sparse_pending) noexcept;
  /// Step 3: the estimates F̂, B̂, Ĥ and the law τ (eq 26) into u.
  ControlStatus estimate_and_control(bool sparse_pending, const ReferenceSample& r, VecRef u) noexcept;
  ControlStatus update_two(double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept;
  /// update_two(), step 1: the rates and θ_h for m = 2; false when non-finite.
  bool adapt_two(double dt) noexcept;
  /// update_two(), the law (eq 26) from the estimates est (F̂, vec B̂) and Ĥ = Hv.
  ControlStatus control_two(const ReferenceSample& r, double de1, double de2, double s1, double s2, const double* est,
                            const double* Hv, VecRef u) noexcept;
  void reset_state();
  void dense_adapt() noexcept;  ///< the dense grid update with ξ(t_{k−1}), projection and box
  void sparse_adapt(const fuzzy::SparseBasis& prev) noexcept;
  void sparse_adapt_and_estimate(const fuzzy::SparseBasis& prev, bool adapt, const fuzzy::SparseBasis& next) noexcept;
  /// What the kernels need to settle a rule after its update (margins, projection hook, box).
  [[nodiscard]] detail::eafsmc::RuleSettle rule_settle() noexcept;
  [[nodiscard]] detail::eafsmc::ProjectHook project_hook() noexcept;

  // ---- the projection G1 (projection.cpp) -----------------------------------------------------
  void project_rule(Eigen::Index l) noexcept;
  void clamp_box() noexcept;
  /// d(B_l) minus the rounding allowance (≤ 0: test exactly at the next update that moves it).
  [[nodiscard]] double rule_margin(Eigen::Index l) noexcept;
  void prepare_margin_step() noexcept;  ///< ‖G_b‖_F of the current gains into margin_step_

  // ---- the Lyapunov monitor, eq 38 (lyapunov.cpp) ---------------------------------------------
  void lyapunov_all(double* out) const noexcept;

  // ---- small dense linear algebra on the preallocated workspace (linalg.cpp) ------------------
  bool positive_definite_shift(const Eigen::MatrixXd& S, double shift, double sign) noexcept;
  void symmetric_eigen(Eigen::MatrixXd& A, Eigen::VectorXd& w, Eigen::MatrixXd& V) noexcept;
  double solve_in_place(const Eigen::MatrixXd& B, const Eigen::VectorXd& rhs, Eigen::VectorXd& x) noexcept;

  EafsmcConfig c_;
  fuzzy::GridBasis grid_, single_;
  mutable fuzzy::GridWorkspace ws_grid_, ws_single_;
  EafsmcState st_, ref_;
  /// The passes over Θ for this CPU (kernels.hpp): chosen at construction, changed only by
  /// limit_simd() and use_fma().
  const detail::eafsmc::Kernels* kernels_ = nullptr;
  // workspace
  Eigen::VectorXd e_, de_, xi_, F_, H_, rhs_, tau_, s_prev_;
  Eigen::VectorXd est_chains_;        ///< dense Θᵀ ξ: chains 1..3 of the partial sums (3 (m + m²))
  Eigen::VectorXd est_, gain_;        ///< Θᵀ ξ = [F̂; vec B̂] and the rank-1 update gains (m + m²)
  Eigen::VectorXd chi_grid_;          ///< [χ_f; vec χ_b] (m + m²)
  Eigen::MatrixXd B_, xis_;           ///< B̂(s), ξ_j(s_j) per joint (k × m)
  Eigen::VectorXd margin_;            ///< μ_l per rule (see @system)
  double margin_step_ = 0.0;          ///< ‖G_b‖_F of this step's gains, rounded up
  double margin_eta_ = 0.0;           ///< rounding allowance per update of a rule
  double margin_slack_ = 0.0;         ///< rounding allowance of an exact d(B_l)
  mutable Eigen::VectorXd lyap_acc_;  ///< Lyapunov monitor scratch (m + m²)
  std::size_t projections_ = 0;
  double det_ = 0;
  bool started_ = false;       ///< false until the first update after reset(): no adaptation step yet
  bool box_ = false;           ///< theta_f_max or theta_h_max set
  bool share_single_ = false;  ///< ĥ uses the grid's partition: reuse its memberships
  bool sparse_ = false;
  bool fixed_two_ = false;       ///< update() takes update_two()
  Eigen::VectorXd xi_next_;      ///< ξ(t_k) while xi_ still holds ξ(t_{k−1}) (update_two)
  fuzzy::SparseBasis sxi_;       ///< sparse ξ of the last update (sparse_threshold > 0)
  fuzzy::SparseBasis sxi_next_;  ///< sparse ξ being computed (swapped with sxi_ each step)
  // projection workspace for m > 2 (preallocated: no allocation in update)
  Eigen::MatrixXd pB_, pS_, pA_, pV_, pT_, pLU_;
  Eigen::VectorXd pmu_;
  // robust adaptation (robust_adaptation.hpp) and the premise input gain
  RobustAdaptation robust_;
  Eigen::VectorXd sg_;      ///< g ∘ s: the premise's input
  Eigen::VectorXd leak_a_;  ///< this step's leakage factor per joint
  Eigen::VectorXd b0_row_;  ///< [theta_f0 .. | vec B0]: the nominal rule the leakage pulls toward
  std::size_t dead_zone_samples_ = 0;
  void leak(double dt) noexcept;  ///< θ ← θ_0 + a (θ − θ_0) (projection.cpp)

 public:
  /// The resolved dead zone and leakage (widths after reset()).
  [[nodiscard]] const RobustAdaptation& robust_adaptation() const noexcept { return robust_; }
  /// Adaptation steps since reset() in which some joint's |s| was inside its dead zone.
  [[nodiscard]] std::size_t dead_zone_samples() const noexcept { return dead_zone_samples_; }
};

}  // namespace pamctl
