#include "pamctl/hw/rt_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/hw/clock.hpp"
#include "pamctl/hw/rt_settings.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/live/feed.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/loop/control_sample.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/velocity.hpp"
#include "pamctl/spsc_rows.hpp"

namespace pamctl::hw {

const char* to_string(OverrunPolicy p) noexcept { return p == OverrunPolicy::Skip ? "skip" : "catch-up"; }

const char* to_string(RtStop s) noexcept {
  switch (s) {
    case RtStop::Completed:
      return "completed";
    case RtStop::Interrupted:
      return "interrupted";
    case RtStop::ControllerFault:
      return "controller fault";
    case RtStop::HardwareError:
      return "hardware error";
  }
  return "?";
}

std::vector<std::string> rt_timing_names() { return {"rt.latency", "rt.compute", "rt.overrun", "rt.missing"}; }

std::vector<std::string> rt_log_names(const Plant& model, const Controller& ctrl, const SimulationConfig& cfg) {
  std::vector<std::string> names = log_signal_names(model, ctrl, log_columns(model, cfg));
  for (auto& t : rt_timing_names()) names.push_back(std::move(t));
  return names;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {  // nearest rank
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
  };
  p.p50 = at(0.5);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = v.back();
  return p;
}

namespace {

// The consumer side of the log ring: appends every row to the result's log and streams it to
// log.csv (if any), polling every 2 ms; drains the ring after done is set.
class LogWriter {
 public:
  LogWriter(SpscRows& ring, SignalLog& log, const std::filesystem::path& csv)
      : ring_(ring), log_(log), row_(ring.width()) {
    if (!csv.empty()) {
      f_ = std::fopen(csv.c_str(), "wb");
      if (!f_) throw std::runtime_error("cannot write " + csv.string());
    }
    buf_.reserve(kChunk + 4096);
    SignalLog::append_csv_header(buf_, log_.names());
    thread_ = std::thread([this] { run(); });
  }
  ~LogWriter() { finish(); }
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  /// Drains, flushes, closes; returns false on a write error.
  bool finish() {
    if (thread_.joinable()) {
      done_.store(true, std::memory_order_release);
      thread_.join();
      flush();
      if (f_ && std::fclose(f_) != 0) ok_ = false;
      f_ = nullptr;
    }
    return ok_;
  }

