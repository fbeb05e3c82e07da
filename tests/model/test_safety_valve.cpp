// The joints' safety valves (docs/pam-pneumatics.md "Safety valves"; Plant::set_safety): vent
// empties both chambers through the ISO 6358 orifice in the time the orifice predicts, equalise
// brings both to the safety line's pressure (capped at the supply), hold keeps the air in the
// chambers; with pressure regulators both set points go to atmosphere or the line; the
// side channel resets with initial_state() and allocates nothing.
#include <gtest/gtest.h>

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/model/pam.hpp"

using namespace pamctl;

namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

constexpr double kAtm = 101325.0;

/// Both joints at q0 = 0 with equal pressures p0 (gauge); `heavy`: the arm's inertia 1e9 kg m²
/// (the joints stay put: the muscle volumes do not change). Hysteresis off (it only moves forces).
PamRigConfig rig(bool heavy, double p0, ValveType type = ValveType::Flow) {
  PamRigConfig c;
  for (auto& j : c.joints) {
    j.valve.type = type;
    j.hysteresis.enabled = false;
  }
  if (heavy) c.arm.P1 = c.arm.P2 = 1.0e9;
  c.q0 = {0.0, 0.0};
  c.initial_mode = InitialPressure::Equal;
  c.initial_pressure = p0;
  return c;
}

/// The plant from t0 to t1 with the valves at 5 V (centred), Dopri5 at tight tolerances; observe(t, x)
/// every `every` seconds.
void run(const PamArmPlant& p, State& x, double t0, double t1, double every,
         const std::function<void(double, const State&)>& observe) {
  const std::vector<double> u(p.input_size(), 5.0);
  auto sys = [&](const State& xs, State& dx, double t) { p.derivative(t, xs, u, dx); };
  auto stepper = odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(1e-10, 1e-11);
  double dt = 1e-6;
  const auto n = static_cast<long>(std::llround((t1 - t0) / every));
  for (long k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * every;
    odeint::integrate_adaptive(stepper, sys, x, t, t + every, dt);
    dt = std::min(dt, every);
    observe(t + every, x);
  }
}

/// One closed chamber of volume V at p0 (absolute) discharging through the orifice (C, b) to the
/// atmosphere, polytropic n: Ṗ = −n R T ṁ / V, ṁ the ISO 6358 flow (pneumatics.hpp), RK4 at 1 µs.
/// Returns the time its gauge pressure falls below `x` [Pa].
double predicted_vent_time(const PamRigConfig& c, double V, double p0, double x) {
  const pam::GasConstants g{c.reference_density, c.reference_temperature, c.temperature};
  const double k = c.polytropic_index * c.gas_constant * c.temperature / V;
  const double C = c.safety_valve.sonic_conductance, b = c.safety_valve.critical_ratio;
  const auto rate = [&](double p) { return -k * pam::iso6358_mass_flow(C, p, kAtm, b, 0.999, g); };
  double p = p0, t = 0.0;
  const double h = 1e-6;
  while (p - kAtm > x && t < 100.0) {
    const double k1 = rate(p), k2 = rate(p + 0.5 * h * k1), k3 = rate(p + 0.5 * h * k2), k4 = rate(p + h * k3);
    p += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
  }
  return t;
}

}  // namespace

