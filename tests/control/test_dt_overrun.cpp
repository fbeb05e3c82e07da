// The dt contract after an overrun (issue 33, "dt contract"; controller.hpp): the real-time loop
// with `--overrun skip` (src/hw/rt_loop.cpp) passes dt = (k − k_prev)·Ts after it drops periods.
// For every registered controller type on the paper's two-link arm, an overrun of k = 1..5
// skipped periods gives, at the same t, the command a fixed-period run gives, within a bound
// stated per law below.
//
// Open loop, so the two runs see exactly the same signals: a smooth reference with exact
// derivatives and a measurement slightly off it. Instance A is updated every period Ts; instance
// B is the same law, updated at the same samples except that after T0 it skips k periods and its
// next update gets dt = (k+1)·Ts at the same t as A's. Compared: the command at that resumed
// sample ("first") and over the next kWindow samples ("after"). A third instance C is B given
// dt = Ts at the resumed sample (a law that ignored dt): the self-check that the bounds assert
// something — for every law that reads dt, C must exceed the "after" bound (fcmac-smc aside:
// its learning is per sample, see below).
//
// The PAM rig is not used: the laws are the same classes there (PamDrive only turns their
// torque into volts), and the two-link arm needs no pressures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "pamctl/control/registry.hpp"
#include "pamctl/io/scenario.hpp"

using namespace pamctl;

