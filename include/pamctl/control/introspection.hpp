#pragma once
/// @file introspection.hpp
/// The study hooks: what the generic layers (study/run, study/reproduce, report/, the CLI) may
/// ask of any controller without knowing its type. None of it is on the real-time path, and
/// none of it is needed to run a controller (controller.hpp is the real-time interface).
///
/// A law that has something to report implements ControllerIntrospection besides Controller
/// and returns itself from Controller::introspection(); a wrapper (PamDrive) returns its inner
/// law's. Callers write `introspect(c).rule_breakdown()`: a controller without hooks answers
/// with the defaults below, which say "nothing to report".

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/fuzzy/system.hpp"

namespace pamctl {

namespace fuzzy {
class InputPartition;
}

/// A summary of the final adapted state: what it describes and (key, value) pairs, ready for
/// "what: key = value, ..." lines or a JSON object. Empty `values` for fixed-gain laws.
struct StateSummary {
  std::string what;                                    ///< e.g. "final consequents"
  std::vector<std::pair<std::string, double>> values;  ///< e.g. {"max |theta_grid|", 3.2}
};

/// The a-posteriori Lyapunov check (analysis/lyapunov.hpp) needs θ*, known only after a run:
/// a fresh controller of this configuration whose monitor takes this controller's adapted
/// parameters as θ*, so that the (deterministic) run can be repeated with V_j logged against
/// them; `s_bound` is the |s_j| above which an increase of V_j counts as a violation.
/// `controller` is null when the controller has no such monitor (or logs no V_j).
struct LyapunovRerun {
  std::unique_ptr<Controller> controller;
  double s_bound = 0.0;  ///< [rad/s]
};

/// A membership-function family of the controller's fuzzy systems, for a figure (EAFSMC's
/// Figure 8): file stem, figure title and the partition (owned by the controller).
struct MembershipFigure {
  std::string stem, title;
  const fuzzy::InputPartition* partition = nullptr;
};

class ControllerIntrospection {
 public:
  ControllerIntrospection() = default;
  ControllerIntrospection(const ControllerIntrospection&) = default;
  ControllerIntrospection& operator=(const ControllerIntrospection&) = default;
  virtual ~ControllerIntrospection() = default;

  /// Fuzzy rules (or CMAC memory cells) per joint, as Table 2 counts them; 0 for crisp laws.
  [[nodiscard]] virtual std::size_t rule_count() const noexcept { return 0; }
  /// All rules (or cells) the controller holds, over every joint (a law with rules returns
  /// rule_count() · dof()).
  [[nodiscard]] virtual std::size_t rules_total() const noexcept { return 0; }
  /// What the controller tunes online (Table 2's "availability of tuning method").
  [[nodiscard]] virtual std::string_view adapts() const noexcept { return "nothing (fixed gains)"; }

  /// The rule count broken down by fuzzy system, for people (e.g. EAFSMC: "(m+1) x 25 (grid over
  /// s: ...) + 5 (single-input h^_j)"); empty when there is nothing to explain.
  [[nodiscard]] virtual std::string rule_breakdown() const { return {}; }

  [[nodiscard]] virtual StateSummary adapted_state_summary() const { return {}; }

  /// The law's repeat for the Lyapunov monitor (LyapunovRerun). A caller holding a controller
  /// that may be wrapped asks lyapunov_rerun_of(c), which wraps the repeat like c.
  [[nodiscard]] virtual LyapunovRerun lyapunov_rerun() const { return {}; }
  /// On the controller of lyapunov_rerun(), after the repeated run: true when it ended exactly
  /// at its θ*, i.e. the repeat was the same trajectory.
  [[nodiscard]] virtual bool ended_at_lyapunov_reference() const noexcept { return false; }

  [[nodiscard]] virtual std::vector<MembershipFigure> membership_figures() const { return {}; }

  /// The controller's fuzzy systems as they stand (fuzzy/system.hpp), for export (fuzzy/export.hpp).
  [[nodiscard]] virtual std::vector<fuzzy::FuzzySystem> fuzzy_systems() const { return {}; }

  /// Adapted estimates to draw over the plane of the sliding surfaces (s1, s2) (2-joint laws):
  /// their names (e.g. F1, B11); empty when the controller has none.
  [[nodiscard]] virtual std::vector<std::string> adapted_surface_names() const { return {}; }
  /// The adapted estimates named by adapted_surface_names() at the surface value s (size dof()),
  /// into out (one value per name).
  virtual void adapted_surface(const Eigen::VectorXd& s, double* out) const {
    (void)s;
    (void)out;
  }
};

/// The study hooks of c: c.introspection(), or the defaults ("nothing to report") when null.
[[nodiscard]] const ControllerIntrospection& introspect(const Controller& c) noexcept;

/// introspect(c).lyapunov_rerun() with the repeat wrapped like c (Controller::rewrap): on the
/// PAM rig the repeat must drive the rig in volts like the first run.
[[nodiscard]] LyapunovRerun lyapunov_rerun_of(const Controller& c);

}  // namespace pamctl
