// The PAM rig as a plant (SPEC §7, docs/pam-model.md): muscle force and volume, ISO 6358 valve
// flow, chamber thermodynamics, hysteresis, rest, stability, integrator accuracy, real-time use.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <functional>
#include <iostream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "alloc_counter.hpp"
#include "pamctl/control/controller.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

constexpr double kAtm = 101325.0;

/// Open-loop valve commands u_j = level_j + amplitude_j sin(2π f t) (constant when amplitude 0).
class PamOpenLoopVoltage final : public Controller {
 public:
  PamOpenLoopVoltage(std::vector<double> level, double amplitude = 0.0, double freq = 0.0)
      : Controller(Eigen::VectorXd::Ones(static_cast<Eigen::Index>(level.size()))),
        level_(std::move(level)),
        amp_(amplitude),
        f_(freq) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "pam-open-loop-voltage"; }
  void reset(const Measurement& /*m*/, const ReferenceSample& /*r*/) override {}
  ControlStatus update(double t, double /*dt*/, const Measurement& /*m*/, const ReferenceSample& /*r*/,
                       VecRef u) noexcept override {
    for (std::size_t j = 0; j < level_.size(); ++j)
      u[idx(j)] = level_[j] + amp_ * std::sin(2.0 * std::numbers::pi * f_ * t + static_cast<double>(j));
    return ControlStatus::Ok;
  }

 private:
  std::vector<double> level_;
  double amp_, f_;
};

SinusoidReference hold_reference(const std::vector<double>& q) {
  return SinusoidReference(SinusoidConfig{q, {0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}});
}

/// Sampled-data loop over the full state (the simulator logs q only): the command is computed
/// once per period by `command(k, t, x, u)` and held; RK4 with `substeps` or Dopri5 (tol 1e-12).
/// `observe(k, x)` sees the state at each sample after the step.
void integrate_zoh(const PamArmPlant& p, State& x, int samples, double period, int substeps,
                   const std::function<void(int, double, const State&, std::vector<double>&)>& command,
                   const std::function<void(int, const State&)>& observe) {
  std::vector<double> u(p.input_size(), 5.0);
  auto sys = [&](const State& xs, State& dx, double t) { p.derivative(t, xs, u, dx); };
  odeint::runge_kutta4<State> rk4;
  auto dopri = odeint::make_controlled<odeint::runge_kutta_dopri5<State>>(1e-12, 1e-12);
  double dt = 1e-6;
  for (int k = 0; k < samples; ++k) {
    const double t = k * period;
    command(k, t, x, u);
    if (substeps > 0) {
      const double h = period / substeps;
      for (int s = 0; s < substeps; ++s) rk4.do_step(sys, x, t + s * h, h);
    } else {
      odeint::integrate_adaptive(dopri, sys, x, t, t + period, dt);
      dt = std::min(dt, period);
    }
    observe(k, x);
  }
}

PamRigConfig no_leak_config() {
  PamRigConfig c;
  for (auto& j : c.joints) j.valve.leakage_conductance = 0.0;
  return c;
}

}  // namespace

// ---- static force --------------------------------------------------------------

TEST(PamMuscle, TonduLopezMatchesHandComputedValues) {
  // By hand, MAS-10-N-220 defaults (α0 = 20°, r0 = 5 mm, ε_max = 0.25):
  //   tan 20° = 0.363970, tan² = 0.132474 → a = 3 / 0.132474 = 22.6459
  //   sin 20° = 0.342020, sin² = 0.116978 → b = 1 / 0.116978 = 8.54863
  //   sqrt(b/a) = 0.614396 → k = (1 − 0.614396) / 0.25 = 1.54239
  //   π r0² = 7.85398e-5 m²
  const auto c = pam::muscle_constants(MuscleParams{});
  EXPECT_NEAR(c.a, 22.6459, 1e-4);
  EXPECT_NEAR(c.b, 8.54863, 1e-5);
  EXPECT_NEAR(c.k, 1.54239, 1e-5);
  EXPECT_NEAR(c.area, 7.85398e-5, 1e-10);
  // F(4 bar, 0)     = 7.85398e-5 · 4e5 · (22.6459 − 8.54863)                 = 31.4159 · 14.0973 = 442.88 N
  EXPECT_NEAR(pam::tondu_lopez_force(c, 4e5, 0.0), 442.88, 0.02);
  // F(4 bar, 0.125) : 1 − kε = 0.807201, ² = 0.651574, a·² = 14.7555 → 31.4159 · 6.20685 = 194.99 N
  EXPECT_NEAR(pam::tondu_lopez_force(c, 4e5, 0.125), 194.99, 0.02);
  // F(6 bar, 0.10)  : 1 − kε = 0.845761, ² = 0.715312, a·² = 16.1989 → 47.1239 · 7.65030 = 360.51 N
  EXPECT_NEAR(pam::tondu_lopez_force(c, 6e5, 0.10), 360.51, 0.02);
  // F vanishes at ε_max: a (1 − k ε_max)² = b by construction of k.
  EXPECT_NEAR(pam::tondu_lopez_force(c, 6e5, 0.25), 0.0, 1e-9);
  // Never negative: beyond ε_max, below ε = 0, under vacuum (negative gauge).
  for (double p = -0.5e5; p <= 8e5; p += 0.25e5)
    for (double e = -0.1; e <= 0.5; e += 0.005) EXPECT_GE(pam::tondu_lopez_force(c, p, e), 0.0) << p << " " << e;
  EXPECT_EQ(pam::tondu_lopez_force(c, 4e5, 0.3), 0.0);
  EXPECT_EQ(pam::tondu_lopez_force(c, -0.3e5, 0.1), 0.0);
}

