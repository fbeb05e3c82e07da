#pragma once
/// @file fsmc.hpp
/// Fuzzy sliding mode controllers: static FSMC, self-organising FSMC (SOFSMC) and the adaptive
/// self-organising FSMC (ASOFSMC) of Chang's line — a RECONSTRUCTION (Chang's text is not
/// available; research/comparators-and-pam-models.md §1 and SPEC §6).
///
/// @system
///   inputs:  q, q̇; q_d, q̇_d
///   output:  τ [N m]
///   state:   per joint a table of singleton consequents U (one per rule), the firing vectors of
///            the last d samples (delay-in-reward), ṡ filter state; ASOFSMC also η_j, W_s,j
///   law:     e = q − q_d, s = ė + λ e, ṡ ≈ low-pass filtered backward difference of s
///            inputs per joint j (input_set):
///              s-ds:      x = (sat(G_s s_j), sat(G_ds ṡ_j))                      k² rules per joint
///              e-de-all:  x = (sat(G_e e_1), sat(G_de ė_1), …, sat(G_e e_m), sat(G_de ė_m))
///                                                                                k^(2m) rules per joint
///            each input: k triangular MFs (default 7, centres (a − (k−1)/2)/((k−1)/2), shoulders at ±1)
///            u_f = Σ_l ξ_l(x) U_l (product t-norm, centre average),   τ_j = G_u,j u_f
///            initial table: anti-diagonal U = −sat((a_s + a_ds − (k−1))/((k−1)/2)) (a_s, a_ds the MF
///            indices of joint j's own surface pair, or of (e_j, ė_j)), or all zeros
///   self-organising law (Procyk–Mamdani with delay in reward d; sign for e = q − q_d):
///            p(k) = W_s s_n(k) + W_ds ṡ_n(k),  W_ds = 1 − W_s;   skipped while |s_n| < dead_zone
///            U_l ← clamp(U_l − η p(k) ξ_l(k − d), −1, 1)
///   adaptive variant (ASOFSMC, gradient on ½ s_n², a reconstruction):
///            η ← clamp(η + γ_η s_n(k) p(k − d), η_min, η_max)
///            W_s ← clamp(W_s + γ_W s_n(k) η (s_n(k − d) − ṡ_n(k − d)), 0, 1)
///   robust modifications (section `adaptation`, robust_adaptation.hpp; all off by default, the
///   law above unchanged), on the normalised surface the law learns on:
///            dead zone: δ_j in units of s_n (`width`), or δ_j = k G_s σ_s,j (`noise`: the std
///              the sensing puts on s_j, scaled by G_s as s_n is); while |s_n| ≤ δ_j nothing is
///              learned, outside s_n(k) is replaced by s_Δ = s_n − δ_j sat(s_n/δ_j) where it is
///              the error signal: in p(k) = W_s s_Δ + W_ds ṡ_n(k) of the table update and as the
///              factor s_n(k) of the η and W_s laws (their regressors p(k − d), s_n(k − d) −
///              ṡ_n(k − d) are left as they are). It acts on top of `dead_zone` (the hard
///              threshold |s_n| < dead_zone), which stays.
///            leakage: every sample the law is not frozen (also while it skips learning in a
///              dead zone), before the update: θ ← θ_0 + max(0, 1 − Ts ρ) (θ − θ_0) for each
///              adapted parameter θ: the table U toward its initial table and, for ASOFSMC, η
///              toward the configured eta and W_s toward the configured W_s (both are clamped
///              already; the leak makes them forget noise-driven drift the same way), with
///              ρ = leakage_rate (`sigma`) or leakage_rate · |s_n(k)| (`e`); none at the first
///              sample after reset (no period yet).
/// @endsystem

#include <span>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/control/robust_adaptation.hpp"
#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class FsmcMode { Static, SelfOrganizing, Adaptive };
enum class FsmcInputs { SurfacePair, AllJointErrors };

struct FsmcConfig {
  FsmcMode mode = FsmcMode::Adaptive;
  FsmcInputs inputs = FsmcInputs::SurfacePair;
  Eigen::VectorXd lambda = Eigen::Vector2d(2.0, 2.0);
  int mfs = 7;                                         ///< triangular MFs per input (odd, ≥ 3)
  double G_s = 2.0;                                    ///< 1/s_max [s/rad]
  double G_ds = 0.02;                                  ///< 1/ṡ_max [s²/rad]
  double G_e = 2.0;                                    ///< 1/e_max [1/rad]   (e-de-all)
  double G_de = 0.5;                                   ///< 1/ė_max [s/rad]   (e-de-all)
  Eigen::VectorXd G_u = Eigen::Vector2d(100.0, 50.0);  ///< output scale [N m]
  double ds_cutoff_hz = 20.0;                          ///< low-pass cut-off of the ṡ estimate
  bool warm_start = true;                              ///< anti-diagonal initial table (false: all zeros)
  double eta = 0.01;                                   ///< learning rate (normalised units per sample)
  double W_s = 0.7;                                    ///< weighting distribution
  int delay = 2;                                       ///< delay in reward d [samples]
  double dead_zone = 0.01;                             ///< no learning while |s_n| < dead_zone
  double gamma_eta = 1e-4, gamma_W = 1e-3;             ///< adaptive variant
  double eta_min = 0.0, eta_max = 0.02;
  RobustAdaptationConfig adaptation;  ///< dead zone and leakage on s_n (learning modes; off by default)
};

