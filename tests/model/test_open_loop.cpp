// The rig model's open-loop responses (issue 18, item 1; docs/rig-volts.md "Open-loop
// responses"): valve volts steps into blocked and free joints, with the pressure time
// constants, the pressure rate per volt around the centre (the integrator between volts and
// torque), the centred-valve drift and the joint-angle response. Each test prints its
// measurements (the doc's table comes from `pamctl_tests --gtest_filter='OpenLoop.*'`) and
// checks them against the physics they must obey: choked-flow estimates, the conductance
// scaling, the opening map, monotonicity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

/// Open loop: joint 1's valve steps from the centre to `u1` at t_step, joint 2 stays centred.
class VoltsStep final : public Controller {
 public:
  VoltsStep(double u1, double t_step) : Controller(2, Eigen::VectorXd()), u1_(u1), t_step_(t_step) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "volts-step"; }
  void reset(const Measurement&, const ReferenceSample&) override {}
  ControlStatus update(double t, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
    u[0] = t >= t_step_ ? u1_ : 5.0;
    u[1] = 5.0;
    return ControlStatus::Ok;
  }

 private:
  double u1_, t_step_;
};

constexpr double kPatm = 101325.0;

/// The rig (default arm, or blocked: inertia 1e6 kg m²) at θ = 0, both muscles at p0 gauge.
Scenario rig(bool blocked, double p0, const std::string& valve = "") {
  std::string y = "plant: {type: pam-rig, initial_mode: equal, initial_pressure: " + std::to_string(p0);
  if (blocked) y += ", P1: 1.0e6, P2: 1.0e6";
  if (!valve.empty()) y += ", valve: {" + valve + "}";
  y += ", initial_q: [0, 0]}\nsimulation: {duration: 2.0, integrator: dopri5}\nmetrics: {from: 0}\n";
  return parse_scenario(y, "<open loop>");
}

struct OpenRun {
  SignalLog log;
  std::size_t t, p_ag, p_an, q, tau;
  [[nodiscard]] double at(std::size_t k, std::size_t c) const { return log.at(k, c); }
  [[nodiscard]] std::size_t rows() const { return log.rows(); }
  /// First time (≥ t0) at which column c crosses `level` in the direction `up`; NaN if never.
  [[nodiscard]] double crossing(std::size_t c, double level, bool up, double t0 = 0.0) const {
    for (std::size_t k = 0; k < rows(); ++k)
      if (at(k, t) >= t0 && (up ? at(k, c) >= level : at(k, c) <= level)) return at(k, t);
    return std::nan("");
  }
  [[nodiscard]] std::size_t row_at(double time) const {
    for (std::size_t k = 0; k < rows(); ++k)
      if (at(k, t) >= time - 1e-9) return k;
    return rows() - 1;
  }
};

OpenRun open_loop(const Scenario& s, double u1, double t_step, double duration) {
  Scenario sc = s;
  sc.simulation.duration = duration;
  const auto plant = make_plant(sc);
  const auto ref = make_reference(sc);
  VoltsStep c(u1, t_step);
  OpenRun r{simulate(*plant, *ref, c, sc.simulation).log, 0, 0, 0, 0, 0};
  r.t = r.log.index("t");
  r.p_ag = r.log.index("plant.P_ag1");
  r.p_an = r.log.index("plant.P_an1");
  r.q = r.log.index("q1");
  r.tau = r.log.index("plant.tau_m1");
  return r;
}

/// The time scale of choked filling, τ ≈ V / (n C p_ANR) (docs/rig-components.md §2).
double choked_time_scale(const PamRigConfig& c, double conductance) {
  const auto mc = pam::muscle_constants(c.joints[0].muscle);
  const double V = pam::muscle_volume(mc, c.joints[0].kappa0) + mc.dead_volume;
  const double p_anr = c.reference_density * c.gas_constant * c.reference_temperature;
  return V / (c.polytropic_index * conductance * p_anr);
}

}  // namespace

// Blocked joint, both muscles empty (atmospheric), 5 → 10 V: the agonist fills to the 4 bar
// supply. 63 % / 90 % times, against the choked-flow time scale; the same with the public MPYE
// driver's conductance (×0.23) must be ≈ 4.4 times slower (flow ∝ C).
TEST(OpenLoop, BlockedFillTimeConstantScalesWithConductance) {
  const double Ps = 4.0e5;
  double t63[2] = {0, 0}, t90[2] = {0, 0};
  const double C[2] = {2.75e-8, 6.2e-9};
  for (int i = 0; i < 2; ++i) {
    char valve[64];
    std::snprintf(valve, sizeof valve, "sonic_conductance: %.6g", C[i]);
    const Scenario s = rig(true, 0.0, valve);
    const OpenRun r = open_loop(s, 10.0, 0.01, i == 0 ? 0.3 : 1.0);
    t63[i] = r.crossing(r.p_ag, kPatm + 0.632 * Ps, true) - 0.01;
    t90[i] = r.crossing(r.p_ag, kPatm + 0.9 * Ps, true) - 0.01;
    const double est = choked_time_scale(s.plant.rig, C[i]);
    std::printf("[open loop] blocked fill 0 -> 4 bar, C = %.3g: t63 %.1f ms, t90 %.1f ms (choked estimate %.1f ms)\n",
                C[i], 1e3 * t63[i], 1e3 * t90[i], 1e3 * est);
    EXPECT_GT(t63[i], 0.3 * est);
    EXPECT_LT(t63[i], 2.0 * est);
    EXPECT_GT(t90[i], t63[i]);
  }
  EXPECT_NEAR(t63[1] / t63[0], C[0] / C[1], 0.25 * C[0] / C[1]);
}

