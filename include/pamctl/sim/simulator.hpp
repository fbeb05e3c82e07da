#pragma once
/// @file simulator.hpp
/// Sampled-data simulation (DESIGN.md "Sampled-data semantics explicit"):
///
///   for k = 0 .. N:   t_k = k Ts
///     measure y_k = q(t_k), q̇(t_k);  sample the reference r_k = r(t_k)
///     u_k = controller.update(t_k, y_k, r_k)        (called exactly once per period)
///     log (t_k, q, q̇, q_d, q̇_d, q̈_d, e, s, u, internals)
///     integrate the plant over [t_k, t_k + Ts] with u_k held (zero-order hold)
///
/// The plant is integrated by Boost.Odeint: fixed-step classical RK4 with `substeps` steps per
/// period (default), or the adaptive Dormand–Prince 5(4) stepper with abs/rel tolerances.
/// Non-finite states, commands or a state beyond `divergence_limit` stop the run; the log up
/// to that sample is kept and the result says when and which signal.
///
/// The loop is made of parts (include/pamctl/loop/, each with its own header and tests), run
/// in this order every sample:
///
///   SensingChain     plant truth → delay, noise, encoder rounding, encoder faults → velocity
///                    estimate → Measurement y_k (sensing.hpp, velocity.hpp; SensorConfig)
///   Supervisor       checks y_k (finite, plausible jump, stale, tracking watchdog); safe state
///                    (supervisor.hpp; SupervisorConfig)
///   controller       u_k = update(t_k, y_k, r_k) unless in the safe state
///   ActuationChain   saturation (plant range, torque limit, command-limit fault), D/A,
///                    actuator-stuck fault → plant input (actuation.hpp; ActuatorConfig)
///   Supervisor       persistent saturation (may enter the safe state in this very sample),
///                    adaptation freeze for the next update (Controller::freeze_adaptation)
///   LogRow           the logged sample (log_row.hpp)
///
/// Fault injection (`faults`, faults.hpp): encoder dropout (NaN readings) or stuck readings, a
/// stuck actuator (valve spool / torque held), command limits; supply loss is a plant fault
/// applied by the scenario. On a detected fault the loop enters the safe state: every actuator
/// at its neutral input (valves centred at 5 V, torque 0) for the rest of the run, the
/// controller no longer called, and the result reports when and why.

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/loop/actuation.hpp"
#include "pamctl/loop/faults.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/loop_config.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/log.hpp"