/// Every parameter, declared once (params.hpp); the learning keys only for the modes that learn.
void visit_params(ParamVisitor& v, FsmcConfig& c);
/// The defaults of a mode on a plant type ("two-link", "serial", "pam-rig"), with their sources.
[[nodiscard]] FsmcConfig fsmc_defaults(FsmcMode mode, std::string_view plant);

class FuzzySlidingModeController final : public Controller, public ControllerIntrospection {
 public:
  explicit FuzzySlidingModeController(const FsmcConfig& c);  ///< validates, allocates; throws
  [[nodiscard]] std::string_view name() const noexcept override;
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  /// The study hooks are this law's own (introspection.hpp).
  [[nodiscard]] const ControllerIntrospection* introspection() const noexcept override { return this; }
  [[nodiscard]] std::size_t rule_count() const noexcept override { return basis_.rule_count(); }
  [[nodiscard]] std::size_t rules_total() const noexcept override { return rule_count() * dof(); }
  [[nodiscard]] std::string_view adapts() const noexcept override {
    return c_.mode == FsmcMode::Static           ? "nothing (fixed rule table)"
           : c_.mode == FsmcMode::SelfOrganizing ? "consequents (self-organising table)"
                                                 : "consequents + learning rate and weighting";
  }
  /// Rule table of joint j (consequents in [−1, 1]).
  [[nodiscard]] const Eigen::VectorXd& table(std::size_t j) const noexcept { return U_[j]; }
  [[nodiscard]] double eta(std::size_t j) const noexcept { return eta_[static_cast<Eigen::Index>(j)]; }
  [[nodiscard]] double weight_s(std::size_t j) const noexcept { return Ws_[static_cast<Eigen::Index>(j)]; }
  [[nodiscard]] const FsmcConfig& config() const noexcept { return c_; }
  /// The rule tables as fuzzy systems for export (fuzzy/export.hpp), one per joint, "U_j": inputs
  /// (s_j, ṡ_j) with gains (G_s, G_ds), or (e_1, ė_1, …, e_m, ė_m) with (G_e, G_de); consequents
  /// G_u,j U_l, so the system's output is τ_j [N m]. The saturation sat(G x) is the shoulders'
  /// flat outer sides, so the exported system needs none.
  [[nodiscard]] std::vector<fuzzy::FuzzySystem> fuzzy_systems() const override;
  /// τ_j of rule table j at raw inputs x (s_j, ṡ_j; or e_1, ė_1, …): the saturation, memberships
  /// and centre average update() applies to them (not on the real-time path: it allocates).
  [[nodiscard]] double table_output(std::size_t j, std::span<const double> x) const;
  /// The dead zone and leakage in use; widths (units of s_n) resolved at reset().
  [[nodiscard]] const RobustAdaptation& robust_adaptation() const noexcept { return robust_; }

 private:
  void inputs_of(std::size_t j, double* x) const noexcept;
  /// The gain of fuzzy input i (G_s, G_ds; or G_e, G_de alternating): what inputs_of scales by.
  [[nodiscard]] double input_gain(std::size_t i) const noexcept;
  void init_tables();

  FsmcConfig c_;
  fuzzy::GridBasis basis_;
  fuzzy::GridWorkspace ws_;
  RobustAdaptation robust_;
  std::vector<Eigen::VectorXd> U_;                       ///< per joint: R consequents
  std::vector<Eigen::VectorXd> U0_;                      ///< per joint: the initial table (leakage target)
  std::vector<std::vector<Eigen::VectorXd>> hist_;       ///< per joint: ring of d+1 firing vectors
  std::vector<std::vector<double>> sn_hist_, dsn_hist_;  ///< per joint: ring of s_n, ṡ_n
  Eigen::VectorXd e_, de_, s_prev_, ds_, sn_, dsn_, eta_, Ws_, uf_, tau_, p_;
  Eigen::VectorXd s_scale_;  ///< G_s per joint: the scale from s to s_n for the noise dead zone
  std::vector<double> x_;    ///< one joint's fuzzy inputs
  std::size_t head_ = 0, filled_ = 0;
  bool started_ = false;  ///< false until the first update after reset(): no ṡ difference yet
};

}  // namespace pamctl