// Blocked joint from the co-contracted rest (2 bar in both): 5 → 10 V fills the agonist to
// the supply and empties the antagonist; the exhaust is slower than the fill (smaller pressure
// ratio drives it: the flow is subsonic from p/p_atm < 1/b on).
TEST(OpenLoop, BlockedStepFromRestFillsAndExhausts) {
  const Scenario s = rig(true, 2.0e5);
  const OpenRun r = open_loop(s, 10.0, 0.01, 0.5);
  const double fill63 = r.crossing(r.p_ag, kPatm + 2.0e5 + 0.632 * 2.0e5, true) - 0.01;
  const double exh63 = r.crossing(r.p_an, kPatm + 2.0e5 * (1 - 0.632), false) - 0.01;
  const double exh90 = r.crossing(r.p_an, kPatm + 0.1 * 2.0e5, false) - 0.01;
  std::printf("[open loop] blocked 2 -> 4 bar fill t63 %.1f ms; 2 -> 0 bar exhaust t63 %.1f ms, t90 %.1f ms\n",
              1e3 * fill63, 1e3 * exh63, 1e3 * exh90);
  EXPECT_GT(fill63, 0.0);
  EXPECT_GT(exh63, fill63);
  EXPECT_GT(exh90, exh63);
}

// Small steps around the centre, blocked joint at rest: the initial pressure rate and torque
// rate per volt (volts set the *rate*: the integrator between the command and the torque that
// a second-order sliding surface does not have), and their ratio against the opening map.
TEST(OpenLoop, SmallStepsSetThePressureRate) {
  const Scenario s = rig(true, 2.0e5);
  const auto& v = s.plant.rig.joints[0].valve;
  double rate[3] = {0, 0, 0}, trate[3] = {0, 0, 0};
  const double du[3] = {0.5, 1.0, 2.0};
  for (int i = 0; i < 3; ++i) {
    const OpenRun r = open_loop(s, 5.0 + du[i], 0.01, 0.2);
    // Mean rates over 2 ms once the spool has settled (5 ms ≈ 3 spool time constants).
    const std::size_t a = r.row_at(0.015), b = r.row_at(0.017);
    const double dt = r.at(b, r.t) - r.at(a, r.t);
    rate[i] = (r.at(b, r.p_ag) - r.at(a, r.p_ag)) / dt;
    trate[i] = (r.at(b, r.tau) - r.at(a, r.tau)) / dt;
    const double open = pam::valve_opening(du[i] / 5.0, v.dead_band, v.blend);
    std::printf(
        "[open loop] blocked, step +%.1f V: dP_ag/dt %.0f bar/s (%.0f bar/s per V), dtau/dt %.1f N m/s (%.1f N m/s "
        "per V), opening %.3f\n",
        du[i], rate[i] / 1e5, rate[i] / 1e5 / du[i], trate[i], trate[i] / du[i], open);
    EXPECT_GT(rate[i], 0.0);
    EXPECT_GT(trate[i], 0.0);
  }
  // Flow ∝ opening at a fixed pressure ratio: the rates follow the opening map within 20 %.
  for (int i = 1; i < 3; ++i) {
    const double want =
        pam::valve_opening(du[i] / 5.0, v.dead_band, v.blend) / pam::valve_opening(du[0] / 5.0, v.dead_band, v.blend);
    EXPECT_NEAR(rate[i] / rate[0], want, 0.2 * want) << du[i];
  }
}

// A centred valve: the two muscles drift to the leakage equilibrium; the time scale of that
// drift (V / (n C_leak p_ANR) to first order) is what a sensorless rig holds with.
TEST(OpenLoop, CentredValveDriftsAtTheLeakageRate) {
  const Scenario s = rig(true, 3.5e5);
  const OpenRun r = open_loop(s, 5.0, 100.0, 60.0);
  // Equilibrium: both edges leak alike, so P → the pressure at which supply inflow = exhaust outflow.
  const double p_end = r.at(r.rows() - 1, r.p_ag);
  const double p0 = r.at(0, r.p_ag);
  const double t63 = r.crossing(r.p_ag, p0 + 0.632 * (p_end - p0), p_end > p0);
  const double est = choked_time_scale(s.plant.rig, s.plant.rig.joints[0].valve.leakage_conductance);
  std::printf("[open loop] centred valve from 3.5 bar: drifts to %.2f bar gauge, t63 %.1f s (estimate %.1f s)\n",
              (p_end - kPatm) / 1e5, t63, est);
  EXPECT_LT(p_end, p0);
  EXPECT_GT(t63, 0.1 * est);
  EXPECT_LT(t63, 3.0 * est);
  EXPECT_NEAR(r.at(r.rows() - 1, r.p_an), p_end, 1e3);  // symmetric pair, symmetric drift
}