TEST(PamMuscle, VolumeFollowsBraidGeometryAndIsEnergyConsistentWithForce) {
  MuscleParams braid;
  braid.volume_model = MuscleVolumeModel::BraidCylinder;
  const auto cb = pam::muscle_constants(braid);
  // Ideal braided cylinder: V(0) = π r0² l0 = 17.28 cm³; V(0.25) = π r0² l0 (0.75)(1 − cos²20°·0.75²)/sin²20°
  // = 17.279 · 0.75 · 0.503300 / 0.116978 = 55.76 cm³ (research note §3.3: ≈ 17 and ≈ 56 cm³).
  EXPECT_NEAR(pam::muscle_volume(cb, 0.0), 17.279e-6, 1e-9);
  EXPECT_NEAR(pam::muscle_volume(cb, 0.25), 55.757e-6, 1e-8);
  // Energy-consistent default: P dV/dε = l0 F_TL(P, ε) at every ε (virtual work), V(0) = π r0² l0.
  const auto c = pam::muscle_constants(MuscleParams{});
  EXPECT_NEAR(pam::muscle_volume(c, 0.0), 17.279e-6, 1e-9);
  EXPECT_NEAR(pam::muscle_volume(c, 0.25), 45.303e-6, 1e-8);
  for (int i = 0; i < 12; ++i) {
    const double e = 0.01 + 0.02 * i, h = 1e-6;
    const double dV = (pam::muscle_volume(c, e + h) - pam::muscle_volume(c, e - h)) / (2 * h);
    EXPECT_NEAR(dV, pam::muscle_volume_slope(c, e), 1e-12);
    const double P = 3e5;
    EXPECT_NEAR(P * dV / c.l0, pam::tondu_lopez_force(c, P, e), 1e-4) << e;
  }
  EXPECT_EQ(pam::muscle_volume_slope(c, -0.01), 0.0);
  EXPECT_EQ(pam::muscle_volume_slope(c, 0.26), 0.0);
}

TEST(PamMuscle, StretchedMuscleWallPullsBackAndForceStaysNonNegative) {
  PamRigConfig cfg = no_leak_config();
  cfg.q0 = {0.0, 0.0};
  const PamArmPlant p(cfg);
  State x(p.state_size());
  p.initial_state(x);
  // θ beyond the range: ε_an < 0 → the antagonist is stretched and pulls back (negative torque).
  const double range = cfg.joints[0].kappa0 * cfg.joints[0].muscle.l0 / cfg.joints[0].pulley_radius;  // 1.375 rad
  x[0] = range + 0.05;
  const auto e = p.contractions(x, 0);
  EXPECT_LT(e.an, 0.0);
  EXPECT_GT(e.ag, cfg.joints[0].muscle.eps_max);
  const auto f = p.muscle_forces(x, 0);
  EXPECT_EQ(f.ag, 0.0);  // slack beyond ε_max
  EXPECT_GT(f.an, pam::tondu_lopez_force(p.muscle(0), x[p.offset(0) + 1] - kAtm, 0.0));
  EXPECT_LT(p.muscle_torque(x, 0), 0.0);
  x[0] = -range - 0.05;
  EXPECT_GT(p.muscle_torque(x, 0), 0.0);
}

// ---- valve -----------------------------------------------------------------------

