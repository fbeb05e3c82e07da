#pragma once
/// @file rt_loop.hpp
/// The real-time control loop: the simulator's loop parts (loop_parts.hpp: supervisor.hpp,
/// control_sample.hpp, actuation.hpp, log_row.hpp; and velocity.hpp) run against a HardwareInterface at
/// absolute deadlines t_k = t_0 + k Ts (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)).
///
///   setup (may allocate): configure → buffers, ring, timing arrays → mlockall, writer thread,
///                         SCHED_FIFO / CPU affinity (warnings when refused) → activate
///   sample 0:  read → reset (supervisor, velocity estimator, controller)
///   each cycle k = 0 .. N:  sleep until t_k → [k > 0: read] → VelocityEstimator → Supervisor →
///              controller (not in the safe state) → ActuationChain → write → log row into the
///              SPSC ring (never blocking: a full ring drops and counts the row)
///   stop (end of run, interrupt, controller fault, hardware error): safe command written,
///              deactivate (report_error on a hardware error), writer drained and joined
///
/// Overrun: a cycle that ends after the next deadline. `skip` drops the deadlines already
/// passed (the next cycle is the first future deadline, its sample index jumps; skipped
/// periods are counted, and the controller's dt is the time since its last update, a whole
/// multiple of Ts); `catch-up` keeps every deadline and runs the late cycles back to back.
/// The cycle allocates nothing, locks nothing, throws nothing and does no I/O.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/hw/hardware.hpp"
#include "pamctl/loop/loop_config.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/log.hpp"

namespace pamctl::live {
class Scope;
}

namespace pamctl::hw {

enum class OverrunPolicy { Skip, CatchUp };
[[nodiscard]] const char* to_string(OverrunPolicy p) noexcept;

struct RtOptions {
  int priority = 80;  ///< SCHED_FIFO priority (1–99); 0: do not ask for SCHED_FIFO
  int cpu = -1;       ///< pin the loop thread to this CPU; -1: no affinity
  OverrunPolicy overrun = OverrunPolicy::Skip;
  bool pace = true;                              ///< sleep to the deadlines; false: free-running (lockstep runs, tests)
  bool lock_memory = true;                       ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t ring_rows = std::size_t{1} << 14;  ///< log rows the ring holds
  std::filesystem::path log_csv;                 ///< the writer thread streams the log here ("": memory only)
  std::atomic<bool>* stop = nullptr;             ///< besides the interrupt flag: stop at the next cycle
  /// The live scope (`--live`, live/scope.hpp; not owned, built with rt_log_names()): the cycle
  /// publishes every logged row, the supervisor's safe state with its reason and, every 100
  /// cycles, the wake-up latency p99 / max and the overruns, without allocating or locking.
  live::Scope* scope = nullptr;
};

/// Why the loop ended.
enum class RtStop { Completed, Interrupted, ControllerFault, HardwareError };
[[nodiscard]] const char* to_string(RtStop s) noexcept;

struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;  ///< [s]
};
/// Nearest-rank percentiles of v (all zero when v is empty).
[[nodiscard]] Percentiles percentiles(std::vector<double> v);

struct RtTiming {
  Percentiles latency;  ///< wake-up latency: actual wake-up − deadline
  Percentiles compute;  ///< read → write → log row
  std::size_t cycles = 0;
  std::size_t overruns = 0;         ///< cycles that ended after the next deadline
  std::size_t skipped_periods = 0;  ///< deadlines dropped by the skip policy
  std::size_t dropped_rows = 0;     ///< log rows the full ring refused
  bool fifo_granted = false, mlock_granted = false, affinity_granted = false;
  std::vector<std::string> warnings;  ///< what was asked for and refused
};

struct RtResult {
  SignalLog log;  ///< every logged row (the writer thread's copy), simulator columns + rt.*
  RtTiming timing;
  RtStop stop = RtStop::Completed;
  std::string stop_reason;  ///< for a fault: what, when
  std::size_t steps = 0;    ///< samples taken (cycles run)
  double wall_time_s = 0.0;
  double controller_median_ns = 0.0;
  bool safe_state = false;
  double safe_state_time = 0.0;
  std::string fault_reason;
  std::size_t saturated_samples = 0, frozen_samples = 0, held_samples = 0;
  fdi::FdiSummary fdi;            ///< the fault diagnosis (fdi.enabled)
  std::vector<Counter> hardware;  ///< the backend's counters (HardwareInterface::counters)
  std::size_t last_sample = 0;    ///< index k of the last sample
};

/// The log's timing columns, after the simulator's: wake-up latency [s], compute time [s], overrun (0/1).
[[nodiscard]] std::vector<std::string> rt_timing_names();
/// Every column of the loop's log (the simulator's, then rt_timing_names()).
[[nodiscard]] std::vector<std::string> rt_log_names(const Plant& model, const Controller& ctrl, const LoopConfig& cfg);

/// Runs `duration` [s] of the loop on `hw` (configured and activated here, deactivated before
/// return), with the loop's settings `cfg` (LoopConfig: a scenario's `simulation` section is
/// one). `model` is the scenario's plant: input ranges, neutral inputs, pressures and the log
/// layout (the hardware's readings stand for its joints). The scenario's faults are applied as
/// in simulate(): encoder faults by a simulated backend's sensors, actuator faults by the chain
/// (a rig scenario has none). The controller's dt and the hardware's period are the time since
/// the previous sample (cfg.period, or a multiple of it after skipped periods). Throws
/// std::runtime_error / InputError for a setup problem (the hardware refuses a transition, an
/// interface is missing); a stop in the cycle is reported in the result, never thrown.
RtResult run_rt_loop(HardwareInterface& hw, const Plant& model, const Reference& ref, Controller& ctrl,
                     const LoopConfig& cfg, double duration, const RtOptions& opt = {});

/// timing.json's content.
[[nodiscard]] std::string timing_json(const RtResult& r, const RtOptions& opt, double period,
                                      const std::string& backend = "sim");

}  // namespace pamctl::hw
