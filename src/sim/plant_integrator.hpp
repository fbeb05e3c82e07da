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

// Classical RK4, step for step odeint::runge_kutta4<State>'s arithmetic (the same stage sums
// with their zero terms, the same coefficients a·h, the same stage times t + c·h: the same
// results bit for bit, tests/sim/test_rk4_stiffness.cpp), written out so that a step can look
// at its stages: stiff() estimates |hλ| from them before the last stage is spent.
class Rk4 {
 public:
  explicit Rk4(std::size_t n) : k1_(n), k2_(n), k3_(n), k4_(n), xt_(n) {}
  template <class System>
  void step(System& f, State& x, double t, double h) {
    first_stages(f, x, t, h);
    last_stage(f, x, t, h);
  }
  // |hλ| of the step of length h just begun by first_stages(x, ...): k2 − k1 = f(x + h/2 k1) − f(x)
  // and k3 − k2 = f(x + h/2 k2) − f(x + h/2 k1) ≈ J (h/2)(k2 − k1), so along a state whose rate
  // changes by more than 1e-3 of itself over the half step, |hλ_i| ≈ 2 |k3_i − k2_i| / |k2_i − k1_i|
  // (Hairer and Wanner's stiffness detection, componentwise: the states have different units).
  // Only states whose half-step change (h/2)|k2_i − k1_i| exceeds 1e-5 |x_i| + 1e-12 count: a stiff
  // mode too small to matter (an unstable one grows until it counts) and a state at rest moved by
  // its neighbours only (k1_i = 0, a ratio of coupling terms) are left out.
  [[nodiscard]] double stiffness(const State& x, double h) const noexcept {
    // Without branches (which of the states count changes from period to period and the
    // branches were mispredicted): a state left out divides by 1 and is not selected; the same
    // quotients and the same maximum as `if (!ok) continue; rho = std::max(rho, 2 d2 / d1)`.
    double rho = 0.0;
    const std::size_t n = k1_.size();
    const double* __restrict k1 = k1_.data();
    const double* __restrict k2 = k2_.data();
    const double* __restrict k3 = k3_.data();
    const double* __restrict xs = x.data();
    for (std::size_t i = 0; i < n; ++i) {
      const double d1 = std::abs(k2[i] - k1[i]), d2 = std::abs(k3[i] - k2[i]);
      const bool ok =
          (d1 > 1e-3 * std::max(std::abs(k1[i]), std::abs(k2[i]))) & (0.5 * h * d1 > 1e-5 * std::abs(xs[i]) + 1e-12);
      const double r = 2.0 * d2 / (ok ? d1 : 1.0);
      rho = ok & (rho < r) ? r : rho;
    }
    return rho;
  }
  template <class System>
  void first_stages(System& f, const State& x, double t, double h) {
    f(x, k1_, t);
    stages_after_k1(f, x, t, h);
  }
  // A step from the same x and t as the stages just taken (their k1 = f(x, t) is kept).
  template <class System>
  void step_after_k1(System& f, State& x, double t, double h) {
    stages_after_k1(f, x, t, h);
    last_stage(f, x, t, h);
  }
  template <class System>
  void stages_after_k1(System& f, const State& x, double t, double h) {
    const std::size_t n = x.size();
    const double a = 0.5 * h, zero = 0.0 * h;  // odeint: a_ij · dt
    sum2(xt_.data(), x.data(), a, k1_.data(), n);
    f(xt_, k2_, t + 0.5 * h);
    sum3(xt_.data(), x.data(), zero, k1_.data(), a, k2_.data(), n);
    f(xt_, k3_, t + 0.5 * h);
  }
  template <class System>
  void last_stage(System& f, State& x, double t, double h) {
    const std::size_t n = x.size();
    const double zero = 0.0 * h, one = 1.0 * h;
    sum4(xt_.data(), x.data(), zero, k1_.data(), zero, k2_.data(), one, k3_.data(), n);
    f(xt_, k4_, t + 1.0 * h);
    const double b0 = (1.0 / 6.0) * h, b1 = (1.0 / 3.0) * h, b2 = (1.0 / 3.0) * h, b3 = (1.0 / 6.0) * h;
    sum5(x.data(), b0, k1_.data(), b1, k2_.data(), b2, k3_.data(), b3, k4_.data(), n);
  }