TEST(SafetyValve, VentEmptiesBothChambersInTheTimeTheOrificePredicts) {
  PamRigConfig c = rig(true, 4.0e5);  // from the supply pressure: choked at first (P_atm / P < b)
  for (auto& j : c.joints) j.valve.leakage_conductance = 0.0;  // the closed spool leaks nothing
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  const double V = p.volumes(x, 0).ag, p0 = x[p.offset(0)];
  ASSERT_NEAR(p.volumes(x, 0).an, V, 1e-15);
  ASSERT_TRUE(p.set_safety(0, SafeAction::Vent));
  EXPECT_EQ(p.safety(0), SafeAction::Vent);
  EXPECT_EQ(p.safety(1), SafeAction::Hold);

  // Choked: P(t) = P0 exp(−t/τ), τ = V / (n R T C ρ0 sqrt(T0/T)), while P_atm / P ≤ b.
  const double tau = V / (c.polytropic_index * c.gas_constant * c.temperature * c.safety_valve.sonic_conductance *
                          c.reference_density * std::sqrt(c.reference_temperature / c.temperature));
  const double t_choked = tau * std::log(p0 * c.safety_valve.critical_ratio / kAtm);  // P reaches P_atm / b
  ASSERT_GT(t_choked, 0.01);
  const double X = 1000.0;  // within 1 kPa of atmosphere
  const double t_vent = predicted_vent_time(c, V, p0, X);
  ASSERT_GT(t_vent, t_choked);
  double t_below = -1.0;
  run(p, x, 0.0, 1.5 * t_vent, 1e-4, [&](double t, const State& s) {
    const auto pr0 = p.pressures(s, 0), pr1 = p.pressures(s, 1);
    if (t <= t_choked) {
      EXPECT_NEAR(pr0.ag, p0 * std::exp(-t / tau), 1e-4 * p0) << t;
    }
    EXPECT_NEAR(pr0.ag, pr0.an, 1e-6 * p0) << t;  // both chambers alike
    EXPECT_EQ(pr1.ag, p0) << t;                   // joint 2's valve closed: untouched
    if (t_below < 0.0 && pr0.ag - kAtm < X) t_below = t;
  });
  // The plant crosses 1 kPa when the orifice says (to the 0.1 ms observation step).
  EXPECT_NEAR(t_below, t_vent, 2e-4) << "tau " << tau << " s";
  EXPECT_LT(p.pressures(x, 0).ag - kAtm, 50.0);  // and goes on to atmosphere
  EXPECT_GT(p.pressures(x, 0).ag, kAtm);
}

TEST(SafetyValve, EqualiseBringsBothChambersToTheLinePressureCappedAtTheSupply) {
  // The free arm from the balanced start at q0 = 0.5 (P_ag ≠ P_an): both to the line at half
  // the supply (the default), 2 bar gauge; the arm moves as they settle.
  PamRigConfig c;
  const PamArmPlant p(c);
  EXPECT_DOUBLE_EQ(p.equalise_pressure(), 2.0e5);
  State x(p.state_size());
  p.initial_state(x);
  ASSERT_GT(std::abs(p.pressures(x, 0).ag - p.pressures(x, 0).an), 1.0e4);
  for (std::size_t j = 0; j < 2; ++j) ASSERT_TRUE(p.set_safety(j, SafeAction::Equalise));
  run(p, x, 0.0, 3.0, 0.01, [](double, const State&) {});
  for (std::size_t j = 0; j < 2; ++j) {
    const auto pr = p.pressures(x, j);
    EXPECT_NEAR(pr.ag - kAtm, 2.0e5, 2.0e3) << j;  // within 1 % (the spool's centre leakage pulls a little)
    EXPECT_NEAR(pr.an - kAtm, 2.0e5, 2.0e3) << j;
  }

  // A set line pressure, and a supply that falls below it: the line follows the supply.
  PamRigConfig d = rig(true, 3.0e5);
  d.safety_valve.equalise_pressure = 2.5e5;
  d.supply_schedule.t = {0.0, 0.1};
  d.supply_schedule.v = {4.0e5, 1.5e5};
  for (auto& j : d.joints) j.valve.leakage_conductance = 0.0;
  const PamArmPlant q(d);
  State y(q.state_size());
  q.initial_state(y);
  ASSERT_TRUE(q.set_safety(1, SafeAction::Equalise));
  run(q, y, 0.0, 2.0, 0.01, [](double, const State&) {});
  EXPECT_NEAR(q.pressures(y, 1).ag - kAtm, 1.5e5, 500.0);
  EXPECT_NEAR(q.pressures(y, 1).an - kAtm, 1.5e5, 500.0);
  EXPECT_EQ(q.pressures(y, 0).ag, kAtm + 3.0e5);  // joint 1 held
}

