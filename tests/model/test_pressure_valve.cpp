// The PAM rig with proportional pressure regulators (valve.type pressure, docs/pam-pneumatics.md
// "Valve types"): the static map and its inverse, the first- and second-order step response, the
// dead band, the hysteresis band, volume changes of the muscles, the configuration checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/pam.hpp"

using namespace pamctl;

namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

constexpr double kAtm = 101325.0;

/// Pressure regulators on both joints; `heavy` makes the arm's inertia 1e9 kg m² (the joint is
/// blocked: the muscle volumes do not change), the initial pressures equal at `p0` gauge, q0 = 0.
PamRigConfig pressure_config(bool heavy, double p0 = 2.0e5) {
  PamRigConfig c;
  for (auto& j : c.joints) j.valve.type = ValveType::Pressure;
  if (heavy) c.arm.P1 = c.arm.P2 = 1.0e9;
  c.q0 = {0.0, 0.0};
  c.initial_mode = InitialPressure::Equal;
  c.initial_pressure = p0;
  return c;
}

/// Runs the plant from t0 to t1 with the command u(t) held over each `period`, Dopri5 at tight
/// tolerances; observe(t, x) after each period.
void run(const PamArmPlant& p, State& x, double t0, double t1, double period,
         const std::function<void(double, std::vector<double>&)>& command,
         const std::function<void(double, const State&)>& observe) {
  std::vector<double> u(p.input_size(), 5.0);
  auto sys = [&](const State& xs, State& dx, double t) { p.derivative(t, xs, u, dx); };
  auto stepper = odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(1e-9, 1e-11);
  double dt = 1e-5;
  const auto n = static_cast<long>(std::llround((t1 - t0) / period));
  for (long k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * period;
    command(t, u);
    odeint::integrate_adaptive(stepper, sys, x, t, t + period, dt);
    dt = std::min(dt, period);
    observe(t + period, x);
  }
}

double gauge(const PamArmPlant& p, const State& x, std::size_t j, bool ag) {
  const auto pr = p.pressures(x, j);
  return (ag ? pr.ag : pr.an) - kAtm;
}

}  // namespace

// ---- the static map -----------------------------------------------------------------------------

