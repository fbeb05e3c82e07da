#pragma once
/// @file loop_config.hpp
/// What the loop's parts need, the same for the simulator and the real-time loop: the control
/// period, the sensing chain, the actuation chain, the supervisor, the injected faults and the
/// log's layout. SimulationConfig (sim/simulator.hpp) is a LoopConfig plus what only a
/// simulation needs (duration, integrator, divergence limits, the log budget); hw::run_rt_loop
/// takes a LoopConfig and the run's length, so a rig's loop is not configured by the
/// simulator's struct. The scenario's keys are unchanged: `simulation.period`,
/// `simulation.log_every`, `metrics.surface_lambda`, `sensors`, `actuator`, `supervisor`, `faults`.

#include <vector>

#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/loop/actuation.hpp"
#include "pamctl/loop/faults.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/safe_action.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

class Plant;

struct LoopConfig {
  double period = 1e-3;  ///< control period Ts [s]
  int log_every = 1;     ///< log every n-th sample (long soaks); checks still run every sample
  /// λ of the log's s = ė + λ e (measured errors) for a law without its own surface (PID, CTC;
  /// Controller::has_surface); empty: 2 per joint, the paper's λ. Scenario key metrics.surface_lambda.
  Eigen::VectorXd surface_lambda;
  SensorConfig sensors;
  ActuatorConfig actuator;
  std::vector<Fault> faults;
  SupervisorConfig supervisor;
  fdi::FdiConfig fdi;  ///< the fault diagnosis (scenario `fdi:`), off by default
  /// The safe action per fault (`supervisor.safe_action`, `fdi.safe_action`; loop/safe_action.hpp).
  SafeActionConfig safe_action;
};

/// The optional column groups of a run's log: meas.* when sensing is not ideal or faults are
/// injected, cmd.* when the actuation chain can change the command, loop.* with either (the
/// simulator and the real-time loop lay out their logs the same way).
LogColumns log_columns(const Plant& plant, const LoopConfig& cfg);

}  // namespace pamctl
