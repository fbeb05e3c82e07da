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
#include "plant_integrator.hpp"

namespace pamctl {

using integration_detail::fmt_g;
using integration_detail::PlantIntegrator;
using integration_detail::State;

std::vector<std::string> standard_signal_names(std::size_t n, const std::string& input) {
  std::vector<std::string> names{"t"};
  auto add = [&](const std::string& p, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) names.push_back(p + std::to_string(i + 1));
  };
  add("q", n);
  add("dq", n);
  add("qd", n);
  add("dqd", n);
  add("ddqd", n);
  add("e", n);
  add("s", n);
  add(input, n);
  return names;
}

std::size_t standard_column(const std::string& name, std::size_t dof, const std::string& input) {
  const auto names = standard_signal_names(dof, input);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i + 1;
  throw std::out_of_range("standard_column: '" + name + "' is not a standard signal");
}

namespace {

bool finite_range(const Plant& p) {
  for (std::size_t i = 0; i < p.input_size(); ++i)
    if (p.input_max(i) < 1e299 || p.input_min(i) > -1e299) return true;
  return false;
}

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
  explicit UpdateTimer(std::size_t updates) { ns_.reserve(std::min(updates, kMaxTimed)); }
  ControlStatus update(Controller& ctrl, double t, double dt, const Measurement& m, const ReferenceSample& r,
                       VecRef u) {
    const auto c0 = std::chrono::steady_clock::now();
    const ControlStatus st = ctrl.update(t, dt, m, r, u);
    const auto c1 = std::chrono::steady_clock::now();
    if (ns_.size() < kMaxTimed) ns_.push_back(std::chrono::duration<double, std::nano>(c1 - c0).count());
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
  std::vector<double> ns_;
};

}  // namespace

LogColumns log_columns(const Plant& plant, const SimulationConfig& cfg) {
  LogColumns x;
  x.meas = !cfg.sensors.ideal_joints() || !cfg.faults.empty();
  x.cmd = finite_range(plant) || cfg.actuator.torque_limit > 0.0 || cfg.actuator.dac_bits > 0 || !cfg.faults.empty();
  x.loop = x.cmd || x.meas;
  return x;
}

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

  const std::size_t n = plant.dof(), np = cfg.sensors.pressure ? plant.pressure_count() : 0;
  const auto steps = control_steps(cfg);
  const std::size_t every = static_cast<std::size_t>(std::max(1, cfg.log_every));
  SimulationResult res;
  res.log = SignalLog(signal_names(plant, ctrl, cfg));
  res.log.reserve(steps / every + 2);
  auto abort = [&](double t, const std::string& why) {
    res.aborted = true;
    res.abort_time = t;
    res.abort_reason = why;
  };

  // The parts and their signals, all allocated here.
  State x(plant.state_size());
  plant.initial_state(x);
  Measurement truth(n), meas(n);
  if (np) meas.p = Eigen::VectorXd::Zero(idx(np));
  std::vector<double> p_true(np);
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(idx(n));      // controller command
  Eigen::VectorXd u_act = Eigen::VectorXd::Zero(idx(n));  // what the plant receives
  ActuationChain actuation = ActuationChain::for_plant(plant, cfg.actuator, cfg.faults);
  SensingChain sensing(cfg.sensors, cfg.faults, n, np, cfg.period);
  // What the readings carry (for a noise-derived adaptation dead zone), measured on a test signal.
  const SensingNoise sensing_noise = measure_sensing_noise(cfg.sensors, n, cfg.period);
  Supervisor supervisor(cfg.supervisor, cfg.period, actuation.neutral(), cfg.sensors.resolution(),
                        cfg.sensors.noise_std);
  LogRow row(plant, ctrl, log_columns(plant, cfg));
  // The log's s columns: the law's own surface, or, for a law without one, the loop's
  // s = ė + λ e of the errors the law was given (the same arithmetic as compute_surface).
  const bool own_surface = ctrl.has_surface();
  const Eigen::VectorXd log_lambda =
      cfg.surface_lambda.size() == idx(n) ? cfg.surface_lambda : Eigen::VectorXd::Constant(idx(n), 2.0);
  Eigen::VectorXd log_s = Eigen::VectorXd::Zero(idx(n));
  auto loop_surface = [&](const Measurement& m) { log_s = (m.dq - r.dq) + log_lambda.cwiseProduct(m.q - r.q); };
  PlantIntegrator integrator(plant, cfg, u_act);
  UpdateTimer timer(steps + 1);
  auto measure = [&](double t) {  // the true state at t through the sensing chain
    plant.joints(x, truth);
    if (np) plant.sense_pressures(x, p_true.data());
    sensing.measure(t, truth, p_true, meas);
  };

  const std::vector<std::size_t> snapshots = observer ? observer->snapshot_samples() : std::vector<std::size_t>{};
  std::size_t next_snapshot = 0;
  const bool per_sample = observer && observer->wants_samples();
  const auto wall0 = std::chrono::steady_clock::now();
  measure(0.0);
  ref.sample(0.0, r);
  supervisor.reset(meas, r);
  {
    Measurement scratch(n);
    const Measurement& m0 = reset_measurement(meas, truth, scratch);
    ctrl.set_sensing_noise(sensing_noise);
    ctrl.reset(m0, r);
    if (!own_surface) loop_surface(m0);
  }
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * cfg.period;
    if ((k & 1023u) == 0) {  // long runs: interruptible, observable
      throw_if_interrupted();
      if (observer) observer->on_progress(t, cfg.duration);
    }
    if (k > 0) measure(t);  // sample 0 was measured for reset()
    ref.sample(t, r);
    if (const std::string why = plant_state_problem(truth, r, supervisor.safe(), cfg, k, t); !why.empty()) {
      abort(t, why);
      break;
    }

    const SampleOutcome o = control_sample(t, meas, r, supervisor, actuation, ctrl, u, u_act,
                                           [&] { return timer.update(ctrl, t, cfg.period, meas, r, u); });
    if (o.fault == SampleFault::Controller) {
      abort(t, std::string("controller '") + std::string(ctrl.name()) + "': " + std::string(to_string(o.status)) +
                   " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")");
      break;
    }
    if (o.fault == SampleFault::NonFiniteCommand) {
      abort(t, "non-finite command at t = " + std::to_string(t) + " s");
      break;
    }
    if (o.updated && !own_surface) loop_surface(meas);
    const bool frozen = o.frozen;
    for (; next_snapshot < snapshots.size() && snapshots[next_snapshot] <= k; ++next_snapshot)
      if (snapshots[next_snapshot] == k) observer->on_snapshot(k, t, ctrl);

    row.fill(t, truth, r, own_surface ? ctrl.surface() : log_s, u_act, meas, u, frozen, supervisor.safe());
    plant.internals(x, row.plant_internals());
    ctrl.internals(row.controller_internals());
    if (!row.finite()) {
      abort(t, "non-finite controller or plant internal signal at t = " + std::to_string(t) + " s");
      break;
    }
    if (per_sample) observer->on_sample(t, row.values().data(), supervisor);
    if (k % every == 0 || k == steps) res.log.append(row.values());
    res.steps = k + 1;
    if (k == steps) break;
    if (const std::string why = integrator.advance(x, t); !why.empty()) {
      abort(t, why);
      break;
    }
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.controller_median_ns = timer.median();
  report_supervisor(supervisor, res);
  return res;
}

}  // namespace pamctl