TEST(PressureValveMap, SetpointsFromVoltsAndBack) {
  ValveParams v;
  v.type = ValveType::Pressure;
  v.regulator.dead_band = 0.05;
  const double pr = 4.0e5;
  EXPECT_EQ(pam::regulator_range(v, 4.0e5), 4.0e5);
  v.regulator.pressure_range = 3.0e5;
  EXPECT_EQ(pam::regulator_range(v, 4.0e5), 3.0e5);

  // u_centre: both at p_range (0.5 − d)/(1 − d) (co-contraction); the ends: one at p_range, one at 0.
  auto s = pam::regulator_setpoints(v, pr, 5.0);
  EXPECT_NEAR(s.ag, pr * 0.45 / 0.95, 1e-9);
  EXPECT_NEAR(s.an, s.ag, 1e-9);
  s = pam::regulator_setpoints(v, pr, 10.0);
  EXPECT_NEAR(s.ag, pr, 1e-9);
  EXPECT_EQ(s.an, 0.0);
  s = pam::regulator_setpoints(v, pr, 0.0);
  EXPECT_EQ(s.ag, 0.0);
  EXPECT_NEAR(s.an, pr, 1e-9);
  // Inside the dead band (x < d) the agonist's setpoint is 0; beyond the range the command is clamped.
  EXPECT_EQ(pam::regulator_setpoints(v, pr, 0.4).ag, 0.0);
  EXPECT_EQ(pam::regulator_setpoints(v, pr, 0.5).ag, 0.0);
  EXPECT_GT(pam::regulator_setpoints(v, pr, 0.6).ag, 0.0);
  EXPECT_EQ(pam::regulator_setpoints(v, pr, 12.0).ag, pam::regulator_setpoints(v, pr, 10.0).ag);

  // ΔP(u) strictly increasing and continuous; the inverse gives the volts back.
  double last = -1e300;
  for (double u = 0.0; u <= 10.0 + 1e-12; u += 0.01) {
    const auto sp = pam::regulator_setpoints(v, pr, u);
    const double dp = sp.ag - sp.an;
    EXPECT_GT(dp, last) << u;
    if (last > -1e300) {
      EXPECT_LT(dp - last, 2.0 * pr / 0.95 * 0.01 + 1e-6) << u;  // slope ≤ 2 p_range/(1 − d)
    }
    last = dp;
    EXPECT_NEAR(pam::regulator_volts(v, pr, dp), u, 1e-9) << u;
  }
  // ΔP → volts → ΔP, over and beyond the range (clamped to ±p_range).
  for (double dp = -5.0e5; dp <= 5.0e5; dp += 1.0e3) {
    const double u = pam::regulator_volts(v, pr, dp);
    EXPECT_GE(u, 0.0);
    EXPECT_LE(u, 10.0);
    const auto sp = pam::regulator_setpoints(v, pr, u);
    EXPECT_NEAR(sp.ag - sp.an, std::clamp(dp, -pr, pr), 1e-6) << dp;
  }
  EXPECT_NEAR(pam::regulator_volts(v, pr, 0.0), 5.0, 1e-12);

  // invert: the antagonist gets x.
  ValveParams w = v;
  w.invert = true;
  const auto a = pam::regulator_setpoints(v, pr, 7.0), b = pam::regulator_setpoints(w, pr, 7.0);
  EXPECT_EQ(a.ag, b.an);
  EXPECT_EQ(a.an, b.ag);
  EXPECT_NEAR(pam::regulator_volts(w, pr, 1.0e5), 10.0 - pam::regulator_volts(v, pr, 1.0e5), 1e-9);
  // Another voltage range.
  ValveParams r = v;
  r.u_min = -10.0;
  r.u_centre = 0.0;
  r.u_max = 10.0;
  EXPECT_NEAR(pam::regulator_volts(r, pr, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(pam::regulator_setpoints(r, pr, 10.0).ag, pr, 1e-9);
  for (double dp = -pr; dp <= pr; dp += 2.5e4) {
    const auto sp = pam::regulator_setpoints(r, pr, pam::regulator_volts(r, pr, dp));
    EXPECT_NEAR(sp.ag - sp.an, dp, 1e-6);
  }
}

TEST(PressureValveMap, SmoothDeadZoneIsZeroInsideAndC1) {
  const double a = 1000.0, w = 200.0;
  EXPECT_EQ(pam::smooth_dead_zone(0.0, a, w), 0.0);
  EXPECT_EQ(pam::smooth_dead_zone(999.0, a, w), 0.0);
  EXPECT_EQ(pam::smooth_dead_zone(-1000.0, a, w), 0.0);
  EXPECT_NEAR(pam::smooth_dead_zone(1100.0, a, w), 100.0 * 100.0 / 400.0, 1e-12);
  EXPECT_NEAR(pam::smooth_dead_zone(5000.0, a, w), 5000.0 - 1000.0 - 100.0, 1e-12);
  EXPECT_NEAR(pam::smooth_dead_zone(-5000.0, a, w), -3900.0, 1e-12);
  // Continuous value and slope at the blend's end, slope within [0, 1] everywhere.
  const double h = 1e-4;
  for (double e = -2000.0; e <= 2000.0; e += 7.0) {
    const double s = (pam::smooth_dead_zone(e + h, a, w) - pam::smooth_dead_zone(e - h, a, w)) / (2 * h);
    EXPECT_GE(s, -1e-6);
    EXPECT_LE(s, 1.0 + 1e-6);
  }
  EXPECT_NEAR(pam::smooth_dead_zone(a + w + h, a, w) - pam::smooth_dead_zone(a + w - h, a, w), 2 * h, 1e-9);
  // w = 0: the plain dead zone.
  EXPECT_EQ(pam::smooth_dead_zone(1500.0, a, 0.0), 500.0);
}

// ---- step responses -----------------------------------------------------------------------------

TEST(PressureValveStep, FirstOrderReaches63PercentAtTau) {
  for (const double tau : {0.01, 0.03}) {
    auto c = pressure_config(true);
    for (auto& j : c.joints) {
      j.valve.regulator.time_constant = tau;
      j.valve.regulator.dead_band = 0.0;
      j.valve.regulator.hysteresis = 0.0;
      j.valve.regulator.blend = 0.0;
    }
    const PamArmPlant p(c);
    State x(p.state_size());
    p.initial_state(x);
    EXPECT_NEAR(gauge(p, x, 0, true), 2.0e5, 1e-9);
    // At u_centre both setpoints are 2 bar = the initial pressures: nothing moves.
    State dx(p.state_size());
    p.derivative(0.0, x, std::vector<double>{5.0, 5.0}, dx);
    EXPECT_EQ(dx[p.offset(0)], 0.0);
    EXPECT_EQ(dx[p.offset(0) + 1], 0.0);
    // Step to u_max: agonist 2 → 4 bar, antagonist 2 → 0 bar.
    double at_tau_ag = 0, at_tau_an = 0, at_5tau = 0;
    run(
        p, x, 0.0, 5.0 * tau, tau / 100.0,
        [](double, std::vector<double>& u) {
          u = {10.0, 10.0};
        },
        [&](double t, const State& s) {
          if (std::abs(t - tau) < 1e-9) {
            at_tau_ag = gauge(p, s, 0, true);
            at_tau_an = gauge(p, s, 0, false);
          }
          at_5tau = gauge(p, s, 0, true);
        });
    const double f = 1.0 - std::exp(-1.0);  // 0.632
    EXPECT_NEAR((at_tau_ag - 2.0e5) / 2.0e5, f, 2e-3) << tau;
    EXPECT_NEAR((2.0e5 - at_tau_an) / 2.0e5, f, 2e-3) << tau;
    EXPECT_NEAR((at_5tau - 2.0e5) / 2.0e5, 1.0 - std::exp(-5.0), 2e-3) << tau;
    EXPECT_LT(std::abs(x[0]), 1e-6);  // the blocked joint did not move
  }
}

TEST(PressureValveStep, DefaultBandAndBlendShiftTheFinalValueByHalfTheBand) {
  auto c = pressure_config(true);
  for (auto& j : c.joints) j.valve.regulator.dead_band = 0.0;
  const PamArmPlant p(c);
  const auto& g = c.joints[0].valve.regulator;
  const double pr = 4.0e5, half = 0.5 * g.hysteresis * pr, w = g.blend * pr, tau = g.time_constant;
  State x(p.state_size());
  p.initial_state(x);
  double at_tau = 0, last = 0;
  run(
      p, x, 0.0, 20.0 * tau, tau / 100.0,
      [](double, std::vector<double>& u) {
        u = {10.0, 10.0};
      },
      [&](double t, const State& s) {
        if (std::abs(t - tau) < 1e-9) at_tau = gauge(p, s, 0, true);
        last = gauge(p, s, 0, true);
      });
  // Linear part of the dead zone: Ṗ = (P_set − h/2 − w/2 − P)/τ1 → 63 % of (2 bar − h/2 − w/2) at τ1.
  EXPECT_NEAR((at_tau - 2.0e5) / (2.0e5 - half - 0.5 * w), 1.0 - std::exp(-1.0), 2e-3);
  // Final: within the blend above the band's edge P_set − h/2 (approached as 2 w τ1 / t).
  EXPECT_LT(last, pr - half);
  EXPECT_GT(last, pr - half - w);
}

TEST(PressureValveStep, SecondOrderHasTwoLagsAndStartsFlat) {
  const double t1 = 0.02, t2 = 0.008;
  auto c = pressure_config(true);
  for (auto& j : c.joints) {
    auto& g = j.valve.regulator;
    g.order = 2;
    g.time_constant = t1;
    g.command_time_constant = t2;
    g.dead_band = 0.0;
    g.hysteresis = 0.0;
    g.blend = 0.0;
  }
  const PamArmPlant p(c);
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  EXPECT_NEAR(x[p.offset(0) + 2], 0.5, 1e-12);  // ξ0: the command of the initial pressures
  // Right after the step only ξ moves.
  p.derivative(0.0, x, std::vector<double>{10.0, 10.0}, dx);
  EXPECT_EQ(dx[p.offset(0)], 0.0);
  EXPECT_NEAR(dx[p.offset(0) + 2], 0.5 / t2, 1e-9);
  double max_err = 0.0, at_t1 = 0.0;
  run(
      p, x, 0.0, 0.15, 1e-4,
      [](double, std::vector<double>& u) {
        u = {10.0, 10.0};
      },
      [&](double t, const State& s) {
        // Two real poles: y = 1 − (τ1 e^{−t/τ1} − τ2 e^{−t/τ2})/(τ1 − τ2).
        const double y = 1.0 - (t1 * std::exp(-t / t1) - t2 * std::exp(-t / t2)) / (t1 - t2);
        const double meas = (gauge(p, s, 0, true) - 2.0e5) / 2.0e5;
        max_err = std::max(max_err, std::abs(meas - y));
        if (std::abs(t - t1) < 1e-9) at_t1 = meas;
      });
  EXPECT_LT(max_err, 1e-4);
  EXPECT_LT(at_t1, 0.5);  // slower than first order (0.632 at τ1)
  EXPECT_NEAR(x[p.offset(0) + 2], 1.0, 1e-6);
}

// ---- dead band and hysteresis ---------------------------------------------------------------------

TEST(PressureValveBand, DeadBandHoldsTheOutputAtZero) {
  auto c = pressure_config(true, 0.0);  // both muscles at atmospheric pressure
  for (auto& j : c.joints) j.valve.regulator.dead_band = 0.05;
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  // Ramp the command 0 → 0.45 V (x up to 0.045 < d = 0.05) over 1 s: the agonist stays at 0.
  double max_ag = 0.0;
  run(
      p, x, 0.0, 1.0, 1e-3,
      [](double t, std::vector<double>& u) {
        u = {0.45 * t, 0.45 * t};
      },
      [&](double, const State& s) { max_ag = std::max(max_ag, std::abs(gauge(p, s, 0, true))); });
  EXPECT_LT(max_ag, 1.0);                   // [Pa]
  EXPECT_GT(gauge(p, x, 0, false), 3.5e5);  // the antagonist filled meanwhile
  // Above the dead band the agonist rises: x = 0.3 → p_range (0.3 − 0.05)/0.95.
  run(
      p, x, 1.0, 1.5, 1e-3,
      [](double, std::vector<double>& u) {
        u = {3.0, 3.0};
      },
      [](double, const State&) {});
  const auto& g = c.joints[0].valve.regulator;
  EXPECT_NEAR(gauge(p, x, 0, true), 4.0e5 * 0.25 / 0.95 - 0.5 * g.hysteresis * 4.0e5, g.blend * 4.0e5);
}

TEST(PressureValveBand, RampsUpAndDownDifferByTheBandAndTheOutputStaysPutInside) {
  auto c = pressure_config(true);
  const double h_frac = 0.01;  // 4 kPa band
  for (auto& j : c.joints) {
    j.valve.regulator.dead_band = 0.0;
    j.valve.regulator.hysteresis = h_frac;
  }
  const PamArmPlant p(c);
  const auto& g = c.joints[0].valve.regulator;
  const double pr = 4.0e5, h = h_frac * pr, w = g.blend * pr, tau = g.time_constant;
  // Command: 5 V (2 bar) → 7.5 V (3 bar) over 10 s, hold 1 s, back to 5 V over 10 s.
  // Setpoint rate r = 1e4 Pa/s: each branch also lags by r τ1 = 200 Pa.
  auto volts = [](double t) {
    if (t < 10.0) return 5.0 + 0.25 * t;
    if (t < 11.0) return 7.5;
    return 7.5 - 0.25 * (t - 11.0);
  };
  auto setpoint = [&](double t) { return pr * (volts(t) / 10.0); };
  State x(p.state_size());
  p.initial_state(x);
  std::array<double, 4> up{}, down{};  // agonist gauge pressure at setpoints 2.2, 2.4, 2.6, 2.8 bar
  std::array<int, 4> n_up{}, n_down{};
  double held_start = 0, held_end = 0;
  run(
      p, x, 0.0, 21.0, 1e-3,
      [&](double t, std::vector<double>& u) {
        const double v = volts(t + 0.5e-3);  // mid-period
        u = {v, v};
      },
      [&](double t, const State& s) {
        const double pa = gauge(p, s, 0, true);
        for (std::size_t i = 0; i < 4; ++i) {
          const double level = 2.2e5 + 0.2e5 * static_cast<double>(i);
          if (t < 10.0 && std::abs(t - (level - 2.0e5) / 1.0e4) < 0.5e-3) up[i] = pa, ++n_up[i];
          if (t > 11.0 && std::abs(t - (11.0 + (3.0e5 - level) / 1.0e4)) < 0.5e-3) down[i] = pa, ++n_down[i];
        }
        // Down branch: the setpoint falls from 3 bar by 0.15 h … 0.85 h: inside the band.
        if (std::abs(t - (11.0 + 0.15 * h / 1.0e4)) < 0.5e-3) held_start = pa;
        if (std::abs(t - (11.0 + 0.85 * h / 1.0e4)) < 0.5e-3) held_end = pa;
      });
  for (std::size_t i = 0; i < 4; ++i) {
    ASSERT_EQ(n_up[i], 1) << i;
    ASSERT_EQ(n_down[i], 1) << i;
  }
  const double lag = 1.0e4 * tau;
  for (std::size_t i = 0; i < 4; ++i) {
    const double level = 2.2e5 + 0.2e5 * static_cast<double>(i);
    // Up: below the setpoint by h/2 + w/2 + r τ1; down: above by as much.
    EXPECT_NEAR(up[i], level - 0.5 * h - 0.5 * w - lag, 0.02 * h) << i;
    EXPECT_NEAR(down[i], level + 0.5 * h + 0.5 * w + lag, 0.02 * h) << i;
    EXPECT_NEAR(down[i] - up[i], h + w + 2.0 * lag, 0.04 * h) << i;
  }
  // Within the band the output does not move.
  EXPECT_NEAR(held_end, held_start, 1e-3 * h);
  EXPECT_GT(held_start, setpoint(11.0) - 0.5 * h - w);  // it is where the up ramp left it
  (void)setpoint;
}

// ---- volume changes ---------------------------------------------------------------------------------

TEST(PressureValveVolume, InsideTheBandTheChamberIsClosed) {
  // A wide band (0.2 of 4 bar = ±40 kPa) and a torque pulse that moves the free joint: the
  // regulators stay inside the band, so each chamber is closed: P V^n = const.
  auto c = pressure_config(false);
  c.arm = TwoLinkParams{0.05, 0.1, 0.25, false, 9.81};  // the rig's arm
  for (auto& j : c.joints) {
    j.valve.regulator.hysteresis = 0.2;
    j.valve.regulator.dead_band = 0.0;
  }
  c.joints[0].hysteresis.enabled = false;
  c.joints[1].hysteresis.enabled = false;
  c.disturbances = {TorquePulse{0, 0.0, 0.1, 1.0}};
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  const double n = c.polytropic_index;
  const auto v0 = p.volumes(x, 0);
  const double c_ag = p.pressures(x, 0).ag * std::pow(v0.ag, n), c_an = p.pressures(x, 0).an * std::pow(v0.an, n);
  double max_dev = 0.0, max_q = 0.0, max_dp = 0.0;
  run(
      p, x, 0.0, 0.5, 1e-3,
      [](double, std::vector<double>& u) {
        u = {5.0, 5.0};
      },
      [&](double, const State& s) {
        const auto v = p.volumes(s, 0);
        const auto pr = p.pressures(s, 0);
        max_dev = std::max({max_dev, std::abs(pr.ag * std::pow(v.ag, n) / c_ag - 1.0),
                            std::abs(pr.an * std::pow(v.an, n) / c_an - 1.0)});
        max_q = std::max(max_q, std::abs(s[0]));
        max_dp = std::max(max_dp, std::abs(pr.ag - kAtm - 2.0e5));
      });
  EXPECT_GT(max_q, 0.01);    // the joint moved …
  EXPECT_GT(max_dp, 1.0e3);  // … and changed the pressures by compression, not by the regulator
  EXPECT_LT(max_dp, 4.0e4);
  EXPECT_LT(max_dev, 1e-6);
}

TEST(PressureValveVolume, TheRegulatorCompensatesVolumeChanges) {
  // Default band; a torque pulse swings the free joint. The pressures stay near their setpoints
  // while the volumes change and return into the band once the joint stops.
  auto c = pressure_config(false);
  c.arm = TwoLinkParams{0.05, 0.1, 0.25, false, 9.81};
  c.disturbances = {TorquePulse{0, 0.1, 0.2, 1.0}};
  const PamArmPlant p(c);
  const auto& g = c.joints[0].valve.regulator;
  const double pr = 4.0e5, half = 0.5 * g.hysteresis * pr, w = g.blend * pr;
  State x(p.state_size());
  p.initial_state(x);
  const double set = pr * (0.5 - g.dead_band) / (1.0 - g.dead_band);  // u_centre
  double max_err = 0.0, max_q = 0.0;
  run(
      p, x, 0.0, 5.0, 1e-3,
      [](double, std::vector<double>& u) {
        u = {5.0, 5.0};
      },
      [&](double, const State& s) {
        for (std::size_t j = 0; j < 2; ++j)
          for (const bool ag : {true, false}) max_err = std::max(max_err, std::abs(gauge(p, s, j, ag) - set));
        max_q = std::max(max_q, std::abs(s[0]));
        for (double v : s) ASSERT_TRUE(std::isfinite(v));
      });
  EXPECT_GT(max_q, 0.05);
  // The initial pressures (2 bar) are off the u_centre setpoint by 2 bar·d/(1 − d) ≈ 2 kPa, and
  // the motion adds about τ1 n P |V̇|/V (measured: 2.6 kPa at most for a 0.086 rad swing).
  EXPECT_LT(max_err, 5.0e3);
  for (std::size_t j = 0; j < 2; ++j)
    for (const bool ag : {true, false}) EXPECT_LT(std::abs(gauge(p, x, j, ag) - set), half + w) << j << ag;
  EXPECT_LT(std::abs(x[2]), 5e-3);  // nearly at rest again (the pair's passive stiffness is low)
}

TEST(PressureValvePlant, DerivativeAllocatesNothingAndSupplyCapsTheSetpoint) {
  auto c = pressure_config(true);
  for (auto& j : c.joints) j.valve.regulator.order = 2;
  c.supply_schedule = {{0.0, 0.1}, {4.0e5, 1.0e5}};  // 4 → 1 bar
  const PamArmPlant p(c);
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  const std::vector<double> u{9.0, 1.0};
  std::size_t allocs = 0;
  {
    pamctl::testing::AllocationCounter counter;
    for (int i = 0; i < 100; ++i) p.derivative(0.001 * i, x, u, dx);
    allocs = counter.count();
  }
  EXPECT_EQ(allocs, 0u);
  // After the drop the setpoints are capped at 1 bar: the agonist falls from 2 bar towards it.
  x[p.offset(0) + 2] = 1.0;  // ξ at full command
  p.derivative(1.0, x, u, dx);
  const auto& g = c.joints[0].valve.regulator;
  const double e = 1.0e5 - 2.0e5;
  EXPECT_NEAR(dx[p.offset(0)], pam::smooth_dead_zone(e, 0.5 * g.hysteresis * 4e5, g.blend * 4e5) / g.time_constant,
              1e-6);
}

// ---- configuration --------------------------------------------------------------------------------

TEST(PressureValveConfig, BadValuesThrowNamingTheField) {
  auto expect_field = [](const std::function<void(PamRigConfig&)>& edit, const std::string& field) {
    PamRigConfig c;
    for (auto& j : c.joints) j.valve.type = ValveType::Pressure;
    edit(c);
    try {
      const PamArmPlant p(c);
      ADD_FAILURE() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_field([](PamRigConfig& c) { c.joints[0].valve.regulator.order = 3; }, "joints[0].valve.order");
  expect_field([](PamRigConfig& c) { c.joints[1].valve.regulator.time_constant = 0.0; },
               "joints[1].valve.time_constant");
  expect_field(
      [](PamRigConfig& c) {
        c.joints[0].valve.regulator.order = 2;
        c.joints[0].valve.regulator.command_time_constant = -1.0;
      },
      "joints[0].valve.command_time_constant");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.regulator.dead_band = 0.5; }, "joints[0].valve.dead_band");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.regulator.hysteresis = -0.1; },
               "joints[0].valve.hysteresis_band");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.regulator.blend = std::nan(""); }, "joints[0].valve.blend");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.regulator.pressure_range = -1.0; },
               "joints[0].valve.pressure_range");
  expect_field(
      [](PamRigConfig& c) {
        c.supply_pressure = 0.0;
        c.initial_pressure = 0.0;
      },
      "joints[0].valve.pressure_range");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.type = static_cast<ValveType>(7); }, "joints[0].valve.type");
}

