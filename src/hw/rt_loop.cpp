#include "pamctl/hw/rt_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/fdi/summary_json.hpp"
#include "pamctl/hw/clock.hpp"
#include "pamctl/hw/rt_settings.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/live/feed.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/loop/control_sample.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/loop_parts.hpp"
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

std::vector<std::string> rt_log_names(const Plant& model, const Controller& ctrl, const LoopConfig& cfg) {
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

// The interfaces the loop reads and writes, by index (throws InputError for a missing one).
struct Interfaces {
  std::vector<std::size_t> pos, vel, pres;
};

Interfaces bind_interfaces(const HardwareInterface& hw, const Plant& model, const LoopConfig& cfg) {
  const std::size_t n = model.dof(), np = cfg.sensors.pressure ? model.pressure_count() : 0;
  Interfaces io{std::vector<std::size_t>(n), std::vector<std::size_t>(n, HardwareInterface::npos),
                std::vector<std::size_t>(np)};
  for (std::size_t j = 0; j < n; ++j) {
    io.pos[j] = required_state(hw, j, "position");
    io.vel[j] = hw.state_index(joint_interface(j, "velocity"));
    if (io.vel[j] == HardwareInterface::npos && cfg.sensors.velocity == VelocitySource::True)
      throw InputError("sensors.velocity: 'true' needs a velocity state interface, and the hardware has no '" +
                       joint_interface(j, "velocity") + "' (choose difference, levant or kalman)");
  }
  for (std::size_t i = 0; i < np; ++i)
    io.pres[i] = required_state(hw, i / 2, i % 2 == 0 ? "pressure_agonist" : "pressure_antagonist");
  if (hw.command_interfaces().size() != model.input_size())
    throw InputError("hardware: " + std::to_string(hw.command_interfaces().size()) +
                     " command interfaces for a plant with " + std::to_string(model.input_size()) + " inputs");
  return io;
}

// The checks before anything is allocated; configures the hardware (Unconfigured → Inactive).
void check_start(HardwareInterface& hw, const Plant& model, const Reference& ref, const Controller& ctrl,
                 const LoopConfig& cfg, double duration) {
  if (!(cfg.period > 0.0) || !(duration > 0.0)) throw InputError("rt: period and duration must be > 0");
  const std::size_t n = model.dof();
  if (ref.dof() != n || ctrl.dof() != n || model.input_size() != n)
    throw InputError("rt: the plant, reference and controller disagree on the joint count");
  if (hw.lifecycle() == Lifecycle::Unconfigured && hw.configure() != CallbackReturn::Success)
    throw std::runtime_error("hardware: configure failed");
  if (hw.lifecycle() != Lifecycle::Inactive)
    throw std::runtime_error(std::string("hardware: cannot start from state ") + to_string(hw.lifecycle()));
}

// One run of run_rt_loop(): the loop's parts (LoopParts, loop/loop_parts.hpp) with what the
// real-time loop adds (the interfaces, the velocity estimator, the clock, the timing arrays, the
// log row with its rt.* columns), all allocated in the constructor. start() is sample 0, cycle()
// one period; from start() to the end of the loop nothing allocates, locks, throws or does I/O.
class RtLoop {
 public:
  RtLoop(HardwareInterface& hw, const Plant& model, const Reference& ref, Controller& ctrl, const LoopConfig& cfg,
         double duration, const RtOptions& opt)
      : hw_(hw),
        ref_(ref),
        ctrl_(ctrl),
        cfg_(cfg),
        opt_(opt),
        steps_(static_cast<std::size_t>(std::llround(duration / cfg.period))),
        every_(static_cast<std::size_t>(std::max(1, cfg.log_every))),
        io_(bind_interfaces(hw, model, cfg)),
        parts_(model, ctrl, cfg),
        velocity_(parts_.n, cfg.sensors.velocity, cfg.sensors.velocity_cutoff_hz, cfg.period,
                  cfg.sensors.velocity_options()),
        rest_(parts_.n),
        names_(rt_log_names(model, ctrl, cfg)),
        base_(names_.size() - rt_timing_names().size()),
        out_row_(names_.size(), 0.0),
        plant_internals_(model.internal_names().size(), std::nan("")),
        latency_(steps_ + 1),
        compute_(steps_ + 1),
        ctrl_ns_(steps_ + 1),
        states_(hw.states()),
        commands_(hw.commands()),
        period_ns_(std::llround(cfg.period * 1e9)) {
    // The live scope's side (allocated here, before the cycle).
    if (opt.scope) live_status_ = std::make_unique<live::ScopeStatus>(opt.scope);
    // A safe action the backend cannot do (comedi without its safety-output keys) holds: said before the loop.
    const SafeAction x = first_unavailable(cfg.safe_action, cfg.fdi.enabled && cfg.fdi.act,
                                           [&](SafeAction a) { return hw.has_safety(a); });
    if (x != SafeAction::Hold)
      std::fprintf(stderr, "pamctl: warning: %s\n", res_.timing.warnings.emplace_back(unavailable_warning(x)).c_str());
    res_.log = SignalLog(names_);
    res_.log.reserve((steps_ + 1) / every_ + 2);
  }

  [[nodiscard]] const std::vector<std::string>& names() const noexcept { return names_; }
  RtResult& result() noexcept { return res_; }
  [[nodiscard]] bool running() const noexcept { return res_.stop == RtStop::Completed; }

  // Sample 0: the reading every part starts from (a missing reading: the hardware's truth, else at rest).
  void start() {
    t0_ = monotonic_ns();
    deadline_ = last_read_ = t0_;
    if (hw_.read(0.0, cfg_.period) != ReturnType::Ok) {
      res_.stop = RtStop::HardwareError;
      return;
    }
    unpack();
    ref_.sample(0.0, parts_.r);
    const bool have_truth = hw_.ground_truth(parts_.truth, plant_internals_);
    parts_.reset(ctrl_, have_truth ? parts_.truth : rest_);
  }

  // Cycle k: wake at its deadline, read, control, write, log. False when the loop ends (the last
  // sample, or a stop: res_.stop says which). The ring is the caller's (any try_push(row) type).
  template <class Ring>
  bool cycle(Ring& ring) {
    if (opt_.pace && k_ > 0) sleep_until_ns(deadline_);
    const std::int64_t wake = monotonic_ns();
    // Sample 0 is not a wake-up (it follows the reset at once): latency 0.
    const double lat =
        opt_.pace && k_ > 0 ? static_cast<double>(std::max<std::int64_t>(0, wake - deadline_)) * 1e-9 : 0.0;
    if (stopping()) {
      res_.stop = RtStop::Interrupted;
      return false;
    }
    const double t = static_cast<double>(k_) * cfg_.period;
    // The time since the last sample, skipped periods included: the controller's dt and the
    // hardware's period (controller.hpp; docs/realtime.md, Overrun).
    const double elapsed = k_ == 0 ? cfg_.period : static_cast<double>(k_ - k_prev_) * cfg_.period;
    if (k_ > 0 && !read(t, elapsed, wake)) return false;
    ref_.sample(t, parts_.r);
    const SampleOutcome o = control(t, elapsed);
    if (o.fault != SampleFault::None) {
      res_.stop = RtStop::ControllerFault;
      fault_outcome_ = o;
      fault_k_ = k_;
      return false;
    }
    for (std::size_t i = 0; i < parts_.n; ++i) commands_[i] = parts_.u_act[idx(i)];
    if (o.safety)  // the safety valves switch with this write (HardwareInterface::set_safety)
      for (std::size_t j = 0; j < parts_.n; ++j)
        if (!hw_.set_safety(j, parts_.safety.positions()[j])) parts_.safety.refused(j);
    if (hw_.write(t, elapsed) != ReturnType::Ok) {
      res_.stop = RtStop::HardwareError;
      return false;
    }
    const bool logged = k_ % every_ == 0 || k_ == steps_;
    if (logged) fill_row(t, o.frozen);
    const std::int64_t end = monotonic_ns();
    const bool overrun = opt_.pace && end > deadline_ + period_ns_;
    record(lat, static_cast<double>(end - wake) * 1e-9, overrun, logged, ring);
    res_.last_sample = k_;
    if (k_ >= steps_) return false;
    advance(overrun);
    return true;
  }

  // After the loop (may allocate): why it stopped, the timing percentiles, the supervisor's and
  // the hardware's account.
  void report() {
    const double tk = static_cast<double>(fault_k_) * cfg_.period;
    const std::string at = std::to_string(static_cast<double>(k_) * cfg_.period);
    if (res_.stop == RtStop::ControllerFault)
      res_.stop_reason = fault_outcome_.fault != SampleFault::Controller
                             ? "non-finite command at t = " + std::to_string(tk) + " s"
                             : std::string("controller '") + std::string(ctrl_.name()) +
                                   "': " + std::string(to_string(fault_outcome_.status)) +
                                   " at t = " + std::to_string(tk) + " s (sample " + std::to_string(fault_k_) + ")" +
                                   fault_detail_suffix(ctrl_);
    else if (res_.stop == RtStop::HardwareError)
      res_.stop_reason = "hardware read/write failed at t = " + at + " s" +
                         (hw_.last_error().empty() ? std::string() : ": " + std::string(hw_.last_error()));
    else if (res_.stop == RtStop::Interrupted)
      res_.stop_reason = "interrupted at t = " + at + " s";
    latency_.resize(res_.timing.cycles);
    compute_.resize(res_.timing.cycles);
    res_.timing.latency = percentiles(std::move(latency_));
    res_.timing.compute = percentiles(std::move(compute_));
    ctrl_ns_.resize(timed_updates_);
    res_.controller_median_ns = percentiles(std::move(ctrl_ns_)).p50;
    report_supervisor(parts_.supervisor, res_);
    res_.fault_reason += parts_.safety.words();
    report_diagnosis(parts_.diagnoser.get(), res_);
    res_.hardware = hw_.counters();
  }

 private:
  bool stopping() const noexcept {
    return interrupt_requested() || (opt_.stop && opt_.stop->load(std::memory_order_relaxed));
  }

  void unpack() noexcept {  // the state interfaces into the measurement
    Measurement& meas = parts_.meas;
    missing_ = 0;
    for (std::size_t j = 0; j < parts_.n; ++j) {
      if (!std::isfinite(states_[io_.pos[j]])) ++missing_;
      meas.q[idx(j)] = states_[io_.pos[j]];
      meas.dq[idx(j)] = io_.vel[j] == HardwareInterface::npos ? 0.0 : states_[io_.vel[j]];
    }
    for (std::size_t i = 0; i < parts_.np; ++i) meas.p[idx(i)] = states_[io_.pres[i]];
    velocity_.update(meas.q, meas.dq);
  }

  // The reading of sample k > 0: at the wall time since t0 (paced) or the sample's time.
  bool read(double t, double elapsed, std::int64_t wake) noexcept {
    const double t_read = parts_.read_time = opt_.pace ? static_cast<double>(wake - t0_) * 1e-9 : t;
    const double since = opt_.pace ? static_cast<double>(wake - last_read_) * 1e-9 : elapsed;
    last_read_ = wake;
    if (hw_.read(t_read, since) != ReturnType::Ok) {
      res_.stop = RtStop::HardwareError;
      return false;
    }
    unpack();
    return true;
  }

  // The shared sample (control_sample.hpp) with the controller's update timed.
  SampleOutcome control(double t, double dt) noexcept {
    return parts_.sample(t, ctrl_, [&]() noexcept {
      const std::int64_t c0 = monotonic_ns();
      const ControlStatus st = ctrl_.update(t, dt, parts_.meas, parts_.r, parts_.u);
      ctrl_ns_[timed_updates_++] = static_cast<double>(monotonic_ns() - c0);
      return st;
    });
  }

  // The log row: the hardware's ground truth when it has one (a simulated backend), else the readings.
  void fill_row(double t, bool frozen) noexcept {
    if (!hw_.ground_truth(parts_.truth, plant_internals_)) {
      parts_.truth.q = parts_.meas.q;
      parts_.truth.dq = parts_.meas.dq;
    }
    parts_.fill_row(t, ctrl_, frozen);
    std::copy(plant_internals_.begin(), plant_internals_.end(), parts_.row.plant_internals());
    ctrl_.internals(parts_.row.controller_internals());
  }

  // The cycle's timing, and a logged row with its rt.* columns into the ring and the live scope.
  template <class Ring>
  void record(double lat, double comp, bool overrun, bool logged, Ring& ring) {
    latency_[res_.timing.cycles] = lat;
    compute_[res_.timing.cycles] = comp;
    ++res_.timing.cycles;
    if (overrun) ++res_.timing.overruns;
    if (logged) {
      const auto v = parts_.row.values();
      std::copy(v.begin(), v.end(), out_row_.begin());
      out_row_[base_] = lat;
      out_row_[base_ + 1] = comp;
      out_row_[base_ + 2] = overrun ? 1.0 : 0.0;
      out_row_[base_ + 3] = static_cast<double>(missing_);
      (void)ring.try_push(out_row_);
      if (opt_.scope) opt_.scope->publish(out_row_.data());
    }
    if (live_status_) {
      if (k_ > 0 && opt_.pace) live_status_->add_latency(lat);
      live_status_->end_cycle(parts_.supervisor, res_.timing.overruns);
    }
  }

  // The next sample's index and deadline: k + 1, or, after an overrun under `skip`, the first
  // deadline still ahead (the ones passed are dropped and counted; the last sample is always run).
  void advance(bool overrun) noexcept {
    k_prev_ = k_;
    ++k_;
    if (opt_.pace && overrun && opt_.overrun == OverrunPolicy::Skip) {
      const std::int64_t late = monotonic_ns() - (t0_ + static_cast<std::int64_t>(k_) * period_ns_);
      if (late > 0 && k_ < steps_) {
        const auto skip = std::min(static_cast<std::size_t>(late / period_ns_) + 1, steps_ - k_);
        res_.timing.skipped_periods += skip;
        k_ += skip;
      }
    }
    deadline_ = t0_ + static_cast<std::int64_t>(k_) * period_ns_;
  }

  HardwareInterface& hw_;
  const Reference& ref_;
  Controller& ctrl_;
  const LoopConfig& cfg_;
  const RtOptions& opt_;
  const std::size_t steps_, every_;
  const Interfaces io_;
  LoopParts parts_;
  VelocityEstimator velocity_;
  const Measurement rest_;  // the reset's fallback without ground truth: at rest
  const std::vector<std::string> names_;
  const std::size_t base_;  // the first rt.* column
  std::vector<double> out_row_, plant_internals_;
  std::vector<double> latency_, compute_, ctrl_ns_;
  std::size_t timed_updates_ = 0;
  std::unique_ptr<live::ScopeStatus> live_status_;
  RtResult res_;
  const std::span<const double> states_;
  const std::span<double> commands_;
  std::size_t missing_ = 0;  // joints whose reading is missing this sample (before the supervisor's hold)
  const std::int64_t period_ns_;
  std::int64_t t0_ = 0, deadline_ = 0, last_read_ = 0;
  std::size_t k_ = 0, k_prev_ = 0, fault_k_ = 0;
  SampleOutcome fault_outcome_;
};

}  // namespace