 private:
  static constexpr std::size_t kChunk = std::size_t{1} << 16;
  void flush() {
    if (f_ && !buf_.empty()) ok_ = ok_ && std::fwrite(buf_.data(), 1, buf_.size(), f_) == buf_.size();
    if (f_) std::fflush(f_);
    buf_.clear();
  }
  void drain() {
    while (ring_.try_pop(row_)) {
      log_.append(row_);
      if (f_) SignalLog::append_csv_row(buf_, row_);
      if (buf_.size() >= kChunk) flush();
    }
  }
  void run() {  // allocates nothing while the loop runs (row_, buf_ and the log are preallocated)
    while (!done_.load(std::memory_order_acquire)) {
      drain();
      flush();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    drain();  // everything pushed before done
  }

  SpscRows& ring_;
  SignalLog& log_;
  std::vector<double> row_;
  std::FILE* f_ = nullptr;
  std::string buf_;
  bool ok_ = true;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Deactivates (or reports the error to) the hardware on every way out of the loop, exceptions included.
struct HardwareStop {
  HardwareInterface& hw;
  bool error = false;
  ~HardwareStop() {
    if (error || hw.lifecycle() != Lifecycle::Active) {
      if (hw.lifecycle() != Lifecycle::Error) (void)hw.report_error();
    } else if (hw.deactivate() != CallbackReturn::Success) {
      (void)hw.report_error();
    }
  }
};

std::size_t required_state(const HardwareInterface& hw, std::size_t j, const char* q) {
  const std::string name = joint_interface(j, q);
  const std::size_t i = hw.state_index(name);
  if (i == HardwareInterface::npos) throw InputError("hardware: no state interface '" + name + "'");
  return i;
}

}  // namespace

RtResult run_rt_loop(HardwareInterface& hw, const Plant& model, const Reference& ref, Controller& ctrl,
                     const SimulationConfig& cfg, const RtOptions& opt) {
  if (!(cfg.period > 0.0) || !(cfg.duration > 0.0)) throw InputError("rt: period and duration must be > 0");
  const std::size_t n = model.dof();
  if (ref.dof() != n || ctrl.dof() != n || model.input_size() != n)
    throw InputError("rt: the plant, reference and controller disagree on the joint count");
  if (hw.lifecycle() == Lifecycle::Unconfigured && hw.configure() != CallbackReturn::Success)
    throw std::runtime_error("hardware: configure failed");
  if (hw.lifecycle() != Lifecycle::Inactive)
    throw std::runtime_error(std::string("hardware: cannot start from state ") + to_string(hw.lifecycle()));

  // Interfaces.
  const std::size_t np = cfg.sensors.pressure ? model.pressure_count() : 0;
  std::vector<std::size_t> pos(n), vel(n, HardwareInterface::npos), pres(np);
  for (std::size_t j = 0; j < n; ++j) {
    pos[j] = required_state(hw, j, "position");
    vel[j] = hw.state_index(joint_interface(j, "velocity"));
    if (vel[j] == HardwareInterface::npos && cfg.sensors.velocity == VelocitySource::True)
      throw InputError("sensors.velocity: 'true' needs a velocity state interface, and the hardware has no '" +
                       joint_interface(j, "velocity") + "' (choose difference, levant or kalman)");
  }
  for (std::size_t i = 0; i < np; ++i)
    pres[i] = required_state(hw, i / 2, i % 2 == 0 ? "pressure_agonist" : "pressure_antagonist");
  if (hw.command_interfaces().size() != model.input_size())
    throw InputError("hardware: " + std::to_string(hw.command_interfaces().size()) +
                     " command interfaces for a plant with " + std::to_string(model.input_size()) + " inputs");

  // The loop parts and their signals, all allocated here.
  RtResult res;
  Measurement meas(n), truth(n), rest(n), scratch(n);
  if (np) meas.p = Eigen::VectorXd::Zero(idx(np));
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(idx(n)), u_act = Eigen::VectorXd::Zero(idx(n));
  ActuationChain actuation = ActuationChain::for_plant(model, cfg.actuator, cfg.faults);
  VelocityEstimator velocity(n, cfg.sensors.velocity, cfg.sensors.velocity_cutoff_hz, cfg.period,
                             cfg.sensors.velocity_options());
  const SensingNoise sensing_noise = measure_sensing_noise(cfg.sensors, n, cfg.period);
  Supervisor supervisor(cfg.supervisor, cfg.period, actuation.neutral(), cfg.sensors.resolution(),
                        cfg.sensors.noise_std);
  const LogColumns columns = log_columns(model, cfg);
  LogRow row(model, ctrl, columns);
  std::vector<std::string> names = log_signal_names(model, ctrl, columns);
  const std::size_t base = names.size();
  for (auto& t : rt_timing_names()) names.push_back(std::move(t));
  std::vector<double> out_row(names.size(), 0.0), plant_internals(model.internal_names().size(), std::nan(""));
  const bool own_surface = ctrl.has_surface();
  const Eigen::VectorXd log_lambda =
      cfg.surface_lambda.size() == idx(n) ? cfg.surface_lambda : Eigen::VectorXd::Constant(idx(n), 2.0);
  Eigen::VectorXd log_s = Eigen::VectorXd::Zero(idx(n));
  auto loop_surface = [&](const Measurement& m) { log_s = (m.dq - r.dq) + log_lambda.cwiseProduct(m.q - r.q); };
  const auto steps = static_cast<std::size_t>(std::llround(cfg.duration / cfg.period));
  const std::size_t every = static_cast<std::size_t>(std::max(1, cfg.log_every));
  std::vector<double> latency(steps + 1), compute(steps + 1), ctrl_ns(steps + 1);
  std::size_t timed_updates = 0;
  // The live scope's side (allocated here, before the cycle).
  std::unique_ptr<live::ScopeStatus> live_status;
  if (opt.scope) live_status = std::make_unique<live::ScopeStatus>(opt.scope);
  SpscRows ring(names.size(), opt.ring_rows);
  res.log = SignalLog(names);
  res.log.reserve((steps + 1) / every + 2);
  const auto states = hw.states();
  auto commands = hw.commands();
  std::size_t missing = 0;  // joints whose reading is missing this sample (before the supervisor's hold)
  auto unpack = [&] {       // the state interfaces into the measurement
    missing = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (!std::isfinite(states[pos[j]])) ++missing;
      meas.q[idx(j)] = states[pos[j]];
      meas.dq[idx(j)] = vel[j] == HardwareInterface::npos ? 0.0 : states[vel[j]];
    }
    for (std::size_t i = 0; i < np; ++i) meas.p[idx(i)] = states[pres[i]];
    velocity.update(meas.q, meas.dq);
  };