namespace pamctl {

enum class Integrator { Rk4, Dopri5 };

/// A simulation's settings: the loop's (LoopConfig, loop/loop_config.hpp: period, log_every,
/// surface_lambda, sensors, actuator, faults, supervisor; shared with the real-time loop) and
/// what only a simulation needs. The loop's part is a base, not a member, so its fields keep
/// their names (`simulation.period`, `cfg.sensors`) and a SimulationConfig is what a LoopConfig
/// parameter takes.
struct SimulationConfig : LoopConfig {
  double duration = 20.0;  ///< [s]
  Integrator integrator = Integrator::Rk4;
  int substeps = 4;  ///< RK4 steps per control period
  /// RK4: above `substeps`, a period whose first step's stages find it stiff (|hλ| > 2.5, RK4's
  /// bound is 2.785) is retaken in up to this many steps (|hλ| ≤ 2.5 each); 0: fixed steps.
  int max_substeps = 0;
  double abs_tol = 1e-9;                   ///< Dopri5
  double rel_tol = 1e-9;                   ///< Dopri5
  double divergence_limit = 1e3;           ///< |q|, |q̇| above this [rad, rad/s] count as divergence
  double error_limit = 3.141592653589793;  ///< |e| = |q − q_d| above this [rad] counts as divergence
  double max_log_mib = 2048;               ///< a run whose log would exceed this [MiB] is refused before it starts
};

struct SimulationResult {
  SignalLog log;
  bool aborted = false;               ///< true when the run stopped early (see abort_reason)
  double abort_time = 0.0;            ///< [s]
  std::string abort_reason;           ///< which signal, which sample
  double wall_time_s = 0.0;           ///< wall time of the whole loop
  double controller_median_ns = 0.0;  ///< median wall time of one controller update (of every 16th)
  std::size_t steps = 0;              ///< control samples taken
  std::size_t stiff_periods = 0;      ///< periods RK4 retook in more substeps (SimulationConfig::max_substeps)
  bool safe_state = false;            ///< the supervisor put the loop in the safe state
  double safe_state_time = 0.0;       ///< when [s]
  std::string fault_reason;           ///< the first detected fault (what, which joint, when)
  std::size_t saturated_samples = 0;  ///< samples in which some command saturated
  std::size_t frozen_samples = 0;     ///< samples with adaptation frozen
  std::size_t held_samples = 0;       ///< joint readings the supervisor held (supervisor.hold_missing)
  fdi::FdiSummary fdi;                ///< the fault diagnosis (fdi.enabled)
};

/// Observes a simulation: on_progress every 1024 control samples with the simulated time (and at
/// t = 0), on_sample every sample when it wants_samples(), and
/// on_snapshot after the controller's update at each sample index snapshot_samples() lists
/// (ascending; read once at the start), with the controller as it stands then (e.g. its
/// adapted fuzzy systems: `--fuzzy-snapshots`).
struct SimObserver {
  virtual ~SimObserver() = default;
  virtual void on_progress(double t, double duration) = 0;
  [[nodiscard]] virtual std::vector<std::size_t> snapshot_samples() const { return {}; }
  virtual void on_snapshot(std::size_t k, double t, const Controller& c) {
    (void)k;
    (void)t;
    (void)c;
  }
  /// true: on_sample() after every control sample (read once at the start): the live scope.
  [[nodiscard]] virtual bool wants_samples() const { return false; }
  /// Every control sample: its log row (signal_names() order, logged or not) and the supervisor.
  virtual void on_sample(double t, const double* row, const Supervisor& supervisor) {
    (void)t;
    (void)row;
    (void)supervisor;
  }
};

/// Runs the loop. The controller is reset at t = 0 with the initial measurement. Calls
/// check_log_budget() first (InputError). The adaptive integrator's work is bounded: more than
/// kMaxAdaptiveSteps steps in one control period, or a rejected step whose retry would be
/// shorter than kMinAdaptiveStep periods, aborts the run as numerical trouble (never a hang).
/// Throws Interrupted (interrupt.hpp) when an interrupt is requested; polls every 1024 samples.
SimulationResult simulate(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg,
                          SimObserver* observer = nullptr);

inline constexpr std::size_t kMaxAdaptiveSteps = 10000;  ///< dopri5 steps per control period
inline constexpr double kMinAdaptiveStep = 1e-12;        ///< smallest dopri5 step [control periods]

/// The memory a run's log will take, known before it starts.
struct LogEstimate {
  std::size_t rows = 0;  ///< of a complete run: every log_every-th sample of duration/period + 1, and the last
  std::size_t cols = 0;  ///< signal_names(plant, ctrl, cfg).size()
  double bytes = 0;      ///< rows × cols × 8 (the log reserves at most one row more)
};
LogEstimate estimate_log(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg);

/// Throws InputError when estimate_log() exceeds cfg.max_log_mib, naming simulation.duration,
/// simulation.period and simulation.log_every, the estimate, and the smallest log_every that fits.
void check_log_budget(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg);

/// Names of the logged signals for a plant/controller pair (the CSV header): the standard
/// part, then, when configured, meas.q/meas.dq (what the controller saw), cmd.<input> (the
/// controller's command before saturation and D/A), loop.frozen, loop.safe, plant.<internal>
/// and ctrl.<internal>.
std::vector<std::string> signal_names(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg = {});

// log_columns (loop/loop_config.hpp), standard_signal_names and standard_column
// (loop/log_row.hpp) are the loop's: included above.

}  // namespace pamctl
