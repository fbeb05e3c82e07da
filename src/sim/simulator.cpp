#include "pamctl/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/loop/control_sample.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/loop_parts.hpp"
#include "plant_integrator.hpp"

namespace pamctl {

using integration_detail::fmt_g;
using integration_detail::PlantIntegrator;
using integration_detail::State;

namespace {

std::size_t control_steps(const SimulationConfig& cfg) {
  return static_cast<std::size_t>(std::llround(cfg.duration / cfg.period));
}

// Rows simulate() logs in a complete run of `steps` periods: samples 0, every, 2 every, ... and the last.
std::size_t logged_rows(std::size_t steps, std::size_t every) { return (steps + every - 1) / every + 1; }

void validate(const Plant& plant, const Reference& ref, const Controller& ctrl, const SimulationConfig& cfg) {
  if (!(cfg.period > 0.0) || !(cfg.duration > 0.0) || cfg.substeps < 1)
    throw std::invalid_argument("simulate: period, duration and substeps must be > 0");
  const std::size_t n = plant.dof();
  if (cfg.surface_lambda.size() != 0 && cfg.surface_lambda.size() != idx(n))
    throw std::invalid_argument("simulate: surface_lambda needs one entry per joint (" + std::to_string(n) + ")");
  if (ref.dof() != n || ctrl.dof() != n)
    throw std::invalid_argument("simulate: plant has " + std::to_string(n) + " joints, reference " +
                                std::to_string(ref.dof()) + ", controller " + std::to_string(ctrl.dof()));
  if (plant.input_size() != n)
    throw std::invalid_argument("simulate: controller output size must equal the plant input size");
  const SensorConfig& sc = cfg.sensors;
  const ActuatorConfig& ac = cfg.actuator;
  if (sc.encoder_counts < 0 || !(sc.noise_std >= 0.0) || sc.delay < 0 || !(sc.velocity_cutoff_hz > 0.0) ||
      (sc.velocity == VelocitySource::Levant && !(sc.velocity_lipschitz > 0.0)) ||
      (sc.velocity == VelocitySource::Kalman && !(sc.velocity_process_noise > 0.0)) ||
      !(sc.pressure_noise_std >= 0.0) || ac.dac_bits < 0 || ac.dac_bits > 31 || !(ac.torque_limit >= 0.0))
    throw std::invalid_argument("simulate: sensor/actuator settings out of range");
  if (sc.pressure && plant.pressure_count() == 0)
    throw std::invalid_argument("simulate: pressure sensors requested but the plant has no chamber pressures");
  for (const auto& f : cfg.faults)
    if (f.joint >= n)
      throw std::invalid_argument("simulate: fault on joint " + std::to_string(f.joint + 1) + " of " +
                                  std::to_string(n));
}

// Non-finite or divergent true joint states end the run (a numerical fault, not a supervisor
// one; the error limit is off in the safe state). Returns "" or why.
std::string plant_state_problem(const Measurement& truth, const ReferenceSample& r, bool safe,
                                const SimulationConfig& cfg, std::size_t k, double t) {
  const auto at = [&] { return " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")"; };
  for (Eigen::Index i = 0; i < truth.q.size(); ++i) {
    const double qi = truth.q[i], dqi = truth.dq[i];
    const auto j = [i] { return std::to_string(i + 1); };  // built only for a message
    if (!std::isfinite(qi) || !std::isfinite(dqi)) return "non-finite joint state q" + j() + "/dq" + j() + at();
    if (!safe && std::abs(qi - r.q[i]) > cfg.error_limit)
      return "divergence: tracking error |e" + j() + "| = " + std::to_string(std::abs(qi - r.q[i])) +
             " rad exceeds error_limit " + std::to_string(cfg.error_limit) + " rad" + at();
    if (std::abs(qi) > cfg.divergence_limit || std::abs(dqi) > cfg.divergence_limit)
      return "divergence: |q" + j() + "| or |dq" + j() + "| exceeds " + std::to_string(cfg.divergence_limit) + at();
  }
  return {};
}

// Wall time of the controller updates; the median uses the first 2^20.
class UpdateTimer {
 public:
  explicit UpdateTimer(std::size_t updates) { ns_.reserve(std::min(updates / kEvery + 1, kMaxTimed)); }
  ControlStatus update(Controller& ctrl, double t, double dt, const Measurement& m, const ReferenceSample& r,
                       VecRef u) {
    if (calls_++ % kEvery != 0 || ns_.size() == kMaxTimed) return ctrl.update(t, dt, m, r, u);
    const auto c0 = std::chrono::steady_clock::now();
    const ControlStatus st = ctrl.update(t, dt, m, r, u);
    const auto c1 = std::chrono::steady_clock::now();
    ns_.push_back(std::chrono::duration<double, std::nano>(c1 - c0).count());
    return st;
  }
  double median() {
    if (ns_.empty()) return 0.0;
    auto mid = ns_.begin() + static_cast<std::ptrdiff_t>(ns_.size() / 2);
    std::nth_element(ns_.begin(), mid, ns_.end());
    return *mid;
  }