TEST(PamValve, ChokedAndSubsonicFlowAreContinuousAtCriticalRatio) {
  const double b = 0.3, rl = 0.999;
  const pam::GasConstants g;
  const double C = 2.75e-8, pu = 5e5;
  EXPECT_DOUBLE_EQ(pam::flow_function(b, b, rl), 1.0);
  const double lo = pam::iso6358_mass_flow(C, pu, pu * (b - 1e-9), b, rl, g);
  const double hi = pam::iso6358_mass_flow(C, pu, pu * (b + 1e-9), b, rl, g);
  EXPECT_NEAR(lo, hi, 1e-12 * lo);
  // Choked value by hand: C ρ0 p_up sqrt(T0/T) = 2.75e-8 · 1.185 · 5e5 · sqrt(293.15/293) = 1.62979e-2 kg/s.
  EXPECT_NEAR(lo, 1.62979e-2, 1e-6);
  // Slopes match too (φ is C¹ at r = b): one-sided differences on either side both → 0.
  const double h = 1e-5;
  const double sl = (pam::flow_function(b, b, rl) - pam::flow_function(b - h, b, rl)) / h;
  const double sr = (pam::flow_function(b + h, b, rl) - pam::flow_function(b, b, rl)) / h;
  EXPECT_NEAR(sl, 0.0, 1e-9);
  EXPECT_NEAR(sr, 0.0, 1e-3);
  // Subsonic value by hand at r = 0.65: s = (0.65 − 0.3)/0.7 = 0.5, φ = sqrt(0.75) = 0.866025.
  EXPECT_NEAR(pam::flow_function(0.65, b, rl), 0.866025, 1e-6);
  // Continuous at the laminar end, 0 at r = 1, monotone non-increasing, reverses with the pressures.
  EXPECT_NEAR(pam::flow_function(rl - 1e-12, b, rl), pam::flow_function(rl + 1e-12, b, rl), 1e-8);
  EXPECT_EQ(pam::flow_function(1.0, b, rl), 0.0);
  double prev = 1.0;
  for (double r = 0.0; r <= 1.0; r += 1e-4) {
    const double phi = pam::flow_function(r, b, rl);
    EXPECT_LE(phi, prev + 1e-15);
    prev = phi;
  }
  EXPECT_DOUBLE_EQ(pam::iso6358_mass_flow(C, 3e5, 4e5, b, rl, g), -pam::iso6358_mass_flow(C, 4e5, 3e5, b, rl, g));
  EXPECT_EQ(pam::iso6358_mass_flow(C, 4e5, 4e5, b, rl, g), 0.0);
}

TEST(PamValve, OpeningIsZeroInsideTheDeadBandSmoothAndFullAtTheStop) {
  const double d = 0.02, w = 0.02;
  EXPECT_EQ(pam::valve_opening(0.0, d, w), 0.0);
  EXPECT_EQ(pam::valve_opening(d, d, w), 0.0);
  EXPECT_EQ(pam::valve_opening(-0.5, d, w), 0.0);
  EXPECT_DOUBLE_EQ(pam::valve_opening(1.0, d, w), 1.0);
  // C¹: the slope is continuous at the end of the blend (left and right differences agree).
  const double h = 1e-7, x = d + w;
  const double sl = (pam::valve_opening(x, d, w) - pam::valve_opening(x - h, d, w)) / h;
  const double sr = (pam::valve_opening(x + h, d, w) - pam::valve_opening(x, d, w)) / h;
  EXPECT_NEAR(sl, sr, 1e-5);
  EXPECT_NEAR(sr, 1.0 / (1.0 - d - 0.5 * w), 1e-5);
}

TEST(PamValve, PositiveCommandFillsAgonistAndRaisesTheJoint) {
  const PamArmPlant p(PamRigConfig{});
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  x[p.offset(0) + 2] = 0.8;  // spool towards port 2 on joint 1
  x[p.offset(1) + 2] = -0.8;
  const std::vector<double> u{9.0, 1.0};
  p.derivative(0.0, x, u, dx);
  EXPECT_GT(dx[p.offset(0)], 0.0);      // agonist 1 fills
  EXPECT_LT(dx[p.offset(0) + 1], 0.0);  // antagonist 1 exhausts
  EXPECT_LT(dx[p.offset(1)], 0.0);
  EXPECT_GT(dx[p.offset(1) + 1], 0.0);
  EXPECT_NEAR(dx[p.offset(0) + 2], 2 * std::numbers::pi * 100.0 * (0.8 - 0.8), 1e-9);  // target (9 − 5)/5
  // Closed loop over 0.5 s: joint 1 moves up, joint 2 down.
  const auto ref = hold_reference({0.5, 0.5});
  PamOpenLoopVoltage ctrl({7.0, 3.0});
  SimulationConfig sc;
  sc.duration = 0.5;
  sc.substeps = 50;
  const auto res = simulate(p, ref, ctrl, sc);
  ASSERT_FALSE(res.aborted) << res.abort_reason;
  const auto q1 = res.log.column("q1"), q2 = res.log.column("q2");
  EXPECT_GT(q1.back(), 0.5 + 1e-3);
  EXPECT_LT(q2.back(), 0.5 - 1e-3);
}