  const auto wall0 = std::chrono::steady_clock::now();
  LogWriter writer(ring, res.log, opt.log_csv);
  RtSettings rt(opt, res.timing);
  if (hw.activate() != CallbackReturn::Success) throw std::runtime_error("hardware: activate failed");
  HardwareStop hw_stop{hw};

  // Sample 0: the reading every part starts from.
  const std::int64_t period_ns = std::llround(cfg.period * 1e9);
  const std::int64_t t0 = monotonic_ns();
  std::size_t k = 0, k_prev = 0, fault_k = 0;
  SampleOutcome fault_outcome;
  std::int64_t deadline = t0, last_read = t0;
  const auto stopping = [&] {
    return interrupt_requested() || (opt.stop && opt.stop->load(std::memory_order_relaxed));
  };
  if (hw.read(0.0, cfg.period) != ReturnType::Ok) {
    res.stop = RtStop::HardwareError;
  } else {
    unpack();
    ref.sample(0.0, r);
    supervisor.reset(meas, r);
    const bool have_truth = hw.ground_truth(truth, plant_internals);
    const Measurement& m0 = reset_measurement(meas, have_truth ? truth : rest, scratch);
    ctrl.set_sensing_noise(sensing_noise);
    ctrl.reset(m0, r);
    if (!own_surface) loop_surface(m0);
  }

  // The cycle: no allocation, lock, throw or I/O from here to the end of the loop.
  while (res.stop == RtStop::Completed) {
    if (opt.pace && k > 0) sleep_until_ns(deadline);
    const std::int64_t wake = monotonic_ns();
    // Sample 0 is not a wake-up (it follows the reset at once): latency 0.
    const double lat = opt.pace && k > 0 ? static_cast<double>(std::max<std::int64_t>(0, wake - deadline)) * 1e-9 : 0.0;
    if (stopping()) {
      res.stop = RtStop::Interrupted;
      break;
    }
    const double t = static_cast<double>(k) * cfg.period;
    const double dt = k == 0 ? cfg.period : static_cast<double>(k - k_prev) * cfg.period;
    if (k > 0) {
      const double t_read = opt.pace ? static_cast<double>(wake - t0) * 1e-9 : t;
      const double since = opt.pace ? static_cast<double>(wake - last_read) * 1e-9 : dt;
      last_read = wake;
      if (hw.read(t_read, since) != ReturnType::Ok) {
        res.stop = RtStop::HardwareError;
        break;
      }
      unpack();
    }
    ref.sample(t, r);
    const SampleOutcome o = control_sample(t, meas, r, supervisor, actuation, ctrl, u, u_act, [&]() noexcept {
      const std::int64_t c0 = monotonic_ns();
      const ControlStatus st = ctrl.update(t, dt, meas, r, u);
      ctrl_ns[timed_updates++] = static_cast<double>(monotonic_ns() - c0);
      return st;
    });
    if (o.fault != SampleFault::None) {
      res.stop = RtStop::ControllerFault;
      fault_outcome = o;
      fault_k = k;
      break;
    }
    if (o.updated && !own_surface) loop_surface(meas);
    for (std::size_t i = 0; i < n; ++i) commands[i] = u_act[idx(i)];
    if (hw.write(t, dt) != ReturnType::Ok) {
      res.stop = RtStop::HardwareError;
      break;
    }
    const bool logged = k % every == 0 || k == steps;
    if (logged) {
      if (!hw.ground_truth(truth, plant_internals)) {
        truth.q = meas.q;
        truth.dq = meas.dq;
      }
      row.fill(t, truth, r, own_surface ? ctrl.surface() : log_s, u_act, meas, u, o.frozen, supervisor.safe());
      std::copy(plant_internals.begin(), plant_internals.end(), row.plant_internals());
      ctrl.internals(row.controller_internals());
    }
    const std::int64_t end = monotonic_ns();
    const bool overrun = opt.pace && end > deadline + period_ns;
    const double comp = static_cast<double>(end - wake) * 1e-9;
    latency[res.timing.cycles] = lat;
    compute[res.timing.cycles] = comp;
    ++res.timing.cycles;
    if (overrun) ++res.timing.overruns;
    if (logged) {
      const auto v = row.values();
      std::copy(v.begin(), v.end(), out_row.begin());
      out_row[base] = lat;
      out_row[base + 1] = comp;
      out_row[base + 2] = overrun ? 1.0 : 0.0;
      out_row[base + 3] = static_cast<double>(missing);
      (void)ring.try_push(out_row);
      if (opt.scope) opt.scope->publish(out_row.data());
    }
    if (live_status) {
      if (k > 0 && opt.pace) live_status->add_latency(lat);
      live_status->end_cycle(supervisor, res.timing.overruns);
    }
    res.last_sample = k;
    if (k >= steps) break;
    k_prev = k;
    ++k;
    if (opt.pace && overrun && opt.overrun == OverrunPolicy::Skip) {
      // The first deadline still ahead; the ones passed are dropped.
      const std::int64_t late = monotonic_ns() - (t0 + static_cast<std::int64_t>(k) * period_ns);
      if (late > 0 && k < steps) {  // the last sample is always run
        const auto skip = std::min(static_cast<std::size_t>(late / period_ns) + 1, steps - k);
        res.timing.skipped_periods += skip;
        k += skip;
      }
    }
    deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
  }
  // Stop: the safe command, deactivate (or report the error), then the log.
  hw_stop.error = res.stop == RtStop::HardwareError;
  if (!hw_stop.error) (void)hw.write_safe_command(static_cast<double>(res.last_sample) * cfg.period);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.steps = res.timing.cycles;
  res.timing.dropped_rows = ring.dropped();
  if (!writer.finish()) throw std::runtime_error("error writing " + opt.log_csv.string());

