#pragma once
/// @file control_sample.hpp
/// The part of one loop sample that the simulator and the real-time loop share, after the
/// measurement y_k and the reference r_k are in hand (simulator.hpp lists the order):
///
///   Supervisor::hold_missing(y_k)                   (a missing reading → the last one, if allowed)
///   Supervisor::check_measurement(t, y_k, r_k, u_{k−1})
///   FaultDiagnoser::update(t, y_k, u_{k−1} sent)    (when on: an isolated fault → Supervisor::enter_diagnosis)
///   u_k = controller.update(...)   unless safe()    (a status other than Ok or a non-finite
///                                                    command ends here: the caller aborts)
///   ActuationChain: apply(u_k) or apply_safe()      → u_applied
///   Supervisor::check_saturation (the safe state from this very sample: apply_safe again)
///   Supervisor::end_sample → Controller::freeze_adaptation
///
/// One function, so both loops run the same arithmetic in the same order. Allocates nothing,
/// locks nothing, throws nothing (as long as `update` does not).

#include <cstdint>

#include "pamctl/control/controller.hpp"
#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/loop/actuation.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

enum class SampleFault : std::uint8_t {
  None,
  Controller,       ///< update() returned a status other than Ok (SampleOutcome::status)
  NonFiniteCommand  ///< update() returned Ok with a non-finite command
};

struct SampleOutcome {
  SampleFault fault = SampleFault::None;
  ControlStatus status = ControlStatus::Ok;
  bool updated = false;  ///< the controller ran this sample (not in the safe state)
  bool frozen = false;   ///< adaptation frozen for the next update
  bool safety = false;   ///< LoopParts::sample: the safety valves switch now (LoopParts::safety)
};

/// `update()` calls the controller for this sample and returns its status (the simulator wraps
/// it in a timer). On a fault nothing is actuated: u_applied keeps the last sample's input.
/// `diagnoser` may be null (the fault diagnosis off); it gets the time the reading was taken,
/// `t_read` (t, or later in a late real-time sample).
template <class Update>
SampleOutcome control_sample(double t, Measurement& meas, const ReferenceSample& r, Supervisor& supervisor,
                             fdi::FaultDiagnoser* diagnoser, ActuationChain& actuation, Controller& ctrl,
                             const Eigen::VectorXd& u, Eigen::VectorXd& u_applied, Update&& update,
                             double t_read) noexcept(noexcept(update())) {
  SampleOutcome o;
  supervisor.hold_missing(meas);
  supervisor.check_measurement(t, meas, r, u_applied);
  // The diagnosis compares with what the loop sent (ActuationChain::sent), not with u_applied,
  // which carries the injected actuator faults a rig could not know.
  if (diagnoser && !supervisor.safe() && diagnoser->update(t_read, meas, actuation.sent()) && diagnoser->acts())
    supervisor.enter_diagnosis(t, diagnoser->isolation().joint, diagnoser->detail());
  if (!supervisor.safe()) {
    o.status = update();
    if (o.status != ControlStatus::Ok) {
      o.fault = SampleFault::Controller;
      return o;
    }
    if (!u.allFinite()) {
      o.fault = SampleFault::NonFiniteCommand;
      return o;
    }
    o.updated = true;
  }
  if (supervisor.safe())
    actuation.apply_safe(t, u_applied);
  else
    actuation.apply(t, u, u_applied);
  if (supervisor.check_saturation(t, actuation.saturated()))  // the safe state from this very sample
    actuation.apply_safe(t, u_applied);
  o.frozen = supervisor.end_sample();  // adaptation for the next update
  ctrl.freeze_adaptation(o.frozen);
  return o;
}

/// The supervisor's account of a run into a result (SimulationResult, hw::RtResult): safe_state,
/// safe_state_time, fault_reason (worded: allocates, call it after the loop), saturated_samples,
/// frozen_samples.
template <class Result>
void report_supervisor(const Supervisor& supervisor, Result& res) {
  res.safe_state = supervisor.safe();
  res.safe_state_time = supervisor.safe_time();
  if (const auto& f = supervisor.first_fault()) res.fault_reason = supervisor.describe(*f);
  res.saturated_samples = supervisor.saturated_samples();
  res.frozen_samples = supervisor.frozen_samples();
  res.held_samples = supervisor.held_samples();
}

/// The fault diagnosis's account of a run into a result (allocates: call it after the loop).
template <class Result>
void report_diagnosis(const fdi::FaultDiagnoser* diagnoser, Result& res) {
  if (diagnoser) res.fdi = diagnoser->summary();
}

/// What Controller::reset() starts from: the initial measurement, or, when a reading is missing
/// at t = 0, `fallback`'s joints (the simulator: the true state; hardware: a state at rest) with
/// the measured pressures; `scratch` holds the latter.
inline const Measurement& reset_measurement(const Measurement& meas, const Measurement& fallback,
                                            Measurement& scratch) {
  if (meas.q.allFinite() && meas.dq.allFinite()) return meas;
  scratch.q = fallback.q;
  scratch.dq = fallback.dq;
  scratch.p = meas.p;
  return scratch;
}

}  // namespace pamctl
