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

#include <string>

#include "pamctl/control/controller.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/log.hpp"

namespace pamctl {

enum class Integrator { Rk4, Dopri5 };

struct SimulationConfig {
  double duration = 20.0;  ///< [s]
  double period = 1e-3;    ///< control period Ts [s]
  Integrator integrator = Integrator::Rk4;
  int substeps = 4;                        ///< RK4 steps per control period
  double abs_tol = 1e-9;                   ///< Dopri5
  double rel_tol = 1e-9;                   ///< Dopri5
  double divergence_limit = 1e3;           ///< |q|, |q̇| above this [rad, rad/s] count as divergence
  double error_limit = 3.141592653589793;  ///< |e| = |q − q_d| above this [rad] counts as divergence
};

struct SimulationResult {
  SignalLog log;
  bool aborted = false;               ///< true when the run stopped early (see abort_reason)
  double abort_time = 0.0;            ///< [s]
  std::string abort_reason;           ///< which signal, which sample
  double wall_time_s = 0.0;           ///< wall time of the whole loop
  double controller_median_ns = 0.0;  ///< median wall time of one controller update
  std::size_t steps = 0;              ///< control samples taken
};

/// Runs the loop. The controller is reset at t = 0 with the initial measurement.
SimulationResult simulate(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg);

/// Names of the logged signals for a plant/controller pair (the CSV header).
std::vector<std::string> signal_names(const Plant& plant, const Controller& ctrl);

/// The plant/reference part of the header (t, q, dq, qd, dqd, ddqd, e, s, <input>), which is
/// the same for every controller; controller internals follow it.
std::vector<std::string> standard_signal_names(std::size_t dof, const std::string& input = "tau");

/// 1-based column of a standard signal in every log of a dof-joint plant (for gnuplot's fast
/// numeric column access). Throws std::out_of_range for names outside the standard part.
std::size_t standard_column(const std::string& name, std::size_t dof, const std::string& input = "tau");

}  // namespace pamctl
