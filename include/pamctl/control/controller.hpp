#pragma once
/// @file controller.hpp
/// The controller contract (docs/architecture.md, Decisions, "Controller contract"):
///
///   construct (validate, allocate; may throw)  →  reset(measurement, reference)
///   →  update(t, dt, measurement, reference, u) once per control period.
///
/// The caller owns the clock: t is the time of this sample and dt the time since the previous
/// update — the control period (the simulator passes LoopConfig::period every sample,
/// whatever t's rounding), or a whole number of periods after the real-time loop skipped
/// periods (`--overrun skip`: dt = (k − k_prev)·Ts, src/hw/rt_loop.cpp) — so no law rebuilds dt
/// from successive t. Laws that integrate or differentiate over a period use dt from the second
/// update after reset() on (the first has no previous sample). For every registered law, the
/// command after an overrun of 1–5 periods stays within a bound stated per law of the command
/// of a fixed-period run at the same t (tests/control/test_dt_overrun.cpp): exact for the static laws
/// (smc, ctc, excitation), second order in Ts for those that integrate over dt (pid, eafsmc,
/// fsmc's ṡ filter), one sample of first-order lag for sta's v; the per-sample learning of
/// sofsmc, asofsmc and fcmac-smc (η per sample) makes k corrections fewer, a first-order
/// difference the test bounds (≲ 2e-3·max|u| per skipped period there).
///
/// `update` is the real-time path: it allocates nothing, throws nothing and does no I/O
/// (tests/control/test_realtime.cpp proves it with an interposed allocator). It returns a status;
/// the command u keeps its last finite value when the status is not Ok.
///
/// The study hooks (rule counts, summaries, fuzzy systems, figures) are apart, in
/// control/introspection.hpp: nothing in this header is for the studies only.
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

class ControllerIntrospection;  // the study hooks (introspection.hpp)

enum class ControlStatus : std::uint8_t {
  Ok = 0,
  NonFinite,         ///< an input or the computed command was NaN/Inf
  EstimateSingular,  ///< an estimated input matrix could not be inverted
  InputOutOfRange,   ///< a fuzzy system's input lies where no rule fires
  LawError,          ///< a law from outside the library (a plug-in, a Python law) raised an error: fault_detail()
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
    case ControlStatus::LawError:
      return "the law raised an error";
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
  /// since the previous update: the control period, or a whole number of periods after skipped
  /// periods (the contract above). Real-time safe: noexcept, no allocation, no I/O.
  virtual ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r,
                               VecRef u) noexcept = 0;

  /// What went wrong in the last update that did not return Ok, beyond its status: the message
  /// (and, for a Python law, the traceback) of an error a law from outside the library raised.
  /// Empty for the built-in laws. The loops append it to the run's abort reason. The view stays
  /// valid until the next update or reset; a wrapper returns its inner law's.
  [[nodiscard]] virtual std::string_view fault_detail() const noexcept { return {}; }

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

  /// The study hooks (control/introspection.hpp; callers write introspect(c).hook()): null when
  /// the controller has nothing to report, and the hooks' defaults apply. A law that answers them
  /// implements ControllerIntrospection too and returns itself; a wrapper returns its inner law's.
  [[nodiscard]] virtual const ControllerIntrospection* introspection() const noexcept { return nullptr; }
  /// A wrapper (PamDrive) returns a new wrapper configured like this one around `law`; a law
  /// returns `law` itself. What lyapunov_rerun_of() (introspection.hpp) uses so that the repeat
  /// of the Lyapunov monitor drives the plant like the first run. Not real-time.
  [[nodiscard]] virtual std::unique_ptr<Controller> rewrap(std::unique_ptr<Controller> law) const { return law; }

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

/// ": " + c.fault_detail(), or "" when it is empty: what an abort reason appends (not real-time).
[[nodiscard]] inline std::string fault_detail_suffix(const Controller& c) {
  const std::string_view d = c.fault_detail();
  return d.empty() ? std::string() : ": " + std::string(d);
}

/// True when every entry of v is finite.
[[nodiscard]] inline bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept { return v.allFinite(); }

}  // namespace pamctl
