#pragma once
/// @file loop_parts.hpp
/// The loop's parts and their signals, set up once for both loops: the simulator (simulate(),
/// sim/simulator.hpp) and the real-time loop (hw::run_rt_loop, hw/rt_loop.hpp) build one
/// LoopParts from the plant, the controller and the LoopConfig, then per sample:
///
///   sample 0:   [measure into meas]  →  reset(ctrl, fallback)    supervisor, controller, log surface
///   sample k:   [measure into meas, reference into r]  →  sample(t, ctrl, update)
///               (control_sample.hpp: supervisor, controller, actuation → u_act)
///               →  fill_row(t, ctrl, frozen)                     the log row from truth, meas, u
///
/// What each loop adds stays with it: the simulator's sensing chain, plant integrator and
/// divergence checks; the real-time loop's interfaces, velocity estimator, clock and log ring.
/// Everything is allocated in the constructor; reset() may allocate, sample() and fill_row() do
/// not (the real-time rule: tests/hw/test_rt_loop.cpp, tests/control/test_realtime.cpp).

#include <cstddef>
#include <memory>
#include <utility>

#include "pamctl/control/controller.hpp"
#include "pamctl/loop/actuation.hpp"
#include "pamctl/loop/control_sample.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/loop_config.hpp"
#include "pamctl/loop/safe_action.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

class Plant;

class LoopParts {
 public:
  /// `plant` gives the input ranges, neutral inputs, pressures and the log layout.
  LoopParts(const Plant& plant, const Controller& ctrl, const LoopConfig& cfg);

  const std::size_t n;    ///< joints
  const std::size_t np;   ///< pressures sensed (cfg.sensors.pressure: the plant's chambers; else 0)
  Measurement meas;       ///< y_k, what the controller sees (meas.p sized np)
  Measurement truth;      ///< the true joints the log's standard columns show
  ReferenceSample r;      ///< r_k
  Eigen::VectorXd u;      ///< the controller's command
  Eigen::VectorXd u_act;  ///< what the plant receives (after the actuation chain)
  ActuationChain actuation;
  /// What the readings carry (for a noise-derived adaptation dead zone), measured on a test signal.
  const SensingNoise sensing_noise;
  Supervisor supervisor;
  /// The fault diagnosis (cfg.fdi.enabled; else null), run after the supervisor's checks.
  std::unique_ptr<fdi::FaultDiagnoser> diagnoser;
  const LogColumns columns;
  LogRow row;
  /// The safety valves' positions (loop/safe_action.hpp): set in the sample the safe state
  /// starts; sample() returns SampleOutcome::safety true then, and the loop passes them on.
  SafetyOutputs safety;
  /// When the hardware took this sample's reading [s] (the real-time loop: its wake-up, which may
  /// be late); < 0: at the sample's time t. The fault diagnosis's one-step predictors run over
  /// the true interval between readings.
  double read_time = -1.0;

  /// Sample 0, once meas and r hold it: resets the supervisor and the controller from meas, or,
  /// when a reading is missing, from `fallback`'s joints (reset_measurement), and the log's surface.
  void reset(Controller& ctrl, const Measurement& fallback);

  /// The shared part of one sample (control_sample.hpp); `update` calls the controller.
  template <class Update>
  SampleOutcome sample(double t, Controller& ctrl, Update&& update) noexcept(noexcept(update())) {
    SampleOutcome o = control_sample(t, meas, r, supervisor, diagnoser.get(), actuation, ctrl, u, u_act, update,
                                     read_time >= 0.0 ? read_time : t);
    if (o.updated && !own_surface_) loop_surface(meas);
    if (o.fault == SampleFault::None) o.safety = safety.update(supervisor, diagnoser.get(), safe_action_);
    return o;
  }

  /// The log row of sample t up to the internals (LogRow::fill): truth, r, the surface (the law's
  /// own or the loop's), u_act, meas, u and the loop flags. No allocation.
  void fill_row(double t, const Controller& ctrl, bool frozen) noexcept;

 private:
  // The log's s columns: the law's own surface, or, for a law without one, the loop's
  // s = ė + λ e of the errors the law was given (the same arithmetic as compute_surface).
  void loop_surface(const Measurement& m) noexcept;

  const SafeActionConfig safe_action_;
  const bool own_surface_;
  const Eigen::VectorXd log_lambda_;
  Eigen::VectorXd log_s_;
  Measurement scratch_;  // reset_measurement's
};

}  // namespace pamctl