namespace {

constexpr int kWarmup = 1000;  // T0 = kWarmup·Ts: the adaptive states have moved off their start
constexpr int kWindow = 50;    // samples compared after the resumed one
constexpr int kMaxSkip = 5;

// q_d: a slow two-tone sinusoid per joint, with exact derivatives; q = q_d + a slower offset
// (the tracking error a working law leaves), q̇ its exact derivative. Amplitudes keep s inside
// every law's premise range.
void signals_at(double t, Measurement& m, ReferenceSample& r) {
  for (Eigen::Index j = 0; j < 2; ++j) {
    const double w = 2.0 * std::numbers::pi * (0.5 + 0.2 * static_cast<double>(j));
    const double a = 0.4, ph = static_cast<double>(j);
    r.q[j] = a * std::sin(w * t + ph);
    r.dq[j] = a * w * std::cos(w * t + ph);
    r.ddq[j] = -a * w * w * std::sin(w * t + ph);
    const double we = 0.6 * w, b = 0.02;
    m.q[j] = r.q[j] + b * std::sin(we * t + 0.5) + 0.01;
    m.dq[j] = r.dq[j] + b * we * std::cos(we * t + 0.5);
  }
}

enum class Resume { Elapsed, IgnoreDt };

// The commands of one run at samples kWarmup + 1 .. kWarmup + kMaxSkip + 1 + kWindow, indexed
// from kWarmup + 1; the skipped samples hold an empty vector (skip = 0: every period).
std::vector<Eigen::VectorXd> run(const Scenario& s, int skip, Resume resume) {
  auto c = make_controller(s);
  const double Ts = s.simulation.period;
  Measurement m(2);
  ReferenceSample r(2);
  signals_at(0.0, m, r);
  c->reset(m, r);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
  std::vector<Eigen::VectorXd> out;
  const int resumed = kWarmup + skip + 1;
  for (int i = 0; i <= kWarmup + kMaxSkip + 1 + kWindow; ++i) {
    if (i > kWarmup && i < resumed) {  // a skipped period
      out.emplace_back();
      continue;
    }
    double dt = Ts;
    if (i == resumed && skip > 0 && resume == Resume::Elapsed) dt = static_cast<double>(skip + 1) * Ts;
    const double t = static_cast<double>(i) * Ts;
    signals_at(t, m, r);
    EXPECT_EQ(c->update(t, dt, m, r, u), ControlStatus::Ok) << s.controller.type << " at sample " << i;
    if (i > kWarmup) out.push_back(u);
  }
  return out;
}

struct Worst {
  double first = 0.0;  ///< max_j |u_B − u_A| at the resumed sample
  double after = 0.0;  ///< the same over the kWindow samples after it
};

// a, b as run() returns them; the resumed sample is index k (sample kWarmup + k + 1).
Worst worst_difference(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b, int k) {
  const auto K = static_cast<std::size_t>(k);
  Worst w;
  w.first = (a[K] - b[K]).cwiseAbs().maxCoeff();
  for (std::size_t i = K + 1; i <= K + kWindow; ++i) w.after = std::max(w.after, (a[i] - b[i]).cwiseAbs().maxCoeff());
  return w;
}

// Bounds on |u_B − u_A| [N m] as functions of the skip k, per law, each "first" (the resumed
// sample) and "after" (the kWindow samples after it): c1·k + c2·k(k+1)/2. A first-order term c1·k
// is what a law that loses or misplaces k periods of a rate shows; a law integrating over the
// elapsed dt (forward or backward Euler) differs only by the re-sampling of its rate, Σ_{i=1..k}
// i·Ts²·|rate'| = Ts²·|rate'|·k(k+1)/2: second order. Ts = 1 ms (SimulationConfig::period, as in
// paper-steps). The numbers in [] are the worst measured at k = 1 and k = 5 (printed below).
//
// * smc, ctc, excitation: static maps of (t, measurement, reference); dt is not read. B's command
//   equals A's bit for bit: bound 0. A dt-ignoring law cannot differ: the self-check does not
//   apply. [0, 0]
// * pid (velocity derivative, the default): integ += e_k·dt_k (the rectangle over [t_{k−1}, t_k]
//   with the value at t_k). One step of (k+1)·Ts against k+1 steps of Ts differs by
//   Ts·Σ_i (e_k − e_i) ≤ Ts²·|ė|max·k(k+1)/2, times Ki: with |ė| ≤ 0.02·0.6·2π·0.7 = 0.053 rad/s
//   here and Ki ≤ 200, c2 = 1e-6·0.053·200 = 1.06e-5 N m: bound c2 = 1.1e-5, persistent (an
//   integrator). [5.5e-6, 8.3e-5 = 5.5e-6·15] A dt-ignoring integrator misses k·Ts·|e|·Ki,
//   first order. [4.7e-3·k]
// * sta: v is integrated after the command, v += dt_k·(−k2 sgn s_k): the command at t_k holds the
//   integral up to t_{k−1} (one sample of lag, as with a fixed period). After the skip that lag
//   is (k+1)·Ts for one sample, so the first command misses k·Ts·k2·|sgn s|: c1 = Ts·max k2 =
//   0.1 [0.05·k: joint 1's v sits at its clamp v_max, joint 2 has k2 = 50]. The update then adds
//   (k+1)·Ts·k2 and the integral is whole again: afterwards only a sign change of s inside the
//   skipped interval (none in these signals) or the clamp could differ, so "after" is rounding:
//   1e-9·k. [3.6e-15] A dt-ignoring v keeps the k·Ts·k2 deficit. [0.05·k]
// * eafsmc: forward Euler over the elapsed interval, θ_k = θ_{k−1} + dt_k·θ̇(t_{k−1}) (eq 31).
//   One long step uses the rate at t_{k−1} for the whole interval where k+1 steps re-sample it:
//   |Δθ| ≈ Ts²·|θ̈|·k(k+1)/2, second order, persistent; the command (eq 26) is smooth in θ. The
//   open-loop signals drive θ far (|u| ≈ 850 N m), so c2 = 1 N m (about 1.2e-3·max|u|) [0.65,
//   6.8 = 0.45·15; the ratio to k(k+1)/2 falls with k]. dt-ignoring: first order. [10·k]
// * fsmc: a fixed rule table; dt enters only ṡ's filter (backward Euler, a = dt/(τ + dt), on the
//   mean slope (s_k − s_{k−1})/dt_k; τ = 8 ms). Its ramp lag τ·s̈ does not depend on the step, so
//   one long step differs from k+1 short ones by a re-sampling term, second order; the command
//   sees it through sat(G_ds ṡ): c2 = 1e-4. [3.6e-5, 3.9e-4 = 2.6e-5·15] dt-ignoring (the slope
//   over (k+1)·Ts divided by Ts): first order. [2.3e-2·k]
// * sofsmc, asofsmc: the rule table's correction U −= η p ξ(k − d) is per SAMPLE (η a rate per
//   sample, d a delay in samples: Chang's discrete law); only the leakage (off by default) and
//   ṡ's filter read dt. After a skip the table has had k corrections fewer than A's: the command
//   differs by k·G_u·η·|p·ξ| for ever, first order — with G_u·η = 1 N m and |p| ≈ 0.02 on these
//   signals, c1 = 0.03 (about 6e-4·max|u| per skipped period). [0.022·k, 0.024·k] This is the
//   per-sample law's own behaviour, not a proof that it integrates over time. The self-check
//   still separates the dt-ignoring variant, through ṡ's filter. [0.071·k, 0.075·k]
// * fcmac-smc (feedback-error law, the default): w += η/n_l·u_SMC·b per SAMPLE (η per sample),
//   as the FSMC family: k increments fewer after a skip; ṡ's filter (exact ZOH factor
//   1 − e^{−dt/τ}) reads dt. c1 = 0.05 (about 1.8e-3·max|u| per skipped period) [0.0343·k,
//   0.0345·k]. A dt-ignoring variant differs by the same (the learning does not read dt and the
//   filter's share is 1e-4 of it): the self-check cannot separate them, so it is off. Its
//   Lyapunov law (dw/dt = Γ(−s b − σ w), forward Euler with dt) would be the eafsmc case.
struct Bound {
  double first_c1, first_c2;  ///< |Δu| at the resumed sample ≤ c1·k + c2·k(k+1)/2
  double after_c1, after_c2;  ///< |Δu| over the kWindow samples after it
  bool integrates;            ///< the dt-ignoring variant must exceed the "after" bound
  [[nodiscard]] double first(int k) const { return first_c1 * k + first_c2 * k * (k + 1) / 2.0; }
  [[nodiscard]] double after(int k) const { return after_c1 * k + after_c2 * k * (k + 1) / 2.0; }
};

const std::map<std::string, Bound>& bounds() {
  static const std::map<std::string, Bound> b{
      {"smc", {0, 0, 0, 0, false}},          {"ctc", {0, 0, 0, 0, false}},
      {"excitation", {0, 0, 0, 0, false}},   {"pid", {0, 1.1e-5, 0, 1.1e-5, true}},
      {"sta", {0.1, 0, 1e-9, 0, true}},      {"eafsmc", {0, 1.0, 0, 1.0, true}},
      {"fsmc", {0, 1e-4, 0, 1e-4, true}},    {"sofsmc", {0.03, 0, 0.03, 0, true}},
      {"asofsmc", {0.03, 0, 0.03, 0, true}}, {"fcmac-smc", {0.05, 0, 0.05, 0, false}},
  };
  return b;
}

}  // namespace