  const double tk = static_cast<double>(fault_k) * cfg.period;
  if (res.stop == RtStop::ControllerFault)
    res.stop_reason = fault_outcome.fault == SampleFault::Controller
                          ? std::string("controller '") + std::string(ctrl.name()) +
                                "': " + std::string(to_string(fault_outcome.status)) + " at t = " + std::to_string(tk) +
                                " s (sample " + std::to_string(fault_k) + ")"
                          : "non-finite command at t = " + std::to_string(tk) + " s";
  else if (res.stop == RtStop::HardwareError)
    res.stop_reason = "hardware read/write failed at t = " + std::to_string(static_cast<double>(k) * cfg.period) +
                      " s" + (hw.last_error().empty() ? std::string() : ": " + std::string(hw.last_error()));
  else if (res.stop == RtStop::Interrupted)
    res.stop_reason = "interrupted at t = " + std::to_string(static_cast<double>(k) * cfg.period) + " s";
  latency.resize(res.timing.cycles);
  compute.resize(res.timing.cycles);
  res.timing.latency = percentiles(std::move(latency));
  res.timing.compute = percentiles(std::move(compute));
  ctrl_ns.resize(timed_updates);
  res.controller_median_ns = percentiles(std::move(ctrl_ns)).p50;
  report_supervisor(supervisor, res);
  res.hardware = hw.counters();
  return res;
}

std::string timing_json(const RtResult& r, const RtOptions& opt, double period, const std::string& backend) {
  nlohmann::ordered_json j;
  const auto pct = [](const Percentiles& p) {
    return nlohmann::ordered_json{
        {"p50_us", p.p50 * 1e6}, {"p99_us", p.p99 * 1e6}, {"p99_9_us", p.p999 * 1e6}, {"max_us", p.max * 1e6}};
  };
  j["stop"] = to_string(r.stop);
  if (!r.stop_reason.empty()) j["stop_reason"] = r.stop_reason;
  j["period_s"] = period;
  j["paced"] = opt.pace;
  j["cycles"] = r.timing.cycles;
  j["wake_up_latency"] = pct(r.timing.latency);
  auto c = pct(r.timing.compute);
  c.erase("p99_9_us");
  j["compute"] = c;
  j["overrun_policy"] = to_string(opt.overrun);
  j["overruns"] = r.timing.overruns;
  j["skipped_periods"] = r.timing.skipped_periods;
  j["dropped_log_rows"] = r.timing.dropped_rows;
  j["log_complete"] = r.timing.dropped_rows == 0;
  j["sched_fifo"] = {{"requested_priority", opt.priority}, {"granted", r.timing.fifo_granted}};
  j["mlockall"] = {{"requested", opt.lock_memory}, {"granted", r.timing.mlock_granted}};
  j["cpu_affinity"] = {{"requested_cpu", opt.cpu}, {"granted", r.timing.affinity_granted}};
  j["held_readings"] = r.held_samples;
  nlohmann::ordered_json h = nlohmann::ordered_json::object();
  h["backend"] = backend;
  for (const auto& c : r.hardware) h[c.name] = c.value;
  j["hardware"] = h;
  j["warnings"] = r.timing.warnings;
  return j.dump(2) + "\n";
}

}  // namespace pamctl::hw