 private:
  static constexpr std::size_t kMaxTimed = 1u << 20;
  static constexpr std::size_t kEvery = 16;  // every 16th update is timed: two clock reads cost ≈ 40 ns
  std::vector<double> ns_;
  std::size_t calls_ = 0;
};

// One run of simulate(): the loop's parts (LoopParts, loop/loop_parts.hpp) with what only a
// simulation adds (the plant's state and integrator, the sensing chain, the observer), all
// allocated in the constructor; start() is sample 0, sample(k) one control sample.
class SimLoop {
 public:
  SimLoop(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg,
          SimObserver* observer)
      : plant_(plant),
        ref_(ref),
        ctrl_(ctrl),
        cfg_(cfg),
        observer_(observer),
        steps_(control_steps(cfg)),
        every_(static_cast<std::size_t>(std::max(1, cfg.log_every))),
        x_(plant.state_size()),
        parts_(plant, ctrl, cfg),
        p_true_(parts_.np),
        sensing_(cfg.sensors, cfg.faults, parts_.n, parts_.np, cfg.period),
        integrator_(plant, cfg, parts_.u_act),
        timer_(steps_ + 1),
        snapshots_(observer ? observer->snapshot_samples() : std::vector<std::size_t>{}),
        per_sample_(observer && observer->wants_samples()) {
    res_.log = SignalLog(signal_names(plant, ctrl, cfg));
    res_.log.reserve(steps_ / every_ + 2);
    plant.initial_state(x_);
  }

  SimulationResult run() {
    const auto wall0 = std::chrono::steady_clock::now();
    start();
    for (std::size_t k = 0; k <= steps_; ++k)
      if (!sample(k)) break;
    res_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    res_.controller_median_ns = timer_.median();
    res_.stiff_periods = integrator_.stiff_periods();
    report_supervisor(parts_.supervisor, res_);
    res_.fault_reason += parts_.safety.words();
    report_diagnosis(parts_.diagnoser.get(), res_);
    return std::move(res_);
  }

 private:
  void abort(double t, const std::string& why) {
    res_.aborted = true;
    res_.abort_time = t;
    res_.abort_reason = why;
  }

  void measure(double t) {  // the true state at t through the sensing chain
    plant_.joints(x_, parts_.truth);
    if (parts_.np) plant_.sense_pressures(x_, p_true_.data());
    sensing_.measure(t, parts_.truth, p_true_, parts_.meas);
  }

  // Sample 0: measured for reset(); a missing reading resets from the true state.
  void start() {
    measure(0.0);
    ref_.sample(0.0, parts_.r);
    parts_.reset(ctrl_, parts_.truth);
  }

  // Control sample k: measure, check, control, log, integrate over the period. False: the run ends.
  bool sample(std::size_t k) {
    const double t = static_cast<double>(k) * cfg_.period;
    if ((k & 1023u) == 0) {  // long runs: interruptible, observable
      throw_if_interrupted();
      if (observer_) observer_->on_progress(t, cfg_.duration);
    }
    if (k > 0) measure(t);  // sample 0 was measured for reset()
    ref_.sample(t, parts_.r);
    if (const std::string why = plant_state_problem(parts_.truth, parts_.r, parts_.supervisor.safe(), cfg_, k, t);
        !why.empty()) {
      abort(t, why);
      return false;
    }
    const SampleOutcome o =
        parts_.sample(t, ctrl_, [&] { return timer_.update(ctrl_, t, cfg_.period, parts_.meas, parts_.r, parts_.u); });
    if (o.fault == SampleFault::Controller) {
      abort(t, std::string("controller '") + std::string(ctrl_.name()) + "': " + std::string(to_string(o.status)) +
                   " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")" +
                   fault_detail_suffix(ctrl_));
      return false;
    }
    if (o.fault == SampleFault::NonFiniteCommand) {
      abort(t, "non-finite command at t = " + std::to_string(t) + " s");
      return false;
    }
    if (o.safety)  // the safety valves switch for the integration from t on (Plant::set_safety)
      for (std::size_t j = 0; j < parts_.n; ++j)
        if (!plant_.set_safety(j, parts_.safety.positions()[j])) parts_.safety.refused(j);
    for (; next_snapshot_ < snapshots_.size() && snapshots_[next_snapshot_] <= k; ++next_snapshot_)
      if (snapshots_[next_snapshot_] == k) observer_->on_snapshot(k, t, ctrl_);
    if (!log(k, t, o.frozen)) return false;
    res_.steps = k + 1;
    if (k == steps_) return false;
    if (const std::string why = integrator_.advance(x_, t); !why.empty()) {
      abort(t, why);
      return false;
    }
    return true;
  }

