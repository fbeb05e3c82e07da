#pragma once
/// @file controller.hpp
/// The controller contract (docs/architecture.md, Decisions, "Controller contract"):
///
///   construct (validate, allocate; may throw)  →  reset(measurement, reference)
///   →  update(t, dt, measurement, reference, u) once per control period.
///
/// The caller owns the clock: t is the time of this sample and dt the time since the previous
/// update, so no law rebuilds dt from successive t. The simulator passes LoopConfig::period every
/// sample, whatever t's rounding; the real-time loop too, except after an overrun under `skip`,
/// where dt is the periods that passed, (k − k_prev)·Ts (docs/realtime.md, Overrun). That every
/// law is right for such a dt is not yet shown law by law (issue 33 item 4, open). Laws that
/// integrate or differentiate over a period use dt from the second update after reset() on (the
/// first has no previous sample).
///
/// `update` is the real-time path: it allocates nothing, throws nothing and does no I/O
/// (tests/test_realtime.cpp proves it with an interposed allocator). It returns a status;
/// the command u keeps its last finite value when the status is not Ok.
///
/// This header needs no model: a law that uses an estimated arm (SMC, CTC) includes
/// pamctl/model/rigid_arm.hpp itself.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

namespace fuzzy {
class InputPartition;  // study hooks: membership_figures()
}

enum class ControlStatus : std::uint8_t {
  Ok = 0,
  NonFinite,         ///< an input or the computed command was NaN/Inf
  EstimateSingular,  ///< an estimated input matrix could not be inverted
  InputOutOfRange,   ///< a fuzzy system's input lies where no rule fires
};

[[nodiscard]] constexpr std::string_view to_string(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::Ok:
      return "ok";
    case ControlStatus::NonFinite:
      return "non-finite value in controller";
    case ControlStatus::EstimateSingular:
      return "estimated input matrix singular";
    case ControlStatus::InputOutOfRange:
      return "fuzzy input outside every membership function (no rule fires)";
  }
  return "unknown";
}