RtResult run_rt_loop(HardwareInterface& hw, const Plant& model, const Reference& ref, Controller& ctrl,
                     const LoopConfig& cfg, double duration, const RtOptions& opt) {
  check_start(hw, model, ref, ctrl, cfg, duration);
  // The loop parts and their signals, all allocated here.
  RtLoop loop(hw, model, ref, ctrl, cfg, duration, opt);
  RtResult& res = loop.result();
  const std::vector<std::string>& names = loop.names();
  SpscRows ring(names.size(), opt.ring_rows);

  const auto wall0 = std::chrono::steady_clock::now();
  LogWriter writer(ring, res.log, opt.log_csv);
  RtSettings rt(opt, res.timing);
  if (hw.activate() != CallbackReturn::Success) throw std::runtime_error("hardware: activate failed");
  HardwareStop hw_stop{hw};

  loop.start();
  // The cycle: no allocation, lock, throw or I/O from here to the end of the loop.
  while (loop.running() && loop.cycle(ring)) {
  }
  // Stop: the safe command, deactivate (or report the error), then the log.
  hw_stop.error = res.stop == RtStop::HardwareError;
  if (!hw_stop.error) (void)hw.write_safe_command(static_cast<double>(res.last_sample) * cfg.period);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.steps = res.timing.cycles;
  res.timing.dropped_rows = ring.dropped();
  if (!writer.finish()) throw std::runtime_error("error writing " + opt.log_csv.string());
  loop.report();
  return std::move(res);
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
  if (r.fdi.enabled) j["fdi"] = fdi::summary_json(r.fdi);
  nlohmann::ordered_json h = nlohmann::ordered_json::object();
  h["backend"] = backend;
  for (const auto& c : r.hardware) h[c.name] = c.value;
  j["hardware"] = h;
  j["warnings"] = r.timing.warnings;
  return j.dump(2) + "\n";
}

}  // namespace pamctl::hw