 private:
  // odeint's scale_sumN, t = 1·x + a1 k1 + …, left to right, through restrict pointers (the state,
  // the stages and the stage state are separate vectors), so the compiler vectorises them.
  static void sum2(double* __restrict t, const double* __restrict x, double a1, const double* __restrict k1,
                   std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) t[i] = 1.0 * x[i] + a1 * k1[i];
  }
  static void sum3(double* __restrict t, const double* __restrict x, double a1, const double* __restrict k1, double a2,
                   const double* __restrict k2, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) t[i] = 1.0 * x[i] + a1 * k1[i] + a2 * k2[i];
  }
  static void sum4(double* __restrict t, const double* __restrict x, double a1, const double* __restrict k1, double a2,
                   const double* __restrict k2, double a3, const double* __restrict k3, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) t[i] = 1.0 * x[i] + a1 * k1[i] + a2 * k2[i] + a3 * k3[i];
  }
  static void sum5(double* __restrict x, double b0, const double* __restrict k1, double b1, const double* __restrict k2,
                   double b2, const double* __restrict k3, double b3, const double* __restrict k4,
                   std::size_t n) noexcept {
    for (std::size_t i = 0; i < n; ++i) x[i] = 1.0 * x[i] + b0 * k1[i] + b1 * k2[i] + b2 * k3[i] + b3 * k4[i];
  }
  State k1_, k2_, k3_, k4_, xt_;
};

// RK4's stability bound on the negative real axis is |hλ| < 2.785: a step whose stages estimate
// more than kStiffLimit is retaken in substeps of |hλ| ≤ kStiffTarget each (estimated at the
// try's h: the same Jacobian, h/m).
constexpr double kStiffLimit = 2.5;
constexpr double kStiffTarget = 2.5;

// The plant over one control period with its input held (zero-order hold): fixed-step RK4 with
// `substeps` steps, or, with max_substeps above substeps, those steps retaken as up to
// max_substeps where the stages find the period stiff (Rk4::stiffness()); or dopri5 through
// integrate_period (a fresh copy of the stepper each period).
class PlantIntegrator {
 public:
  PlantIntegrator(const Plant& plant, const SimulationConfig& cfg, const Eigen::VectorXd& u)
      : cfg_(cfg),
        system_{&plant, &u},
        rk4_(plant.state_size()),
        dopri_(odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(cfg.abs_tol, cfg.rel_tol)),
        dt_adapt_(cfg.period / static_cast<double>(cfg.substeps)) {}
  // From t to t + period; returns "" or what went wrong.
  std::string advance(State& x, double t) {
    if (cfg_.integrator == Integrator::Rk4) {
      rk4_span(x, t, cfg_.period, cfg_.substeps);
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
      rk4_span(x, t, span, static_cast<int>(std::max(1L, std::lround(span / h0))));
      return {};
    }
    return integrate_period(dopri_, system_, x, t, span, dt_adapt_);
  }
  /// Periods (or spans) retaken in more substeps because they were stiff.
  [[nodiscard]] std::size_t stiff_periods() const noexcept { return stiff_periods_; }

 private:
  // `steps` RK4 steps over [t, t + span]; with cfg.max_substeps > steps, the first step's
  // stages decide whether the span is retaken in more.
  void rk4_span(State& x, double t, double span, int steps) {
    const double h = span / static_cast<double>(steps);
    int s = 0;
    if (cfg_.max_substeps > steps) {
      rk4_.first_stages(system_, x, t, h);
      const double rho = rk4_.stiffness(x, h);
      if (rho > kStiffLimit) {
        ++stiff_periods_;
        const double more = std::ceil(static_cast<double>(steps) * rho / kStiffTarget);  // rho may be huge
        steps = static_cast<int>(std::min(static_cast<double>(cfg_.max_substeps), more));
        const double hs = span / static_cast<double>(steps);
        rk4_.step_after_k1(system_, x, t, hs);  // k1 = f(x, t) is the try's
        for (int k = 1; k < steps; ++k) rk4_.step(system_, x, t + k * hs, hs);
        return;
      }
      rk4_.last_stage(system_, x, t, h);
      s = 1;
    }
    for (; s < steps; ++s) rk4_.step(system_, x, t + s * h, h);
  }
  struct System {
    const Plant* plant;
    const Eigen::VectorXd* u;
    void operator()(const State& xs, State& dx, double t) const {
      plant->derivative(t, xs, std::span<const double>(u->data(), static_cast<std::size_t>(u->size())), dx);
    }
  };
  const SimulationConfig& cfg_;
  System system_;
  Rk4 rk4_;
  decltype(odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(1.0, 1.0)) dopri_;
  double dt_adapt_;  // the first try of every period
  std::size_t stiff_periods_ = 0;
};

}  // namespace pamctl::integration_detail
