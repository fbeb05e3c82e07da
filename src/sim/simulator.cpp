#include "pamctl/sim/simulator.hpp"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <chrono>
#include <cmath>
#include <stdexcept>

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

std::vector<std::string> signal_names(const Plant& plant, const Controller& ctrl) {
  std::vector<std::string> names = standard_signal_names(plant.dof(), plant.input_name());
  for (const auto& s : ctrl.internal_names()) names.push_back("ctrl." + s);
  return names;
}

SimulationResult simulate(const Plant& plant, const Reference& ref, Controller& ctrl, const SimulationConfig& cfg) {
  if (!(cfg.period > 0.0) || !(cfg.duration > 0.0) || cfg.substeps < 1)
    throw std::invalid_argument("simulate: period, duration and substeps must be > 0");
  const std::size_t n = plant.dof();
  if (ref.dof() != n || ctrl.dof() != n)
    throw std::invalid_argument("simulate: plant has " + std::to_string(n) + " joints, reference " +
                                std::to_string(ref.dof()) + ", controller " + std::to_string(ctrl.dof()));
  if (plant.input_size() != n)
    throw std::invalid_argument("simulate: controller output size must equal the plant input size");

  SimulationResult res;
  res.log = SignalLog(signal_names(plant, ctrl));
  const auto steps = static_cast<std::size_t>(std::llround(cfg.duration / cfg.period));
  res.log.reserve(steps + 1);

  State x(plant.state_size());
  plant.initial_state(x);
  Measurement meas(n);
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(idx(plant.input_size()));
  std::vector<double> row(res.log.cols());
  std::vector<double> timing;
  timing.reserve(steps + 1);

  auto system = [&](const State& xs, State& dx, double t) {
    plant.derivative(t, xs, std::span<const double>(u.data(), static_cast<std::size_t>(u.size())), dx);
  };
  odeint::runge_kutta4<State> rk4;
  auto dopri = odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(cfg.abs_tol, cfg.rel_tol);
  double dt_adapt = cfg.period / static_cast<double>(cfg.substeps);

  plant.joints(x, meas);
  ref.sample(0.0, r);
  ctrl.reset(meas, r);

  const auto wall0 = std::chrono::steady_clock::now();
  auto abort = [&](double t, const std::string& why) {
    res.aborted = true;
    res.abort_time = t;
    res.abort_reason = why;
  };
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * cfg.period;
    plant.joints(x, meas);
    ref.sample(t, r);
    // Plant-state checks: non-finite or divergent joint states end the run.
    for (std::size_t i = 0; i < n; ++i) {
      const double qi = meas.q[idx(i)], dqi = meas.dq[idx(i)];
      if (!std::isfinite(qi) || !std::isfinite(dqi)) {
        abort(t, "non-finite joint state q" + std::to_string(i + 1) + "/dq" + std::to_string(i + 1) +
                     " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")");
        break;
      }
      if (std::abs(qi - r.q[idx(i)]) > cfg.error_limit) {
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

    const auto c0 = std::chrono::steady_clock::now();
    const ControlStatus st = ctrl.update(t, meas, r, u);
    const auto c1 = std::chrono::steady_clock::now();
    timing.push_back(std::chrono::duration<double, std::nano>(c1 - c0).count());
    if (st != ControlStatus::Ok) {
      abort(t, std::string("controller '") + std::string(ctrl.name()) + "': " + std::string(to_string(st)) +
                   " at t = " + std::to_string(t) + " s (sample " + std::to_string(k) + ")");
      break;
    }
    if (!u.allFinite()) {
      abort(t, "non-finite command at t = " + std::to_string(t) + " s");
      break;
    }

    std::size_t c = 0;
    row[c++] = t;
    for (std::size_t i = 0; i < n; ++i) row[c++] = meas.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = meas.dq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.dq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = r.ddq[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = meas.q[idx(i)] - r.q[idx(i)];
    for (std::size_t i = 0; i < n; ++i) row[c++] = ctrl.surface()[idx(i)];
    for (Eigen::Index i = 0; i < u.size(); ++i) row[c++] = u[i];
    ctrl.internals(row.data() + c);
    bool finite = true;
    for (double v : row) finite = finite && std::isfinite(v);
    if (!finite) {
      abort(t, "non-finite controller internal signal at t = " + std::to_string(t) + " s");
      break;
    }
    res.log.append(row);
    res.steps = k + 1;
    if (k == steps) break;

    if (cfg.integrator == Integrator::Rk4) {
      const double h = cfg.period / static_cast<double>(cfg.substeps);
      for (int s = 0; s < cfg.substeps; ++s) rk4.do_step(system, x, t + s * h, h);
    } else {
      odeint::integrate_adaptive(dopri, system, x, t, t + cfg.period, dt_adapt);
      dt_adapt = std::min(dt_adapt, cfg.period);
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
