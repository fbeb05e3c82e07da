#include "pamctl/sim/simulator.hpp"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"

namespace pamctl {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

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

std::string_view to_string(FaultType f) noexcept {
  switch (f) {
    case FaultType::EncoderDropout:
      return "encoder-dropout";
    case FaultType::EncoderStuck:
      return "encoder-stuck";
    case FaultType::ActuatorStuck:
      return "actuator-stuck";
    case FaultType::SupplyLoss:
      return "supply-loss";
    case FaultType::CommandLimit:
      return "command-limit";
  }
  return "unknown";
}

namespace {

struct Extras {
  bool meas = false, cmd = false, loop = false;
};

bool finite_range(const Plant& p) {
  for (std::size_t i = 0; i < p.input_size(); ++i)
    if (p.input_max(i) < 1e299 || p.input_min(i) > -1e299) return true;
  return false;
}

Extras extras(const Plant& plant, const SimulationConfig& cfg) {
  Extras x;
  x.meas = !cfg.sensors.ideal_joints() || !cfg.faults.empty();
  x.cmd = finite_range(plant) || cfg.actuator.torque_limit > 0.0 || cfg.actuator.dac_bits > 0 || !cfg.faults.empty();
  x.loop = x.cmd || x.meas;
  return x;
}

std::string fmt_t(double t) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4f s", t);
  return b;
}

std::string fmt_g(double v, int digits = 6) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::size_t control_steps(const SimulationConfig& cfg) {
  return static_cast<std::size_t>(std::llround(cfg.duration / cfg.period));
}

// Rows simulate() logs in a complete run of `steps` periods: samples 0, every, 2 every, ... and the last.
std::size_t logged_rows(std::size_t steps, std::size_t every) { return (steps + every - 1) / every + 1; }

// odeint::integrate_adaptive(stepper, system, x, t0, t0 + period, dt) step for step (the same
// steps, so the same results; the stepper is a copy, as integrate_adaptive takes it by value),
// with its work bounded: at most kMaxAdaptiveSteps accepted steps, 500 rejected tries in a row
// (odeint's own limit, which throws) and no retry of a rejected step below kMinAdaptiveStep
// periods. (Accepted steps may be shorter: the last one of a period can be one rounding unit.)
// Returns "" or what went wrong.
template <class Stepper, class System>
std::string integrate_period(Stepper stepper, System& system, State& x, double t0, double period, double dt) {
  constexpr double eps = std::numeric_limits<double>::epsilon();  // odeint's less_with_sign()
  constexpr std::size_t kMaxTries = 500;
  const double t1 = t0 + period, h_min = kMinAdaptiveStep * period;
  double t = t0;
  const auto trouble = [&](const std::string& what) {
    return "numerical trouble: the adaptive integrator (dopri5) " + what +
           " in the control period from t = " + fmt_t(t0) + " (at t = " + fmt_g(t, 10) + " s, step " + fmt_g(dt) +
           " s): simulation.abs_tol / simulation.rel_tol are too tight for this plant, or the state is "
           "not smooth (integrator: rk4 takes fixed steps)";
  };
  for (std::size_t steps = 0; t1 - t > eps; ++steps) {
    if (steps == kMaxAdaptiveSteps) return trouble("needed more than " + std::to_string(kMaxAdaptiveSteps) + " steps");
    if (t + dt - t1 > eps) dt = t1 - t;
    for (std::size_t tries = 1; stepper.try_step(system, x, t, dt) == odeint::fail; ++tries)
      if (tries == kMaxTries || dt < h_min)
        return trouble(dt < h_min ? "needed a step below " + fmt_g(h_min) + " s"
                                  : "found no acceptable step in " + std::to_string(kMaxTries) + " tries");
  }
  return "";
}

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
  std::vector<std::string> names = standard_signal_names(plant.dof(), plant.input_name());
  const Extras x = extras(plant, cfg);
  const std::size_t n = plant.dof();
  if (x.meas) {
    for (std::size_t i = 0; i < n; ++i) names.push_back("meas.q" + std::to_string(i + 1));
    for (std::size_t i = 0; i < n; ++i) names.push_back("meas.dq" + std::to_string(i + 1));
  }
  if (x.cmd)
    for (std::size_t i = 0; i < plant.input_size(); ++i)
      names.push_back("cmd." + plant.input_name() + std::to_string(i + 1));
  if (x.loop) {
    names.emplace_back("loop.frozen");
    names.emplace_back("loop.safe");
  }
  for (const auto& s : plant.internal_names()) names.push_back("plant." + s);
  for (const auto& s : ctrl.internal_names()) names.push_back("ctrl." + s);
  return names;
}