TEST(PamValve, SupplyPressureStepChangesTheFlow) {
  PamRigConfig c;
  c.supply_schedule = {{0.0, 1.0, 1.001}, {4e5, 4e5, 6e5}};  // step 4 → 6 bar at t = 1 s
  const PamArmPlant p(c);
  State x(p.state_size()), d0(p.state_size()), d1(p.state_size());
  p.initial_state(x);
  x[p.offset(0)] = kAtm;     // empty agonist: choked inflow ∝ absolute supply pressure
  x[p.offset(0) + 2] = 1.0;  // fully open
  const std::vector<double> u{10.0, 5.0};
  p.derivative(0.5, x, u, d0);
  p.derivative(1.5, x, u, d1);
  EXPECT_NEAR(d1[p.offset(0)] / d0[p.offset(0)], (6e5 + kAtm) / (4e5 + kAtm), 1e-9);
  // The hook overrides the schedule.
  PamRigConfig ch = c;
  ch.supply_hook = [](double t) { return t < 1.0 ? 3e5 : 4e5; };  // 3 bar: still choked into 1 atm
  ch.initial_pressure = 1e5;                                      // the balance at q0 must fit under the lower supply
  const PamArmPlant ph(ch);
  p.derivative(0.5, x, u, d0);
  ph.derivative(0.5, x, u, d1);
  EXPECT_NEAR(d1[p.offset(0)] / d0[p.offset(0)], (3e5 + kAtm) / (4e5 + kAtm), 1e-9);
  EXPECT_DOUBLE_EQ(c.supply_at(0.5), 4e5);
  EXPECT_NEAR(c.supply_at(1.0005), 5e5, 1e-6);
}

// ---- chamber thermodynamics ---------------------------------------------------------

TEST(PamPressure, ClosedChamberObeysPolytropicLaw) {
  PamRigConfig cfg = no_leak_config();
  cfg.q0 = {0.2, -0.1};
  cfg.dq0 = {0.8, -0.6};
  const PamArmPlant p(cfg);
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  const std::vector<double> u{5.0, 5.0};  // centred: ξ stays 0, both edges closed, no leakage
  p.derivative(0.0, x, u, dx);
  const double n = cfg.polytropic_index;
  for (std::size_t j = 0; j < 2; ++j) {
    const auto& J = cfg.joints[j];
    const auto e = p.contractions(x, j);
    const auto V = p.volumes(x, j);
    const double de = J.pulley_radius * x[2 + j] / J.muscle.l0;
    const double Vd_ag = pam::muscle_volume_slope(p.muscle(j), e.ag) * de;
    const double Vd_an = -pam::muscle_volume_slope(p.muscle(j), e.an) * de;
    ASSERT_NE(Vd_ag, 0.0);
    // Ṗ/P = −n V̇/V
    EXPECT_NEAR(dx[p.offset(j)] / x[p.offset(j)], -n * Vd_ag / V.ag, 1e-12);
    EXPECT_NEAR(dx[p.offset(j) + 1] / x[p.offset(j) + 1], -n * Vd_an / V.an, 1e-12);
  }
  // Integrated: the joints swing on the pneumatic springs; P V^n stays constant in each muscle.
  auto invariant = [&](const State& s, std::size_t j, bool ag) {
    const auto P = p.pressures(s, j);
    const auto V = p.volumes(s, j);
    return ag ? P.ag * std::pow(V.ag, n) : P.an * std::pow(V.an, n);
  };
  std::array<double, 4> I0{invariant(x, 0, true), invariant(x, 0, false), invariant(x, 1, true),
                           invariant(x, 1, false)};
  double worst = 0.0, moved = 0.0;
  const double q00 = x[0];
  integrate_zoh(
      p, x, 1000, 1e-3, 50,
      [](int, double, const State&, std::vector<double>& uu) {
        uu = {5.0, 5.0};
      },
      [&](int, const State& s) {
        moved = std::max(moved, std::abs(s[0] - q00));
        for (std::size_t j = 0; j < 2; ++j) {
          worst = std::max(worst, std::abs(invariant(s, j, true) / I0[2 * j] - 1.0));
          worst = std::max(worst, std::abs(invariant(s, j, false) / I0[2 * j + 1] - 1.0));
        }
      });
  EXPECT_GT(moved, 0.05);  // the volumes really changed
  EXPECT_LT(worst, 1e-8);
}

// ---- rest --------------------------------------------------------------------------

