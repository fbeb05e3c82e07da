#pragma once
// The plant between control samples (internal to src/: boost::odeint stays out of the public
// headers): the simulator's zero-order-hold integration over one period, shared with the sim
// hardware backend (src/hw/sim_hardware.cpp), which advances the same plant to wall-clock time.

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "pamctl/sim/simulator.hpp"

namespace pamctl::integration_detail {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

inline std::string fmt_t(double t) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4f s", t);
  return b;
}

inline std::string fmt_g(double v, int digits = 6) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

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

// The plant over one control period with its input held (zero-order hold): fixed-step RK4 with
// `substeps` steps, or dopri5 through integrate_period (a fresh copy of the stepper each period).
class PlantIntegrator {
 public:
  PlantIntegrator(const Plant& plant, const SimulationConfig& cfg, const Eigen::VectorXd& u)
      : cfg_(cfg),
        system_{&plant, &u},
        dopri_(odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(cfg.abs_tol, cfg.rel_tol)),
        dt_adapt_(cfg.period / static_cast<double>(cfg.substeps)) {}
  // From t to t + period; returns "" or what went wrong.
  std::string advance(State& x, double t) {
    if (cfg_.integrator == Integrator::Rk4) {
      const double h = cfg_.period / static_cast<double>(cfg_.substeps);
      for (int s = 0; s < cfg_.substeps; ++s) rk4_.do_step(system_, x, t + s * h, h);
      return {};
    }
    return integrate_period(dopri_, system_, x, t, cfg_.period, dt_adapt_);
  }
  /// From t to t + span for a span other than the period (a wall-clock plant: the time since
  /// the last read): RK4 with the period's step length rounded to fit (at least one step),
  /// dopri5 over the span. advance(x, t) stays the simulator's exact arithmetic.
  std::string advance_over(State& x, double t, double span) {
    if (!(span > 0.0)) return {};
    if (cfg_.integrator == Integrator::Rk4) {
      const double h0 = cfg_.period / static_cast<double>(cfg_.substeps);
      const long steps = std::max(1L, std::lround(span / h0));
      const double h = span / static_cast<double>(steps);
      for (long s = 0; s < steps; ++s) rk4_.do_step(system_, x, t + static_cast<double>(s) * h, h);
      return {};
    }
    return integrate_period(dopri_, system_, x, t, span, dt_adapt_);
  }

 private:
  struct System {
    const Plant* plant;
    const Eigen::VectorXd* u;
    void operator()(const State& xs, State& dx, double t) const {
      plant->derivative(t, xs, std::span<const double>(u->data(), static_cast<std::size_t>(u->size())), dx);
    }
  };
  const SimulationConfig& cfg_;
  System system_;
  odeint::runge_kutta4<State> rk4_;
  decltype(odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(1.0, 1.0)) dopri_;
  double dt_adapt_;  // the first try of every period
};

}  // namespace pamctl::integration_detail