  // The log row of sample k (every sample to the observer, every every_-th and the last to the log).
  bool log(std::size_t k, double t, bool frozen) {
    LogRow& row = parts_.row;
    parts_.fill_row(t, ctrl_, frozen);
    plant_.internals(x_, row.plant_internals());
    ctrl_.internals(row.controller_internals());
    if (!row.finite()) {
      abort(t, "non-finite controller or plant internal signal at t = " + std::to_string(t) + " s");
      return false;
    }
    if (per_sample_) observer_->on_sample(t, row.values().data(), parts_.supervisor);
    if (k % every_ == 0 || k == steps_) res_.log.append(row.values());
    return true;
  }

  const Plant& plant_;
  const Reference& ref_;
  Controller& ctrl_;
  const SimulationConfig& cfg_;
  SimObserver* observer_;
  const std::size_t steps_, every_;
  SimulationResult res_;
  State x_;
  LoopParts parts_;
  std::vector<double> p_true_;
  SensingChain sensing_;
  PlantIntegrator integrator_;
  UpdateTimer timer_;
  const std::vector<std::size_t> snapshots_;
  std::size_t next_snapshot_ = 0;
  const bool per_sample_;
};

}  // namespace

LogEstimate estimate_log(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg) {
  LogEstimate e;
  e.rows = logged_rows(control_steps(cfg), static_cast<std::size_t>(std::max(1, cfg.log_every)));
  e.cols = signal_names(plant, ctrl, cfg).size();
  e.bytes = static_cast<double>(e.rows) * static_cast<double>(e.cols) * sizeof(double);
  return e;
}

void check_log_budget(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg) {
  const LogEstimate e = estimate_log(plant, ctrl, cfg);
  const double limit = cfg.max_log_mib * 1048576.0;
  if (e.bytes <= limit) return;
  const auto size = [](double b) {
    return b >= 1073741824.0 ? fmt_g(b / 1073741824.0, 3) + " GiB" : fmt_g(b / 1048576.0, 3) + " MiB";
  };
  // The smallest log_every whose log fits: ceil(steps / every) + 1 <= max_rows.
  const double max_rows = std::floor(limit / (static_cast<double>(e.cols) * sizeof(double)));
  const double every = std::ceil(static_cast<double>(control_steps(cfg)) / (max_rows - 1.0));
  std::string how = "shorten simulation.duration or lengthen simulation.period";
  if (max_rows >= 2.0 && every <= 1e6)
    how = "raise simulation.log_every to " + std::to_string(static_cast<long>(every)) + " or more (or " + how + ")";
  throw InputError(
      "keys 'simulation.duration', 'simulation.period', 'simulation.log_every': the log of this run "
      "would take " +
      size(e.bytes) + " (" + std::to_string(e.rows) + " rows x " + std::to_string(e.cols) +
      " signals x 8 bytes; rows = duration / period / log_every = " + fmt_g(cfg.duration) + " / " + fmt_g(cfg.period) +
      " / " + std::to_string(cfg.log_every) + "), more than the limit of " + size(limit) +
      " (simulation.max_log_mib: " + fmt_g(cfg.max_log_mib) + "); " + how + ", or raise simulation.max_log_mib");
}

std::vector<std::string> signal_names(const Plant& plant, const Controller& ctrl, const SimulationConfig& cfg) {
  return log_signal_names(plant, ctrl, log_columns(plant, cfg));
}

SimulationResult simulate(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg,
                          SimObserver* observer) {
  validate(plant, ref, ctrl, cfg);
  check_log_budget(plant, ctrl, cfg);
  SimLoop loop(plant, ref, ctrl, cfg, observer);
  return loop.run();
}

}  // namespace pamctl