TEST(DtOverrun, EveryLawAfterSkippedPeriodsGivesTheFixedPeriodCommand) {
  for (const auto& type : controller_types()) {
    const auto it = bounds().find(type);
    ASSERT_NE(it, bounds().end()) << type << ": a registered law without an overrun bound; derive one above";
    const Bound& bound = it->second;
    const Scenario s = parse_scenario("controller: {type: " + type + "}\n", "t.yaml");
    ASSERT_EQ(s.plant.type, "two-link") << type;
    const auto a = run(s, 0, Resume::Elapsed);  // A: every period
    for (int k = 1; k <= kMaxSkip; ++k) {
      const auto b = run(s, k, Resume::Elapsed);
      const auto c = run(s, k, Resume::IgnoreDt);
      double umax = 0.0;
      for (std::size_t i = static_cast<std::size_t>(k); i <= static_cast<std::size_t>(k + kWindow); ++i)
        umax = std::max(umax, a[i].cwiseAbs().maxCoeff());
      const Worst w = worst_difference(a, b, k), wc = worst_difference(a, c, k);
      std::printf(
          "dt-overrun %-10s k=%d  max|u|=%.4g  first %.3e (bound %.3e)  after %.3e (bound %.3e)  "
          "dt-ignoring first %.3e after %.3e\n",
          type.c_str(), k, umax, w.first, bound.first(k), w.after, bound.after(k), wc.first, wc.after);
      EXPECT_LE(w.first, bound.first(k)) << type << " k=" << k;
      EXPECT_LE(w.after, bound.after(k)) << type << " k=" << k;
      if (bound.integrates) {
        EXPECT_GT(wc.after, bound.after(k)) << type << " k=" << k << ": the bound asserts nothing";
      }
    }
  }
}