TEST(PamPlant, CentredValveAndEqualPressuresRestAtEquilibrium) {
  const auto ref = hold_reference({0.0, 0.0});
  SimulationConfig sc;
  sc.duration = 2.0;
  sc.substeps = 10;
  {  // symmetric pair (θ = 0), equal pressures, default leakage: both muscles evolve alike.
    PamRigConfig c;
    c.q0 = {0.0, 0.0};
    c.initial_mode = InitialPressure::Equal;
    const PamArmPlant p(c);
    PamOpenLoopVoltage ctrl({5.0, 5.0});
    const auto res = simulate(p, ref, ctrl, sc);
    ASSERT_FALSE(res.aborted) << res.abort_reason;
    for (const char* s : {"q1", "q2", "dq1", "dq2"})
      for (double v : res.log.column(s)) ASSERT_LE(std::abs(v), 1e-9) << s;
  }
  {  // away from symmetry: balanced pressures (zero torque at q0), no leakage, hysteresis on.
    PamRigConfig c = no_leak_config();
    c.q0 = {0.5, -0.3};
    const PamArmPlant p(c);
    const auto P0 = [&] {
      State x(p.state_size());
      p.initial_state(x);
      return std::array<double, 4>{x[p.offset(0)], x[p.offset(0) + 1], x[p.offset(1)], x[p.offset(1) + 1]};
    }();
    EXPECT_NE(P0[0], P0[1]);                                              // the unequal muscles need unequal pressures
    EXPECT_NEAR(0.5 * (P0[0] + P0[1]), kAtm + c.initial_pressure, 1e-6);  // about the configured mean
    const auto ref2 = hold_reference(c.q0);
    PamOpenLoopVoltage ctrl({5.0, 5.0});
    const auto res = simulate(p, ref2, ctrl, sc);
    ASSERT_FALSE(res.aborted) << res.abort_reason;
    const auto q1 = res.log.column("q1"), q2 = res.log.column("q2");
    for (std::size_t k = 0; k < q1.size(); ++k) {
      ASSERT_NEAR(q1[k], 0.5, 1e-9);
      ASSERT_NEAR(q2[k], -0.3, 1e-9);
    }
  }
}

TEST(PamPlant, BalancedInitialPressuresHoldTheArmAgainstGravityAndPayload) {
  PamRigConfig c = no_leak_config();
  c.arm = TwoLinkParams{0.02, 0.015, 0.25, true, 9.81};  // a light arm the muscles can hold
  c.payload = 0.05;                                      // P2 += 0.05 · 0.25² = 0.003125
  c.q0 = {0.3, 0.2};
  const PamArmPlant p(c);
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  // Muscle torque equals G(q0) of the arm with the payload's point mass at the tip of link 2.
  const TwoLinkArm with_payload(TwoLinkParams{0.02, 0.015 + 0.003125, 0.25, true, 9.81});
  const Eigen::Vector2d G = with_payload.G(0.3, 0.2);
  EXPECT_NEAR(p.muscle_torque(x, 0), G[0], 1e-9);
  EXPECT_NEAR(p.muscle_torque(x, 1), G[1], 1e-9);
  const std::vector<double> u{5.0, 5.0};
  p.derivative(0.0, x, u, dx);
  EXPECT_NEAR(dx[2], 0.0, 1e-9);
  EXPECT_NEAR(dx[3], 0.0, 1e-9);
}

// ---- hysteresis -------------------------------------------------------------------------