TEST(SafetyValve, HoldKeepsTheAirInTheChambers) {
  // The free arm from equal pressures at q0 = 0.5 (a net torque: it moves, the volumes change):
  // with the spool centred and no leakage, each chamber is closed, so P V^n stays constant.
  PamRigConfig c = rig(false, 2.0e5);
  c.q0 = {0.5, 0.5};
  for (auto& j : c.joints) j.valve.leakage_conductance = 0.0;
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  const double n = c.polytropic_index;
  const auto pvn = [&](const State& s, std::size_t j, bool ag) {
    const auto pr = p.pressures(s, j);
    const auto v = p.volumes(s, j);
    return ag ? pr.ag * std::pow(v.ag, n) : pr.an * std::pow(v.an, n);
  };
  double moved = 0.0;
  const double ref[4] = {pvn(x, 0, true), pvn(x, 0, false), pvn(x, 1, true), pvn(x, 1, false)};
  // Vent and back to hold: the valve closes again (and the plant's healthy path takes over).
  ASSERT_TRUE(p.set_safety(0, SafeAction::Vent));
  ASSERT_TRUE(p.set_safety(0, SafeAction::Hold));
  run(p, x, 0.0, 1.0, 0.01, [&](double, const State& s) {
    moved = std::max(moved, std::abs(s[0] - 0.5));
    for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(pvn(s, i / 2, i % 2 == 0) / ref[i], 1.0, 1e-6) << i;
  });
  EXPECT_GT(moved, 0.01);  // the volumes did change
}

TEST(SafetyValve, PressureRegulatorsVentAndEqualiseByTheirSetPoints) {
  PamRigConfig c = rig(true, 3.0e5, ValveType::Pressure);
  c.safety_valve.equalise_pressure = 1.2e5;
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  ASSERT_TRUE(p.set_safety(0, SafeAction::Vent));
  ASSERT_TRUE(p.set_safety(1, SafeAction::Equalise));
  run(p, x, 0.0, 0.5, 0.01, [](double, const State&) {});  // 25 τ1
  // Within the regulators' hysteresis band (± h p_range / 2 = 1 kPa) plus the blend.
  const double band = 0.5 * c.joints[0].valve.regulator.hysteresis * 4.0e5 + c.joints[0].valve.regulator.blend * 4.0e5;
  EXPECT_NEAR(p.pressures(x, 0).ag - kAtm, 0.0, band);
  EXPECT_NEAR(p.pressures(x, 0).an - kAtm, 0.0, band);
  EXPECT_NEAR(p.pressures(x, 1).ag - kAtm, 1.2e5, band);
  EXPECT_NEAR(p.pressures(x, 1).an - kAtm, 1.2e5, band);
}

TEST(SafetyValve, InitialStateClosesThemAndTheSideChannelAllocatesNothing) {
  const PamArmPlant p(PamRigConfig{});
  State x(p.state_size()), dx(p.state_size());
  const std::vector<double> u(2, 5.0);
  {
    pamctl::testing::AllocationCounter count;
    EXPECT_TRUE(p.set_safety(0, SafeAction::Vent));
    EXPECT_TRUE(p.set_safety(1, SafeAction::Equalise));
    EXPECT_FALSE(p.set_safety(2, SafeAction::Vent));  // no such joint
    p.derivative(0.0, x, u, dx);
    EXPECT_EQ(count.count(), 0u);
  }
  p.initial_state(x);
  EXPECT_EQ(p.safety(0), SafeAction::Hold);
  EXPECT_EQ(p.safety(1), SafeAction::Hold);
  // The healthy plant's derivative is the one it had before any switch.
  State d0(p.state_size()), d1(p.state_size());
  const PamArmPlant fresh(PamRigConfig{});
  p.derivative(0.0, x, u, d0);
  fresh.derivative(0.0, x, u, d1);
  EXPECT_EQ(d0, d1);
  // A torque-driven arm has hold only.
  const RigidArmPlant arm(std::make_unique<TwoLinkArm>(TwoLinkParams{}), Eigen::Vector2d::Zero(),
                          Eigen::Vector2d::Zero());
  EXPECT_TRUE(arm.set_safety(0, SafeAction::Hold));
  EXPECT_FALSE(arm.set_safety(0, SafeAction::Vent));
  EXPECT_FALSE(arm.has_safety(SafeAction::Equalise));
}

TEST(SafetyValve, ConfigChecksNameTheField) {
  PamRigConfig c;
  c.safety_valve.sonic_conductance = 0.0;
  EXPECT_THROW(
      try { c.validate(); } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("safety_valve.sonic_conductance"), std::string::npos) << e.what();
        throw;
      },
      std::invalid_argument);
  c = PamRigConfig{};
  c.safety_valve.critical_ratio = 1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = PamRigConfig{};
  c.safety_valve.equalise_pressure = -1.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}