SimulationResult simulate(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg,
                          SimObserver* observer) {
  if (!(cfg.period > 0.0) || !(cfg.duration > 0.0) || cfg.substeps < 1)
    throw std::invalid_argument("simulate: period, duration and substeps must be > 0");
  const std::size_t n = plant.dof();
  if (ref.dof() != n || ctrl.dof() != n)
    throw std::invalid_argument("simulate: plant has " + std::to_string(n) + " joints, reference " +
                                std::to_string(ref.dof()) + ", controller " + std::to_string(ctrl.dof()));
  if (plant.input_size() != n)
    throw std::invalid_argument("simulate: controller output size must equal the plant input size");
  const SensorConfig& sc = cfg.sensors;
  const ActuatorConfig& ac = cfg.actuator;
  const SupervisorConfig& sv = cfg.supervisor;
  if (sc.encoder_counts < 0 || !(sc.noise_std >= 0.0) || sc.delay < 0 || !(sc.velocity_cutoff_hz > 0.0) ||
      !(sc.pressure_noise_std >= 0.0) || ac.dac_bits < 0 || ac.dac_bits > 31 || !(ac.torque_limit >= 0.0))
    throw std::invalid_argument("simulate: sensor/actuator settings out of range");
  if (sc.pressure && plant.pressure_count() == 0)
    throw std::invalid_argument("simulate: pressure sensors requested but the plant has no chamber pressures");
  for (const auto& f : cfg.faults)
    if (f.joint >= n)
      throw std::invalid_argument("simulate: fault on joint " + std::to_string(f.joint + 1) + " of " +
                                  std::to_string(n));

  check_log_budget(plant, ctrl, cfg);

  SimulationResult res;
  const Extras ex = extras(plant, cfg);
  res.log = SignalLog(signal_names(plant, ctrl, cfg));
  const auto steps = control_steps(cfg);
  const std::size_t every = static_cast<std::size_t>(std::max(1, cfg.log_every));
  res.log.reserve(steps / every + 2);

  State x(plant.state_size());
  plant.initial_state(x);
  Measurement truth(n), meas(n);
  const std::size_t np = sc.pressure ? plant.pressure_count() : 0;
  std::vector<double> ptrue(plant.pressure_count());
  if (np) meas.p = Eigen::VectorXd::Zero(idx(np));
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(idx(plant.input_size()));      // controller command
  Eigen::VectorXd u_act = Eigen::VectorXd::Zero(idx(plant.input_size()));  // what the plant receives
  std::vector<double> row(res.log.cols());
  const std::size_t plant_internals = plant.internal_names().size();
  std::vector<double> timing;
  constexpr std::size_t kMaxTimed = 1u << 20;  // the step-time median uses the first 2^20 updates
  timing.reserve(std::min(steps + 1, kMaxTimed));

  // Input range per actuator.
  std::vector<double> umin(n), umax(n), uneutral(n);
  for (std::size_t i = 0; i < n; ++i) {
    umin[i] = plant.input_min(i);
    umax[i] = plant.input_max(i);
    uneutral[i] = plant.neutral_input(i);
    if (ac.torque_limit > 0.0) {
      umin[i] = std::max(umin[i], uneutral[i] - ac.torque_limit);
      umax[i] = std::min(umax[i], uneutral[i] + ac.torque_limit);
    }
    if (ac.dac_bits > 0 && !(umax[i] < 1e299 && umin[i] > -1e299))
      throw std::invalid_argument("simulate: a D/A converter needs a finite input range (set actuator.torque_limit)");
  }
  const double dac_levels = ac.dac_bits > 0 ? std::ldexp(1.0, ac.dac_bits) - 1.0 : 0.0;

  // Measurement chain state.
  const std::size_t hist = static_cast<std::size_t>(sc.delay) + 1;
  std::vector<double> qh(hist * n), dqh(hist * n), ph(hist * ptrue.size());
  std::size_t head = 0;
  std::mt19937_64 rng(sc.noise_seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double lsb = sc.encoder_counts > 0 ? 2.0 * std::numbers::pi / static_cast<double>(sc.encoder_counts) : 0.0;
  const double vel_alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * sc.velocity_cutoff_hz * cfg.period);
  std::vector<double> q_prev(n, 0.0), dq_est(n, 0.0), stuck_value(n, 0.0);
  // Supervisor state.
  std::vector<double> last_read(n, 0.0), qd_at_change(n, 0.0), u_at_change(n, 0.0);
  std::vector<std::size_t> unchanged(n, 0), sat_run(n, 0), err_run(n, 0);
  const auto err_samples = static_cast<std::size_t>(std::ceil(sv.tracking_time / cfg.period));
  const auto stale_samples = static_cast<std::size_t>(std::ceil(sv.stale_time / cfg.period));
  const auto sat_samples = static_cast<std::size_t>(std::ceil(sv.saturation_time / cfg.period));
  const double stale_motion = std::max(4.0 * lsb, sv.stale_motion);
  bool safe = false, frozen = false;

  auto system = [&](const State& xs, State& dx, double t) {
    plant.derivative(t, xs, std::span<const double>(u_act.data(), static_cast<std::size_t>(u_act.size())), dx);
  };
  odeint::runge_kutta4<State> rk4;
  const auto dopri = odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(cfg.abs_tol, cfg.rel_tol);
  const double dt_adapt = cfg.period / static_cast<double>(cfg.substeps);  // first try of every period

  // Fills `meas` from the delayed, noisy, quantised truth at sample k (time t).
  auto sense = [&](std::size_t k, double t) {
    plant.joints(x, truth);
    if (!ptrue.empty()) plant.sense_pressures(x, ptrue.data());
    for (std::size_t i = 0; i < n; ++i) {
      qh[head * n + i] = truth.q[idx(i)];
      dqh[head * n + i] = truth.dq[idx(i)];
    }
    for (std::size_t i = 0; i < ptrue.size(); ++i) ph[head * ptrue.size() + i] = ptrue[i];
    if (k == 0)  // before the run the sensors have always read the initial state
      for (std::size_t h = 1; h < hist; ++h) {
        std::copy_n(qh.begin(), n, qh.begin() + static_cast<std::ptrdiff_t>(h * n));
        std::copy_n(dqh.begin(), n, dqh.begin() + static_cast<std::ptrdiff_t>(h * n));
        std::copy_n(ph.begin(), ptrue.size(), ph.begin() + static_cast<std::ptrdiff_t>(h * ptrue.size()));
      }
    const std::size_t src = (head + 1) % hist;  // sample k − delay (head itself when delay = 0)
    for (std::size_t i = 0; i < n; ++i) {
      double q = qh[src * n + i];
      if (sc.noise_std > 0.0) q += sc.noise_std * gauss(rng);
      if (lsb > 0.0) q = std::nearbyint(q / lsb) * lsb;
      for (const auto& f : cfg.faults) {
        if (f.joint != i || !f.active(t)) continue;
        if (f.type == FaultType::EncoderDropout) q = std::numeric_limits<double>::quiet_NaN();
        if (f.type == FaultType::EncoderStuck) q = std::isnan(f.value) ? stuck_value[i] : f.value;
      }
      if (std::isfinite(q)) stuck_value[i] = q;
      double dq = dqh[src * n + i];
      if (sc.velocity == VelocitySource::Difference) {
        if (k == 0) {
          dq_est[i] = dq;
        } else if (std::isfinite(q) && std::isfinite(q_prev[i])) {
          dq_est[i] += vel_alpha * ((q - q_prev[i]) / cfg.period - dq_est[i]);
        }
        dq = std::isfinite(q) ? dq_est[i] : std::numeric_limits<double>::quiet_NaN();
      } else if (!std::isfinite(q)) {
        dq = std::numeric_limits<double>::quiet_NaN();
      }
      q_prev[i] = std::isfinite(q) ? q : q_prev[i];
      meas.q[idx(i)] = q;
      meas.dq[idx(i)] = dq;
    }
    for (std::size_t i = 0; i < np; ++i) {
      double p = ph[src * ptrue.size() + i];
      if (sc.pressure_noise_std > 0.0) p += sc.pressure_noise_std * gauss(rng);
      meas.p[idx(i)] = p;
    }
    head = (head + 1) % hist;
  };

  const auto wall0 = std::chrono::steady_clock::now();
  auto abort = [&](double t, const std::string& why) {
    res.aborted = true;
    res.abort_time = t;
    res.abort_reason = why;
  };
  auto enter_fault = [&](double t, const std::string& why) {
    if (res.fault_reason.empty()) res.fault_reason = why + " at t = " + fmt_t(t);
    if (sv.safe_state && !safe) {
      safe = true;
      res.safe_state = true;
      res.safe_state_time = t;
    }
  };

  sense(0, 0.0);
  ref.sample(0.0, r);
  for (std::size_t i = 0; i < n; ++i) {
    last_read[i] = meas.q[idx(i)];
    qd_at_change[i] = r.q[idx(i)];
    u_at_change[i] = uneutral[i];
  }
  if (meas.q.allFinite() && meas.dq.allFinite())
    ctrl.reset(meas, r);
  else {
    Measurement m0(n);
    m0.q = truth.q;
    m0.dq = truth.dq;
    if (np) m0.p = meas.p;
    ctrl.reset(m0, r);
  }
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * cfg.period;
    if ((k & 1023u) == 0) {  // long runs: interruptible, observable
      throw_if_interrupted();
      if (observer) observer->on_progress(t, cfg.duration);
    }
    if (k > 0) sense(k, t);  // sample 0 was sensed for reset()
    ref.sample(t, r);
    // Plant-state checks: non-finite or divergent joint states end the run.
    for (std::size_t i = 0; i < n; ++i) {
      const double qi = truth.q[idx(i)], dqi = truth.dq[idx(i)];
      if (!std::isfinite(qi) || !std::isfinite(dqi)) {
        abort(t, "non-finite joint state q" + std::to_string(i + 1) + "/dq" + std::to_string(i + 1) +
                     " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")");
        break;
      }
      if (!safe && std::abs(qi - r.q[idx(i)]) > cfg.error_limit) {
        abort(t, "divergence: tracking error |e" + std::to_string(i + 1) +
                     "| = " + std::to_string(std::abs(qi - r.q[idx(i)])) + " rad exceeds error_limit " +
                     std::to_string(cfg.error_limit) + " rad at t = " + std::to_string(t) + " s (sample " +
                     std::to_string(k) + ")");
        break;
      }
      if (std::abs(qi) > cfg.divergence_limit || std::abs(dqi) > cfg.divergence_limit) {
        abort(t, "divergence: |q" + std::to_string(i + 1) + "| or |dq" + std::to_string(i + 1) + "| exceeds " +
                     std::to_string(cfg.divergence_limit) + " at t = " + std::to_string(t) + " s (sample " +
                     std::to_string(k) + ")");
        break;
      }
    }
    if (res.aborted) break;

    // Supervisor: measurement checks.
    bool fault_now = false;
    if (sv.enabled && !safe) {
      for (std::size_t i = 0; i < n && !safe; ++i) {
        const double q = meas.q[idx(i)], dq = meas.dq[idx(i)];
        auto J = [i] { return std::to_string(i + 1); };  // built only for a message
        if (!std::isfinite(q) || !std::isfinite(dq)) {
          enter_fault(t, "implausible measurement: joint " + J() + " reading is not finite (sensor dropout)");
          fault_now = true;
          continue;
        }
        if (k > 0 && std::abs(q - last_read[i]) > sv.max_velocity * cfg.period + 2.0 * lsb + 6.0 * sc.noise_std) {
          enter_fault(t, "implausible measurement: joint " + J() + " reading jumped by " +
                             std::to_string(std::abs(q - last_read[i])) + " rad in one period (limit " +
                             std::to_string(sv.max_velocity) + " rad/s)");
          fault_now = true;
        }
        // Stale: the reading has not changed for stale_time although the reference moved and
        // the controller answered with a clearly different command (a blocked arm whose
        // controller gives up looks the same and is reported by the tracking metrics instead).
        if (q != last_read[i]) {
          unchanged[i] = 0;
          qd_at_change[i] = r.q[idx(i)];
          u_at_change[i] = u_act[idx(i)];
        } else if (++unchanged[i] >= stale_samples && std::abs(r.q[idx(i)] - qd_at_change[i]) > stale_motion &&
                   std::abs(u_act[idx(i)] - u_at_change[i]) > sv.stale_command) {
          enter_fault(t, "stale measurement: joint " + J() + " reading unchanged for " + std::to_string(sv.stale_time) +
                             " s while the reference moved " + std::to_string(std::abs(r.q[idx(i)] - qd_at_change[i])) +
                             " rad and the command changed by " +
                             std::to_string(std::abs(u_act[idx(i)] - u_at_change[i])));
          fault_now = true;
        }
        // Deviation watchdog: the measured tracking error stays beyond tracking_limit.
        if (sv.tracking_limit > 0.0 && std::abs(q - r.q[idx(i)]) > sv.tracking_limit) {
          if (++err_run[i] >= err_samples) {
            enter_fault(t, "tracking watchdog: joint " + J() + " |e| > " + std::to_string(sv.tracking_limit) +
                               " rad for " + std::to_string(sv.tracking_time) + " s");
            fault_now = true;
          }
        } else {
          err_run[i] = 0;
        }
        last_read[i] = q;
      }
    }

    if (!safe) {
      const auto c0 = std::chrono::steady_clock::now();
      const ControlStatus st = ctrl.update(t, meas, r, u);
      const auto c1 = std::chrono::steady_clock::now();
      if (timing.size() < kMaxTimed) timing.push_back(std::chrono::duration<double, std::nano>(c1 - c0).count());
      if (st != ControlStatus::Ok) {
        abort(t, std::string("controller '") + std::string(ctrl.name()) + "': " + std::string(to_string(st)) +
                     " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")");
        break;
      }
      if (!u.allFinite()) {
        abort(t, "non-finite command at t = " + std::to_string(t) + " s");
        break;
      }
    }

    // Actuation: safe state, saturation, D/A, actuator faults. A persistent saturation found
    // here enters the safe state for this very sample (second pass).
    bool saturated = false;
    for (int pass = 0; pass < 2; ++pass) {
      const bool was_safe = safe;
      for (std::size_t i = 0; i < n; ++i) {
        const auto I = idx(i);
        double v = safe ? uneutral[i] : u[I];
        double lo = umin[i], hi = umax[i];
        for (const auto& f : cfg.faults)
          if (f.joint == i && f.type == FaultType::CommandLimit && f.active(t)) {
            lo = std::max(lo, uneutral[i] - std::abs(f.value));
            hi = std::min(hi, uneutral[i] + std::abs(f.value));
          }
        if (v < lo || v > hi) {
          if (!safe) {
            saturated = true;
            ++sat_run[i];
          }
          v = std::clamp(v, lo, hi);
        } else if (!safe) {
          sat_run[i] = 0;
        }
        if (dac_levels > 0.0) {
          const double span = umax[i] - umin[i];
          v = umin[i] + std::nearbyint((v - umin[i]) / span * dac_levels) * span / dac_levels;
        }
        for (const auto& f : cfg.faults)
          if (f.joint == i && f.type == FaultType::ActuatorStuck && f.active(t)) v = f.value;
        u_act[I] = v;
        if (sv.enabled && !safe && sat_samples > 0 && sat_run[i] >= sat_samples)
          enter_fault(t, "persistent saturation: joint " + std::to_string(i + 1) + " command saturated for " +
                             std::to_string(sv.saturation_time) + " s");
      }
      if (safe == was_safe) break;
    }
    if (saturated) ++res.saturated_samples;
    // Adaptation for the next update: frozen while saturated or faulted.
    frozen = safe || fault_now || (sv.freeze_on_saturation && saturated);
    ctrl.freeze_adaptation(frozen);
    if (frozen) ++res.frozen_samples;

    std::size_t c = 0;
    row[c++] = t;
    for (std::size_t i = 0; i < n; ++i) row[c++] = truth.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = truth.dq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.dq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.ddq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = truth.q[idx(i)] - r.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = ctrl.surface()[idx(i)];
    for (Eigen::Index i = 0; i < u_act.size(); ++i) row[c++] = u_act[i];
    const std::size_t meas_col = c;
    if (ex.meas) {
      for (std::size_t i = 0; i < n; ++i) row[c++] = meas.q[idx(i)];
      for (std::size_t i = 0; i < n; ++i) row[c++] = meas.dq[idx(i)];
    }
    const std::size_t meas_end = c;
    if (ex.cmd)
      for (Eigen::Index i = 0; i < u.size(); ++i) row[c++] = safe ? u_act[i] : u[i];
    if (ex.loop) {
      row[c++] = frozen ? 1.0 : 0.0;
      row[c++] = safe ? 1.0 : 0.0;
    }
    plant.internals(x, row.data() + c);
    ctrl.internals(row.data() + c + plant_internals);
    bool finite = true;
    for (std::size_t i = 0; i < row.size(); ++i)
      if (i < meas_col || i >= meas_end) finite = finite && std::isfinite(row[i]);
    if (!finite) {
      abort(t, "non-finite controller or plant internal signal at t = " + std::to_string(t) + " s");
      break;
    }
    if (k % every == 0 || k == steps) res.log.append(row);
    res.steps = k + 1;
    if (k == steps) break;

    if (cfg.integrator == Integrator::Rk4) {
      const double h = cfg.period / static_cast<double>(cfg.substeps);
      for (int s = 0; s < cfg.substeps; ++s) rk4.do_step(system, x, t + s * h, h);
    } else if (const std::string why = integrate_period(dopri, system, x, t, cfg.period, dt_adapt); !why.empty()) {
      abort(t, why);
      break;
    }
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (!timing.empty()) {
    auto mid = timing.begin() + static_cast<std::ptrdiff_t>(timing.size() / 2);
    std::nth_element(timing.begin(), mid, timing.end());
    res.controller_median_ns = *mid;
  }
  return res;
}

}  // namespace pamctl