// Free joint (the rig's own arm) from the co-contracted rest. A held step runs the joint to
// the end of its stroke (the agonist at the supply, the antagonist at the atmosphere): the
// delay to 0.01 rad and the time to 0.5 rad. A pulse (+1 V for T, then centred) moves it to a
// new rest angle that grows with T (volts integrate into angle: there is no volts → angle gain),
// around which it swings on the closed chambers' pneumatic spring, lightly damped.
TEST(OpenLoop, FreeJointAngleResponse) {
  const Scenario s = rig(false, 2.0e5);
  double t05_prev = 1e9;
  for (const double du : {0.5, 1.0, 5.0}) {
    const OpenRun r = open_loop(s, 5.0 + du, 0.01, 2.0);
    const double t01 = r.crossing(r.q, 0.01, true) - 0.01;
    const double t05 = r.crossing(r.q, 0.5, true) - 0.01;
    double peak = 0.0;
    for (std::size_t k = 0; k < r.rows(); ++k) peak = std::max(peak, r.at(k, r.q));
    std::printf(
        "[open loop] free joint, step +%.1f V held: 0.01 rad after %.0f ms, 0.5 rad after %.0f ms, peak %.2f rad\n", du,
        1e3 * t01, 1e3 * t05, peak);
    EXPECT_GT(t05, t01);
    EXPECT_LT(t05, t05_prev);  // a wider opening is faster
    EXPECT_GT(peak, 1.2);      // the end of the stroke: θ R / l0 ≈ κ0 at 1.375 rad
    t05_prev = t05;
  }
  double rest[2] = {0, 0};
  const double T[2] = {0.05, 0.1};
  for (int i = 0; i < 2; ++i) {
    Scenario sc = s;
    sc.simulation.duration = 12.0;
    const auto plant = make_plant(sc);
    const auto ref = make_reference(sc);
    class Pulse final : public Controller {
     public:
      explicit Pulse(double T) : Controller(2, Eigen::VectorXd()), T_(T) {}
      [[nodiscard]] std::string_view name() const noexcept override { return "volts-pulse"; }
      void reset(const Measurement&, const ReferenceSample&) override {}
      ControlStatus update(double t, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
        u[0] = t >= 0.01 && t < 0.01 + T_ ? 6.0 : 5.0;
        u[1] = 5.0;
        return ControlStatus::Ok;
      }

     private:
      double T_;
    } c(T[i]);
    const SignalLog log = simulate(*plant, *ref, c, sc.simulation).log;
    const std::size_t cq = log.index("q1");
    // The rest: the mean over [6, 12] s. The closed chambers are a spring: the period of the
    // decaying swing around the rest (upward crossings) and its decay per period.
    double sum = 0.0;
    std::size_t cnt = 0;
    for (std::size_t k = 0; k < log.rows(); ++k)
      if (log.at(k, 0) >= 6.0) sum += log.at(k, cq), ++cnt;
    rest[i] = sum / static_cast<double>(cnt);
    std::vector<double> up, peaks;
    double pk = -1e9;
    for (std::size_t k = 1; k < log.rows(); ++k) {
      const double a = log.at(k - 1, cq) - rest[i], b = log.at(k, cq) - rest[i];
      pk = std::max(pk, b);
      if (a < 0.0 && b >= 0.0) {
        up.push_back(log.at(k, 0));
        if (up.size() > 1) peaks.push_back(pk);
        pk = -1e9;
      }
    }
    ASSERT_GE(up.size(), 3u) << "no swing";
    const double period = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
    const double decay = peaks.size() >= 2 ? peaks[1] / peaks[0] : std::nan("");
    const double zeta = std::log(1.0 / decay) / (2.0 * std::numbers::pi);
    std::printf(
        "[open loop] free joint, +1 V pulse of %.0f ms: rest %.3f rad; swing period %.2f s (%.2f Hz), peak ratio per "
        "period %.2f (damping ratio %.3f)\n",
        1e3 * T[i], rest[i], period, 1.0 / period, decay, zeta);
    EXPECT_GT(rest[i], 0.0);
    EXPECT_GT(zeta, 0.0);  // friction and the chambers' polytropic work damp it
    EXPECT_LT(zeta, 0.5);  // … lightly: the pair is a pneumatic spring
  }
  // A longer pulse moves it further; not twice as far: the centred valve's leakage pulls both
  // chambers towards the same equilibrium, and so the rest back towards θ = 0, over seconds.
  EXPECT_GT(rest[1], rest[0]);
}