TEST(PamHysteresis, MaxwellSlipLoopHasStatedWidthAndPositiveArea) {
  HysteresisParams h;  // N = 5, width 25 N, slip_range 0.02, sharpness 8
  const pam::MaxwellSlip ms(h);
  ASSERT_EQ(ms.size(), 5u);
  // Drive ε = 0.1 + A sin(2π t) with A = 3 Δ_N (every element saturates); RK4, 20000 steps/cycle.
  const double A = 3.0 * h.slip_range, w = 2.0 * std::numbers::pi;
  std::vector<double> z(ms.size(), 0.0), k1(z.size()), k2(z.size()), k3(z.size()), k4(z.size()), zt(z.size());
  const int steps = 20000;
  const double dt = 1.0 / steps;
  auto stage = [&](const std::vector<double>& zz, double t, std::vector<double>& out) {
    ms.rates(zz.data(), A * w * std::cos(w * t), out.data());
  };
  double area = 0.0, f_up = 0.0, f_down = 0.0, fmax = -1e9, fmin = 1e9;
  for (int cyc = 0; cyc < 3; ++cyc) {
    for (int i = 0; i < steps; ++i) {
      const double t = (cyc * steps + i) * dt;
      const double e0 = A * std::sin(w * t), f0 = ms.force(z.data());
      stage(z, t, k1);
      for (std::size_t m = 0; m < z.size(); ++m) zt[m] = z[m] + 0.5 * dt * k1[m];
      stage(zt, t + 0.5 * dt, k2);
      for (std::size_t m = 0; m < z.size(); ++m) zt[m] = z[m] + 0.5 * dt * k2[m];
      stage(zt, t + 0.5 * dt, k3);
      for (std::size_t m = 0; m < z.size(); ++m) zt[m] = z[m] + dt * k3[m];
      stage(zt, t + dt, k4);
      for (std::size_t m = 0; m < z.size(); ++m) z[m] += dt / 6.0 * (k1[m] + 2 * k2[m] + 2 * k3[m] + k4[m]);
      const double e1 = A * std::sin(w * (t + dt)), f1 = ms.force(z.data());
      if (cyc == 2) {  // third cycle: steady loop
        area += 0.5 * (f0 + f1) * (e1 - e0);
        if (i == 0) f_up = f0;            // ε at the centre, increasing (contracting)
        if (i == steps / 2) f_down = f0;  // ε at the centre, decreasing (extending)
        fmax = std::max(fmax, f1);
        fmin = std::min(fmin, f1);
      }
    }
  }
  // Width: saturated elements give ±width/2 (the muscle force is F_TL − F_h: lower while contracting).
  EXPECT_NEAR(f_up - f_down, h.width, 0.05 * h.width);
  EXPECT_LE(fmax, 0.5 * h.width + 1e-9);
  EXPECT_GE(fmin, -0.5 * h.width - 1e-9);
  // Area of the ideal elasto-slide loop: Σ_i 2 k_i Δ_i (2A − 2Δ_i) = width (2A − Δ_N (N + 1)/N)
  //   = 25 · (0.12 − 0.024) = 2.4 N (per unit contraction; × l0 = 0.53 J per cycle).
  const double ideal = h.width * (2.0 * A - h.slip_range * 6.0 / 5.0);
  EXPECT_GT(area, 0.0);
  EXPECT_NEAR(area, ideal, 0.05 * ideal);
}

TEST(PamHysteresis, PlantForceIsLowerWhileContractingThanWhileExtending) {
  PamRigConfig c = no_leak_config();
  c.q0 = {0.0, 0.0};
  c.initial_mode = InitialPressure::Equal;
  c.initial_pressure = 4e5;  // = p_ref: the loop is exactly `width` wide
  const PamArmPlant p(c);
  ASSERT_EQ(p.hysteresis_elements(0), 5u);
  State x(p.state_size());
  p.initial_state(x);
  const std::size_t N = p.hysteresis_elements(0), o = p.offset(0);
  const double F_static = pam::tondu_lopez_force(p.muscle(0), 4e5, 0.125);
  const pam::MaxwellSlip ms(c.joints[0].hysteresis);
  for (std::size_t i = 0; i < N; ++i) x[o + 3 + i] = ms.thresholds()[i];  // agonist saturated, contracting
  EXPECT_NEAR(p.muscle_forces(x, 0).ag, F_static - 12.5, 1e-9);
  for (std::size_t i = 0; i < N; ++i) x[o + 3 + i] = -ms.thresholds()[i];  // extending
  EXPECT_NEAR(p.muscle_forces(x, 0).ag, F_static + 12.5, 1e-9);
  // Disabled by the flag: no hysteresis states in the state vector.
  PamRigConfig off = c;
  for (auto& j : off.joints) j.hysteresis.enabled = false;
  const PamArmPlant po(off);
  EXPECT_EQ(po.state_size(), p.state_size() - 2 * 2 * N);
  EXPECT_EQ(po.state_size(), 4u + 2u * 3u);
}

// ---- stability, accuracy, real time ------------------------------------------------------

