// The fault models of issue 34 (item 4), each on its own physics: a leaking or burst muscle, a
// partly blocked valve and a loose coupling on the PAM rig (PamArmPlant::derivative, through the
// scenario's `faults:` and make_plant), an encoder that slips or drifts in gain (the simulated
// sensors, in seeded rig runs); the six scenarios of scenarios/faults/ that inject them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/pam/plant.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;

namespace {

const std::filesystem::path kScenarios = PAMCTL_SOURCE_DIR "/scenarios";
using Kind = PamPlantFault::Kind;

/// The rig plant a scenario with these `faults:` builds (make_plant maps them to PamRigConfig::faults).
std::shared_ptr<const PamArmPlant> rig_plant(const std::string& faults, const std::string& plant = "") {
  const std::string list = faults.empty() ? "" : "faults: " + faults + "\n";  // "": the healthy rig
  const Scenario s = parse_scenario("plant: {type: pam-rig" + plant + "}\n" + list, "<faults>");
  auto rig = std::dynamic_pointer_cast<const PamArmPlant>(std::shared_ptr<const Plant>(make_plant(s)));
  if (!rig) throw std::runtime_error("make_plant did not build the PAM rig");
  return rig;
}

std::vector<double> derivative(const PamArmPlant& p, double t, const std::vector<double>& x,
                               const std::vector<double>& u) {
  std::vector<double> dx(p.state_size());
  p.derivative(t, x, u, dx);
  return dx;
}

/// Classic RK4 of the plant over [t0, t1] at step h with constant input u; calls `each(t, x)` per step.
template <class F>
void integrate(const PamArmPlant& p, double t0, double t1, double h, std::vector<double>& x,
               const std::vector<double>& u, F each) {
  const std::size_t N = x.size();
  std::vector<double> k1(N), k2(N), k3(N), k4(N), y(N);
  for (double t = t0; t < t1 - 1e-12; t += h) {
    p.derivative(t, x, u, k1);
    for (std::size_t i = 0; i < N; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    p.derivative(t + 0.5 * h, y, u, k2);
    for (std::size_t i = 0; i < N; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    p.derivative(t + 0.5 * h, y, u, k3);
    for (std::size_t i = 0; i < N; ++i) y[i] = x[i] + h * k3[i];
    p.derivative(t + h, y, u, k4);
    for (std::size_t i = 0; i < N; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    each(t + h, x);
  }
}

/// The leak term of the polytropic chamber: (n/V) R T ṁ, ṁ the ISO 6358 flow (b = 0.5, r_lam = 0.999).
double leak_rate(const PamArmPlant& p, double C, double P, double V) {
  const auto& c = p.config();
  const pam::GasConstants g{c.reference_density, c.reference_temperature, c.temperature};
  const double md = pam::iso6358_mass_flow(C, P, c.atmospheric_pressure, 0.5, 0.999, g);
  return c.polytropic_index / V * (c.gas_constant * c.temperature * md);
}

const std::vector<double> kCentred{5.0, 5.0};

std::size_t col(const SignalLog& log, const std::string& name) { return log.index(name); }

}  // namespace

// ---- plant faults ------------------------------------------------------------------------

TEST(FaultModels, ScenarioFaultsReachThePlantConfig) {
  const auto p = rig_plant(
      "[{type: muscle-leak, joint: 2, muscle: antagonist, start: 1, end: 3, value: 1.0e-9, ramp: 0.5},"
      " {type: muscle-burst, start: 2}, {type: valve-blockage, value: 0.3}, {type: coupling-backlash, value: 0.02},"
      " {type: encoder-slip, value: 0.01}, {type: supply-loss, start: 4}]");
  const auto& f = p->config().faults;
  ASSERT_EQ(f.size(), 4u);  // the encoder and supply faults are not the plant's
  EXPECT_EQ(f[0].kind, Kind::Leak);
  EXPECT_EQ(f[0].joint, 1u);
  EXPECT_TRUE(f[0].antagonist);
  EXPECT_EQ(f[0].start, 1.0);
  EXPECT_EQ(f[0].end, 3.0);
  EXPECT_EQ(f[0].value, 1.0e-9);
  EXPECT_EQ(f[0].ramp, 0.5);
  EXPECT_EQ(f[1].kind, Kind::Leak);  // a burst: an abrupt leak, by default as large as the open valve edge
  EXPECT_FALSE(f[1].antagonist);
  EXPECT_EQ(f[1].value, 2.75e-8);
  EXPECT_EQ(f[1].value, p->config().joints[0].valve.sonic_conductance);
  EXPECT_EQ(f[1].ramp, 0.0);
  EXPECT_EQ(f[2].kind, Kind::Blockage);
  EXPECT_EQ(f[2].value, 0.3);
  EXPECT_EQ(f[3].kind, Kind::Backlash);
  EXPECT_EQ(f[3].value, 0.02);
}

TEST(FaultModels, AnInactiveFaultLeavesTheDerivativeBitIdentical) {
  // Before onset the fault path (PamArmPlant::faulty_rates) runs with zero leak, unit scale and
  // no gap: x·1 and x − 0 are exact, so it gives the healthy derivative bit for bit, for both valve types.
  for (const std::string valve : {"", ", valve: {type: pressure}"}) {
    const auto healthy = rig_plant("", valve);
    const auto faulty = rig_plant(
        "[{type: muscle-leak, value: 1.0e-9, start: 5}, {type: valve-blockage, joint: 2, value: 0.5, start: 5},"
        " {type: coupling-backlash, value: 0.05, start: 5}]",
        valve);
    std::vector<double> x(healthy->state_size());
    healthy->initial_state(x);
    x[2] = 0.3;
    x[healthy->offset(0) + 2] = 0.4;  // spool open (flow) / lagged command (pressure)
    x[healthy->offset(1) + 2] = -0.7;
    for (const double t : {0.0, 4.999}) {
      const auto a = derivative(*healthy, t, x, {8.0, 2.0}), b = derivative(*faulty, t, x, {8.0, 2.0});
      for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << valve << " state " << i << " at t = " << t;
    }
    // and after onset it differs
    const auto a = derivative(*healthy, 5.0, x, {8.0, 2.0}), b = derivative(*faulty, 5.0, x, {8.0, 2.0});
    EXPECT_NE(a[healthy->offset(0)], b[healthy->offset(0)]) << valve;
  }
}

TEST(FaultModels, LeakRateIsTheIso6358FlowAndThePressureFallsToAtmosphere) {
  const double C = 1.0e-9;
  const auto healthy = rig_plant("");
  const auto leak = rig_plant("[{type: muscle-leak, value: 1.0e-9}]");
  std::vector<double> x(leak->state_size());
  leak->initial_state(x);
  const std::size_t o = leak->offset(0);
  const double patm = leak->config().atmospheric_pressure, p0 = x[o];
  ASSERT_GT(p0 - patm, 1e5);
  // At rest with the valve centred the only difference is the leak's term in Ṗ_ag.
  const auto a = derivative(*healthy, 0.0, x, kCentred), b = derivative(*leak, 0.0, x, kCentred);
  const double V = leak->volumes(x, 0).ag;
  EXPECT_NEAR(a[o] - b[o], leak_rate(*leak, C, p0, V), 1e-9 * leak_rate(*leak, C, p0, V));
  EXPECT_GT(a[o] - b[o], 0.0);
  EXPECT_EQ(a[o + 1], b[o + 1]);  // the antagonist does not leak
  // Integrated (valve centred, the arm free): the agonist's gauge pressure falls towards 0;
  // at every step the leak takes its ISO 6358 flow at the chamber's pressure.
  double worst = 0.0;
  integrate(*leak, 0.0, 3.0, 1e-4, x, kCentred, [&](double t, const std::vector<double>& s) {
    const auto h = derivative(*healthy, t, s, kCentred), f = derivative(*leak, t, s, kCentred);
    const double want = leak_rate(*leak, C, std::max(s[o], 1.0), leak->volumes(s, 0).ag);
    worst = std::max(worst, std::abs((h[o] - f[o]) - want) / std::max(want, 1.0));
  });
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(x[o] - patm, 0.05 * (p0 - patm)) << "P_ag after 3 s: " << x[o];
  EXPECT_GT(x[o] - patm, -0.01 * (p0 - patm));  // a leak to atmosphere does not pull it below
}

TEST(FaultModels, AGrowingLeakRampsItsConductanceLinearly) {
  const auto leak = rig_plant("[{type: muscle-leak, muscle: antagonist, start: 1, value: 2.0e-9, ramp: 2}]");
  const auto healthy = rig_plant("");
  std::vector<double> x(leak->state_size());
  leak->initial_state(x);
  const std::size_t o = leak->offset(0) + 1;
  const double full = leak_rate(*leak, 2.0e-9, x[o], leak->volumes(x, 0).an);
  for (const double t : {1.0, 1.5, 2.0, 2.5, 3.0, 4.0}) {
    const double lost = derivative(*healthy, t, x, kCentred)[o] - derivative(*leak, t, x, kCentred)[o];
    EXPECT_NEAR(lost, full * std::min(1.0, (t - 1.0) / 2.0), 1e-9 * full) << "t = " << t;
  }
}

TEST(FaultModels, ABurstEmptiesTheMuscleWithinTensOfMilliseconds) {
  const auto burst = rig_plant("[{type: muscle-burst, joint: 2, start: 0}]");
  std::vector<double> x(burst->state_size());
  burst->initial_state(x);
  const std::size_t o = burst->offset(1);
  const double patm = burst->config().atmospheric_pressure, g0 = x[o] - patm;
  double t10 = -1.0;  // first time the gauge pressure is below 10 % of its initial value
  integrate(*burst, 0.0, 0.1, 1e-5, x, kCentred, [&](double t, const std::vector<double>& s) {
    if (t10 < 0.0 && s[o] - patm < 0.1 * g0) t10 = t;
  });
  ASSERT_GT(t10, 0.0) << "still " << x[o] - patm << " Pa gauge after 100 ms";
  EXPECT_LT(t10, 0.05);
  EXPECT_GT(t10, 0.002);  // not instantaneous: the chamber's mass leaves through a finite orifice
  EXPECT_LT(x[o] - patm, 0.01 * g0);
}

TEST(FaultModels, ABlockageScalesTheFillRate) {
  for (const std::string valve : {"", ", valve: {type: pressure}"}) {
    const auto healthy = rig_plant("", valve);
    const auto blocked = rig_plant("[{type: valve-blockage, value: 0.25}]", valve);
    std::vector<double> x(healthy->state_size());
    healthy->initial_state(x);
    const std::size_t o = healthy->offset(0);
    x[o] = healthy->config().atmospheric_pressure + 0.5e5;  // at rest, agonist low: it fills
    if (valve.empty()) x[o + 2] = 1.0;                      // spool fully open
    const std::vector<double> u{10.0, 5.0};
    const auto a = derivative(*healthy, 0.0, x, u), b = derivative(*blocked, 0.0, x, u);
    ASSERT_GT(a[o], 1e5) << valve;
    EXPECT_NEAR(b[o] / a[o], 0.25, 1e-12) << valve;
    EXPECT_NEAR(b[o + 1] / a[o + 1], 0.25, 1e-12) << valve;  // the antagonist's exhaust too
    EXPECT_EQ(b[o + 2], a[o + 2]);                           // the spool (command lag) is not blocked
  }
}

TEST(FaultModels, BacklashTransmitsNoTorqueInsideTheBandAndTheEdgeTorqueBeyond) {
  const double w = 0.04;
  const auto healthy = rig_plant("");
  const auto loose =
      rig_plant("[{type: coupling-backlash, joint: 1, value: 0.04}, {type: coupling-backlash, joint: 2, value: 0.04}]");
  std::vector<double> x(healthy->state_size());
  healthy->initial_state(x);  // pressures balance the muscle torque at q0 = (0.5, 0.5)
  const std::size_t n = 2;
  // Inside the band: the joints moved 0.015 rad from the pair's equilibrium (< w/2). The healthy
  // rig pulls them back; the loose coupling transmits nothing (no gravity, at rest: q̈ = 0).
  x[0] = 0.515;
  x[1] = 0.485;
  ASSERT_LT(healthy->muscle_torque(x, 0), -1e-3);
  ASSERT_GT(healthy->muscle_torque(x, 1), 1e-3);
  const auto a = derivative(*healthy, 0.0, x, kCentred), b = derivative(*loose, 0.0, x, kCentred);
  EXPECT_GT(std::abs(a[n]), 1e-3);
  EXPECT_GT(std::abs(a[n + 1]), 1e-3);
  EXPECT_EQ(b[n], 0.0);
  EXPECT_EQ(b[n + 1], 0.0);
  // Beyond it (0.05 rad > w/2): the pulley presses on the band's edge, where the muscles are
  // 0.02 rad closer to their equilibrium than the joint: τ = τ_m(q ∓ w/2).
  x[0] = 0.55;
  x[1] = 0.45;
  const auto c = derivative(*loose, 0.0, x, kCentred);
  std::vector<double> edge = x;
  edge[0] -= 0.5 * w;
  edge[1] += 0.5 * w;
  Eigen::VectorXd q(2), dq = Eigen::VectorXd::Zero(2), tau(2), ddq(2);
  q << x[0], x[1];
  tau << loose->muscle_torque(edge, 0), loose->muscle_torque(edge, 1);
  ASSERT_LT(tau[0], -1e-3);
  ASSERT_GT(tau[1], 1e-3);
  loose->arm().forward_dynamics(q, dq, tau, ddq);
  EXPECT_NEAR(c[n], ddq[0], 1e-9 * std::abs(ddq[0]));
  EXPECT_NEAR(c[n + 1], ddq[1], 1e-9 * std::abs(ddq[1]));
  const auto h = derivative(*healthy, 0.0, x, kCentred);
  EXPECT_LT(std::abs(c[n]), std::abs(h[n]));  // less restoring torque than the tight coupling
}

TEST(FaultModels, ThePlantFaultPathAllocatesNothing) {
  const auto p = rig_plant(
      "[{type: muscle-leak, value: 1.0e-9, ramp: 1}, {type: valve-blockage, joint: 2, value: 0.5},"
      " {type: coupling-backlash, value: 0.05}]");
  std::vector<double> x(p->state_size()), dx(p->state_size());
  p->initial_state(x);
  const std::vector<double> u{7.0, 3.0};
  p->derivative(0.5, x, u, dx);
  const pamctl::testing::AllocationCounter count;
  for (int k = 0; k < 100; ++k) p->derivative(0.01 * k, x, u, dx);
  EXPECT_EQ(count.count(), 0u);
}

// ---- sensor faults (seeded rig runs) -----------------------------------------------------

TEST(FaultModels, EncoderSlipOffsetsTheReadingByExactlyTheValue) {
  // The rig's 14400-count encoder, no noise: from onset the reading is the quantised angle − value.
  const Scenario s = parse_scenario(
      "plant: {type: pam-rig}\nsimulation: {duration: 1.5}\nmetrics: {from: 0}\n"
      "faults: [{type: encoder-slip, joint: 1, start: 1.0, value: 0.01}]\n",
      "<slip>");
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  const double lsb = 2.0 * std::numbers::pi / static_cast<double>(14400);
  const std::size_t cm = col(r.sim.log, "meas.q1"), cq = col(r.sim.log, "q1"), cm2 = col(r.sim.log, "meas.q2");
  const std::size_t cq2 = col(r.sim.log, "q2");
  std::size_t after = 0;
  for (std::size_t k = 0; k < r.sim.log.rows(); ++k) {
    const double t = r.sim.log.at(k, 0), q = std::nearbyint(r.sim.log.at(k, cq) / lsb) * lsb;
    ASSERT_EQ(r.sim.log.at(k, cm), t >= 1.0 ? q - 0.01 : q) << "t = " << t;
    ASSERT_EQ(r.sim.log.at(k, cm2), std::nearbyint(r.sim.log.at(k, cq2) / lsb) * lsb);  // joint 2 intact
    after += t >= 1.0 ? 1 : 0;
  }
  EXPECT_GT(after, 400u);
}

TEST(FaultModels, EncoderGainDriftGrowsLinearly) {
  const Scenario s = parse_scenario(
      "plant: {type: pam-rig}\nsensors: {encoder_counts: 0}\nsimulation: {duration: 3}\nmetrics: {from: 0}\n"
      "faults: [{type: encoder-gain, joint: 2, start: 1.0, value: 0.05}]\n",
      "<gain>");
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  const std::size_t cm = col(r.sim.log, "meas.q2"), cq = col(r.sim.log, "q2");
  double worst = 0.0;
  std::size_t checked = 0;
  for (std::size_t k = 0; k < r.sim.log.rows(); ++k) {
    const double t = r.sim.log.at(k, 0), q = r.sim.log.at(k, cq), y = r.sim.log.at(k, cm);
    ASSERT_EQ(y, t < 1.0 ? q : q * (1.0 + 0.05 * (t - 1.0))) << "t = " << t;
    if (t < 1.0 || std::abs(q) < 0.05) continue;
    worst = std::max(worst, std::abs((y / q - 1.0) - 0.05 * (t - 1.0)));  // gain − 1 = value (t − start)
    ++checked;
  }
  EXPECT_GT(checked, 500u);
  EXPECT_LT(worst, 1e-12);
}

// ---- the scenarios -----------------------------------------------------------------------

TEST(FaultModels, EveryNewFaultScenarioRunsThroughItsOnset) {
  for (const char* name :
       {"muscle-leak", "muscle-burst", "valve-blockage", "encoder-slip", "encoder-gain", "coupling-backlash"}) {
    Scenario s = load_scenario(kScenarios / "faults" / (std::string(name) + ".yaml"));
    ASSERT_EQ(s.simulation.faults.size(), 1u) << name;
    EXPECT_EQ(to_string(s.simulation.faults[0].type), name);
    EXPECT_EQ(s.simulation.faults[0].start, 6.0) << name;
    s.simulation.duration = 7.0;
    s.metrics.t_to = 7.0;
    const auto r = simulate_scenario(s, false);
    EXPECT_FALSE(r.sim.aborted) << name << ": " << r.sim.abort_reason;
    EXPECT_EQ(r.sim.log.rows(), 7001u) << name;
  }
}