TEST(PressureValveConfig, ReaderAcceptsTheKeysAndRejectsBadOnesClearly) {
  const std::string rig = "plant:\n  type: pam-rig\n  valve: ";
  // The default is the flow valve, and its config names it.
  const Scenario f = parse_scenario("plant: {type: pam-rig}\n", "f.yaml");
  EXPECT_EQ(f.plant.rig.joints[0].valve.type, ValveType::Flow);
  EXPECT_NE(f.effective_yaml.find("type: flow"), std::string::npos);
  EXPECT_EQ(f.effective_yaml.find("time_constant"), std::string::npos);

  const Scenario s = parse_scenario(rig +
                                        "{type: pressure, pressure_range: 3.0e5, order: 2, time_constant: 0.03, "
                                        "command_time_constant: 0.01, dead_band: 0.02, hysteresis_band: 0.004, "
                                        "blend: 0.0005, invert: true}\n",
                                    "p.yaml");
  for (const auto& j : s.plant.rig.joints) {
    EXPECT_EQ(j.valve.type, ValveType::Pressure);
    EXPECT_EQ(j.valve.regulator.pressure_range, 3.0e5);
    EXPECT_EQ(j.valve.regulator.order, 2);
    EXPECT_EQ(j.valve.regulator.time_constant, 0.03);
    EXPECT_EQ(j.valve.regulator.command_time_constant, 0.01);
    EXPECT_EQ(j.valve.regulator.dead_band, 0.02);
    EXPECT_EQ(j.valve.regulator.hysteresis, 0.004);
    EXPECT_EQ(j.valve.regulator.blend, 0.0005);
    EXPECT_TRUE(j.valve.invert);
    EXPECT_EQ(j.valve.dead_band, ValveParams{}.dead_band);  // the flow valve's field is untouched
  }
  // config.yaml reads back as the same scenario.
  const Scenario again = parse_scenario(s.effective_yaml, "effective.yaml");
  EXPECT_EQ(again.effective_yaml, s.effective_yaml);
  EXPECT_EQ(again.plant.rig.joints[1].valve.regulator.command_time_constant, 0.01);

  auto expect_error = [&](const std::string& valve, const std::vector<std::string>& words) {
    try {
      (void)parse_scenario(rig + valve + "\n", "bad.yaml");
      ADD_FAILURE() << "no error for " << valve;
    } catch (const InputError& e) {
      for (const auto& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
    }
  };
  expect_error("{type: proportional}", {"valve.type", "flow", "pressure"});
  expect_error("{type: pressure, sonic_conductance: 1.0e-8}", {"sonic_conductance", "flow only"});
  expect_error("{type: pressure, bandwidth: 50}", {"bandwidth", "flow only"});
  expect_error("{time_constant: 0.01}", {"time_constant", "pressure only"});
  expect_error("{type: flow, hysteresis_band: 0.01}", {"hysteresis_band", "pressure only"});
  expect_error("{type: pressure, order: 3}", {"order"});
  expect_error("{type: pressure, command_time_constant: 0.01}", {"command_time_constant", "order 2"});
  expect_error("{type: pressure, time_constant: 0}", {"time_constant"});
  expect_error("{type: pressure, dead_band: 0.6}", {"dead_band"});
  expect_error("{type: pressure, hysteresis_band: 1.5}", {"hysteresis_band"});
  expect_error("{type: pressure, pressure_range: -1}", {"pressure_range"});
  expect_error("{type: pressure, time_constnat: 0.01}", {"time_constnat"});
}