TEST(PamPlant, StableAndBoundedUnderRandomValveCommands) {
  PamRigConfig c;
  c.q0 = {0.0, 0.0};
  const PamArmPlant p(c);
  State x(p.state_size());
  p.initial_state(x);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(0.0, 10.0);
  double pmin = 1e30, pmax = -1e30, qmax = 0.0;
  bool finite = true;
  const double ps = kAtm + c.supply_pressure;
  integrate_zoh(
      p, x, 5000, 1e-3, 50,
      [&](int k, double, const State&, std::vector<double>& u) {
        if (k % 20 == 0) u = {U(rng), U(rng)};  // a new random command every 20 ms
      },
      [&](int, const State& s) {
        for (double v : s) finite = finite && std::isfinite(v);
        for (std::size_t j = 0; j < 2; ++j) {
          const auto P = p.pressures(s, j);
          pmin = std::min({pmin, P.ag, P.an});
          pmax = std::max({pmax, P.ag, P.an});
          qmax = std::max(qmax, std::abs(s[j]));
        }
      });
  EXPECT_TRUE(finite);
  // Flows only ever drive a pressure towards atmosphere or supply, but the motion compresses or
  // expands a (nearly) closed chamber polytropically faster than the leakage/laminar flow relieves
  // it: the physical overshoot is ≈ 1.6 % above supply here (docs/pam-model.md), allow 3 %.
  EXPECT_GE(pmin, kAtm * 0.97);
  EXPECT_LE(pmax, ps * 1.03);
  EXPECT_GT(pmax - pmin, 2e5);  // the commands really drove the muscles
  EXPECT_LT(qmax, 2.0);         // within the muscles' reach (±1.375 rad) plus the wall
  std::cout << "[ PamPlant ] random commands 5 s: P in [" << pmin << ", " << pmax << "] Pa, max |q| = " << qmax
            << " rad\n";
  // And every-sample random commands through the simulator: no divergence, no NaN.
  const auto ref = hold_reference({0.0, 0.0});
  class PamRandomVoltage final : public Controller {
   public:
    PamRandomVoltage() : Controller(Eigen::VectorXd::Ones(2)), rng_(7), U_(0.0, 10.0) {}
    [[nodiscard]] std::string_view name() const noexcept override { return "pam-random-voltage"; }
    void reset(const Measurement&, const ReferenceSample&) override {}
    ControlStatus update(double, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
      u[0] = U_(rng_);
      u[1] = U_(rng_);
      return ControlStatus::Ok;
    }

   private:
    std::mt19937 rng_;
    std::uniform_real_distribution<double> U_;
  } rnd;
  SimulationConfig sc;
  sc.duration = 5.0;
  sc.substeps = 50;
  const auto res = simulate(p, ref, rnd, sc);
  EXPECT_FALSE(res.aborted) << res.abort_reason;
  EXPECT_EQ(res.steps, 5001u);
}

TEST(PamIntegrator, Rk4SubstepsAgainstTightDopri5) {
  // 1 s of open-loop commands; error = max over samples and states of |x − x_ref| / max|x_ref|
  // per state component, reference Dopri5 at abs = rel = 1e-12.
  const PamArmPlant p(PamRigConfig{});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 10.0);
  std::vector<double> rnd(2000);
  for (double& v : rnd) v = U(rng);
  auto run = [&](int substeps, bool random) {
    State x(p.state_size());
    p.initial_state(x);
    std::vector<State> traj;
    integrate_zoh(
        p, x, 1000, 1e-3, substeps,
        [&](int k, double t, const State&, std::vector<double>& u) {
          if (random) {
            u = {rnd[2 * static_cast<std::size_t>(k)], rnd[2 * static_cast<std::size_t>(k) + 1]};
          } else {
            u = {5.0 + 3.0 * std::sin(2 * std::numbers::pi * 2.0 * t),
                 5.0 + 3.0 * std::sin(2 * std::numbers::pi * 3.0 * t + 1.0)};
          }
        },
        [&](int, const State& s) { traj.push_back(s); });
    return traj;
  };
  for (const bool random : {false, true}) {
    const auto ref = run(0, random);
    State scale(p.state_size(), 0.0);
    for (const auto& s : ref)
      for (std::size_t i = 0; i < s.size(); ++i) scale[i] = std::max(scale[i], std::abs(s[i]));
    auto error = [&](const std::vector<State>& tr) {
      double e = 0.0;
      for (std::size_t k = 0; k < tr.size(); ++k)
        for (std::size_t i = 0; i < tr[k].size(); ++i)
          e = std::max(e, std::abs(tr[k][i] - ref[k][i]) / std::max(scale[i], 1e-12));
      return e;
    };
    const double e10 = error(run(10, random)), e20 = error(run(20, random)), e50 = error(run(50, random));
    std::cout << "[ PamIntegrator ] " << (random ? "random 1 kHz" : "sinusoid 2/3 Hz")
              << " commands, max rel. state error vs Dopri5(1e-12): RK4 x10 " << e10 << ", x20 " << e20 << ", x50 "
              << e50 << "\n";
    EXPECT_LT(e50, 1e-6);  // the recommended setting
    EXPECT_LT(e50, e20);
    EXPECT_LT(e20, e10);
  }
}

TEST(PamPlant, DerivativeAndInternalsAllocateNothing) {
  const PamArmPlant p(PamRigConfig{});
  State x(p.state_size()), dx(p.state_size());
  p.initial_state(x);
  x[2] = 0.3;
  x[p.offset(0) + 2] = 0.5;
  const std::vector<double> u{7.0, 2.0};
  std::vector<double> out(p.internal_names().size());
  Measurement m(2);
  std::size_t allocs = 0;
  {
    pamctl::testing::AllocationCounter c;
    for (int i = 0; i < 100; ++i) {
      p.derivative(0.001 * i, x, u, dx);
      p.internals(x, out.data());
      p.joints(x, m);
    }
    allocs = c.count();
  }
  EXPECT_EQ(allocs, 0u);
  for (double v : dx) EXPECT_TRUE(std::isfinite(v));
}