class Controller {
 public:
  virtual ~Controller() = default;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] std::size_t dof() const noexcept { return dof_; }

  /// Prepares the controller for a run starting at the given state. Resets adaptive state.
  virtual void reset(const Measurement& m, const ReferenceSample& r) = 0;

  /// Computes the command u (size dof()) for the sample at time t [s]; dt [s] (> 0) is the time
  /// since the previous sample: the control period, or a multiple of it after periods the
  /// real-time loop skipped. Real-time safe: noexcept, no allocation, no I/O.
  virtual ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r,
                               VecRef u) noexcept = 0;

  /// True for a law built on a sliding surface s = ė + λ e (paper eq 7–8); PID and CTC have none.
  [[nodiscard]] bool has_surface() const noexcept { return lambda_.size() > 0; }
  /// The surface of the last update (size dof(); empty when !has_surface()). The log's s columns
  /// of a law without one are the loop's (SimulationConfig::surface_lambda): logging does not
  /// shape the contract.
  [[nodiscard]] const Eigen::VectorXd& surface() const noexcept { return s_; }
  [[nodiscard]] const Eigen::VectorXd& lambda() const noexcept { return lambda_; }

  /// Names of the controller's internal signals, logged every sample.
  [[nodiscard]] const std::vector<std::string>& internal_names() const noexcept { return internal_names_; }
  /// Writes internal_names().size() values of the last update into out.
  virtual void internals(double* out) const noexcept { (void)out; }

  /// Fuzzy rules (or CMAC memory cells) per joint, as Table 2 counts them; 0 for crisp laws.
  [[nodiscard]] virtual std::size_t rule_count() const noexcept { return 0; }
  /// All rules (or cells) the controller holds, over every joint.
  [[nodiscard]] virtual std::size_t rules_total() const noexcept { return rule_count() * dof(); }
  /// What the controller tunes online (Table 2's "availability of tuning method").
  [[nodiscard]] virtual std::string_view adapts() const noexcept { return "nothing (fixed gains)"; }

  /// Freezes (true) or releases (false) online adaptation: while frozen, an adaptive
  /// controller still computes its command from its current parameters but does not change
  /// them. The loop freezes adaptation while the actuator saturates or a fault is active
  /// (conditional integration, no parameter drift). Real-time safe. Fixed-gain laws ignore it.
  void freeze_adaptation(bool frozen) noexcept { adaptation_frozen_ = frozen; }
  [[nodiscard]] bool adaptation_frozen() const noexcept { return adaptation_frozen_; }
  /// The noise the sensing chain leaves on the readings (types.hpp), set by the loop before
  /// reset(): what an adaptation dead zone in "noise" mode is derived from (robust_adaptation.hpp).
  /// Not real-time (it copies); a wrapper passes it on in its reset().
  void set_sensing_noise(const SensingNoise& n) { sensing_noise_ = n; }
  [[nodiscard]] const SensingNoise& sensing_noise() const noexcept { return sensing_noise_; }

  // --- study hooks ---
  // What the generic layers (study/run, study/reproduce, the CLI) may ask of any controller
  // without knowing its type; none of it is on the real-time path. The defaults say "nothing to
  // report"; PamDrive forwards every hook to its inner law except lyapunov_rerun (see there).

  /// The rule count broken down by fuzzy system, for people (e.g. EAFSMC: "(m+1) x 25 (grid over
  /// s: ...) + 5 (single-input h^_j)"); empty when there is nothing to explain.
  [[nodiscard]] virtual std::string rule_breakdown() const { return {}; }

  /// A summary of the final adapted state: what it describes and (key, value) pairs, ready for
  /// "what: key = value, ..." lines or a JSON object. Empty `values` for fixed-gain laws.
  struct StateSummary {
    std::string what;                                    ///< e.g. "final consequents"
    std::vector<std::pair<std::string, double>> values;  ///< e.g. {"max |theta_grid|", 3.2}
  };
  [[nodiscard]] virtual StateSummary adapted_state_summary() const { return {}; }

  /// The a-posteriori Lyapunov check (analysis/lyapunov.hpp) needs θ*, known only after a run:
  /// a fresh controller of this configuration whose monitor takes this controller's adapted
  /// parameters as θ*, so that the (deterministic) run can be repeated with V_j logged against
  /// them; `s_bound` is the |s_j| above which an increase of V_j counts as a violation.
  /// `controller` is null when this controller has no such monitor (or logs no V_j).
  struct LyapunovRerun {
    std::unique_ptr<Controller> controller;
    double s_bound = 0.0;  ///< [rad/s]
  };
  [[nodiscard]] virtual LyapunovRerun lyapunov_rerun() const { return {}; }
  /// On the controller of lyapunov_rerun(), after the repeated run: true when it ended exactly
  /// at its θ*, i.e. the repeat was the same trajectory.
  [[nodiscard]] virtual bool ended_at_lyapunov_reference() const noexcept { return false; }

  /// A membership-function family of the controller's fuzzy systems, for a figure (EAFSMC's
  /// Figure 8): file stem, figure title and the partition (owned by the controller).
  struct MembershipFigure {
    std::string stem, title;
    const fuzzy::InputPartition* partition = nullptr;
  };
  [[nodiscard]] virtual std::vector<MembershipFigure> membership_figures() const { return {}; }

  /// One of the controller's fuzzy systems as it stands (zero-order Takagi–Sugeno on a grid of
  /// input partitions, product conjunction, weighted average), for export (docs/interop.md):
  /// y(x) = Σ_l θ_l Π_i μ_{a_i(l)}(g_i x_i) / Σ_l Π_i μ_{a_i(l)}(g_i x_i), rule l's digits a(l)
  /// over the inputs with the first input slowest.
  struct FuzzySystem {
    std::string name;                                      ///< file stem: "F_1", "B_12", "H_2"
    std::vector<std::string> inputs;                       ///< "s1", "s2"
    std::vector<const fuzzy::InputPartition*> partitions;  ///< one per input (owned by the controller)
    std::vector<double> gains;                             ///< g_i: the partition sees g_i x_i
    std::vector<double> consequents;                       ///< θ_l, one per grid rule
  };
  [[nodiscard]] virtual std::vector<FuzzySystem> fuzzy_systems() const { return {}; }

  /// Adapted estimates to draw over the plane of the sliding surfaces (s1, s2) (2-joint laws):
  /// their names (e.g. F1, B11); empty when the controller has none.
  [[nodiscard]] virtual std::vector<std::string> adapted_surface_names() const { return {}; }
  /// The adapted estimates named by adapted_surface_names() at the surface value s (size dof()),
  /// into out (one value per name).
  virtual void adapted_surface(const Eigen::VectorXd& s, double* out) const {
    (void)s;
    (void)out;
  }
  // --- end of study hooks ---

 protected:
  /// A law on the sliding surface s = ė + λ e, one λ per joint.
  explicit Controller(Eigen::VectorXd lambda)
      : dof_(static_cast<std::size_t>(lambda.size())),
        lambda_(std::move(lambda)),
        s_(Eigen::VectorXd::Zero(lambda_.size())) {}
  /// A law without a sliding surface (lambda empty), or a wrapper passing on its inner law's.
  Controller(std::size_t dof, Eigen::VectorXd lambda)
      : dof_(dof), lambda_(std::move(lambda)), s_(Eigen::VectorXd::Zero(lambda_.size())) {}
  /// e = q − q_d, ė = q̇ − q̇_d (no allocation when e, de are preallocated).
  static void compute_errors(const Measurement& m, const ReferenceSample& r, Eigen::VectorXd& e,
                             Eigen::VectorXd& de) noexcept {
    e = m.q - r.q;
    de = m.dq - r.dq;
  }
  /// e = q − q_d, ė = q̇ − q̇_d, s = ė + λ e (no allocation when e, de are preallocated).
  void compute_surface(const Measurement& m, const ReferenceSample& r, Eigen::VectorXd& e,
                       Eigen::VectorXd& de) noexcept {
    e = m.q - r.q;
    de = m.dq - r.dq;
    s_ = de + lambda_.cwiseProduct(e);
  }

  std::size_t dof_;
  Eigen::VectorXd lambda_;  ///< empty for a law without a sliding surface
  Eigen::VectorXd s_;
  std::vector<std::string> internal_names_;
  bool adaptation_frozen_ = false;
  SensingNoise sensing_noise_;
};

/// True when every entry of v is finite.
[[nodiscard]] inline bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept { return v.allFinite(); }

}  // namespace pamctl