TEST(PamPlant, InterfaceAndInternalSignals) {
  const PamArmPlant p(PamRigConfig{});
  EXPECT_EQ(p.dof(), 2u);
  EXPECT_EQ(p.input_size(), 2u);
  EXPECT_EQ(p.input_name(), "u");
  EXPECT_EQ(p.state_size(), 4u + 2u * (3u + 2u * 5u));
  const auto names = p.internal_names();
  ASSERT_EQ(names.size(), 18u);
  EXPECT_EQ(names[0], "P_ag1");
  EXPECT_EQ(names[1], "P_ag2");
  EXPECT_EQ(names[11], "F_ag2");
  State x(p.state_size());
  p.initial_state(x);
  std::vector<double> out(names.size());
  p.internals(x, out.data());
  const auto P = p.pressures(x, 1);
  EXPECT_EQ(out[1], P.ag);
  EXPECT_EQ(out[3], P.an);
  EXPECT_EQ(out[4], 0.0);           // ξ1 centred
  EXPECT_NEAR(out[14], 0.0, 1e-9);  // tau_m1 = 0 at rest without gravity
  const auto sig = signal_names(p, PamOpenLoopVoltage({5.0, 5.0}));
  EXPECT_NE(std::find(sig.begin(), sig.end(), "u1"), sig.end());
}

// ---- validation ---------------------------------------------------------------------------

TEST(PamConfig, BadValuesThrowNamingTheField) {
  auto expect_field = [](const std::function<void(PamRigConfig&)>& edit, const std::string& field) {
    PamRigConfig c;
    edit(c);
    try {
      const PamArmPlant p(c);
      ADD_FAILURE() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_field([](PamRigConfig& c) { c.joints[1].muscle.r0 = -1.0; }, "joints[1].muscle.r0");
  expect_field([](PamRigConfig& c) { c.joints[0].muscle.alpha0_deg = 60.0; }, "joints[0].muscle.alpha0_deg");
  expect_field([](PamRigConfig& c) { c.joints[0].muscle.eps_max = 0.5; }, "joints[0].muscle.eps_max");
  expect_field([](PamRigConfig& c) { c.joints[0].muscle.dead_volume = 0.0; }, "joints[0].muscle.dead_volume");
  expect_field([](PamRigConfig& c) { c.joints[0].kappa0 = 0.3; }, "joints[0].kappa0");
  expect_field([](PamRigConfig& c) { c.joints[1].valve.critical_ratio = 1.2; }, "joints[1].valve.critical_ratio");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.laminar_ratio = 0.2; }, "joints[0].valve.laminar_ratio");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.bandwidth_hz = 0.0; }, "joints[0].valve.bandwidth_hz");
  expect_field([](PamRigConfig& c) { c.joints[0].valve.leakage_conductance = -1.0; },
               "joints[0].valve.leakage_conductance");
  expect_field([](PamRigConfig& c) { c.joints[0].friction.smoothing_velocity = 0.0; },
               "joints[0].friction.smoothing_velocity");
  expect_field([](PamRigConfig& c) { c.joints[1].hysteresis.elements = 0; }, "joints[1].hysteresis.elements");
  expect_field([](PamRigConfig& c) { c.polytropic_index = 2.0; }, "polytropic_index");
  expect_field([](PamRigConfig& c) { c.temperature = std::nan(""); }, "temperature");
  expect_field([](PamRigConfig& c) { c.supply_pressure = -1.0; }, "supply_pressure");
  expect_field([](PamRigConfig& c) { c.supply_schedule = {{0.0, 0.0}, {1e5, 2e5}}; }, "supply_schedule.t");
  expect_field([](PamRigConfig& c) { c.initial_pressure = 5e5; }, "initial_pressure");
  expect_field([](PamRigConfig& c) { c.q0 = {1.5, 0.0}; }, "q0[0]");
  expect_field([](PamRigConfig& c) { c.q0 = {0.0}; }, "q0");
  expect_field([](PamRigConfig& c) { c.payload = -0.1; }, "payload");
  expect_field([](PamRigConfig& c) { c.joints.resize(3); }, "joints");
  // Gravity the muscles cannot balance at q0 within [0, supply]: the paper's heavy arm upright.
  expect_field(
      [](PamRigConfig& c) {
        c.arm.gravity = true;
        c.q0 = {0.0, 0.0};
      },
      "initial_pressure (joint 0)");
}
