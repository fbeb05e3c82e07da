// The fault diagnosis (src/fdi/, docs/fault-diagnosis.md): the CUSUM test against its theory,
// each residual zero (to noise) on the nominal model and moved by its fault, the signature
// table, and the diagnosis in the loop on the fault scenarios.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "../alloc_counter.hpp"
#include "pamctl/fdi/chamber_residual.hpp"
#include "pamctl/fdi/cusum.hpp"
#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/fdi/isolation.hpp"
#include "pamctl/fdi/motion_residual.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {
namespace {

using fdi::Component;

// Mean run length of one CUSUM on white unit Gaussian noise until its first alarm.
double mean_run_length(const fdi::CusumParams& p, double mean, int runs, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(mean, 1.0);
  double total = 0.0;
  for (int r = 0; r < runs; ++r) {
    fdi::Cusum c(p);
    int k = 1;
    while (!c.update(z(rng)) && k < 10000000) ++k;
    total += k;
  }
  return total / runs;
}

TEST(Cusum, FalseAlarmRunLengthMatchesSiegmund) {
  // Two-sided: the first alarm of either side comes after about half of one side's ARL0.
  const fdi::CusumParams p{0.5, 4.0};
  const double predicted = 0.5 * fdi::arl0(p);
  const double measured = mean_run_length(p, 0.0, 400, 1);
  EXPECT_GT(measured, 0.7 * predicted) << "predicted " << predicted;
  EXPECT_LT(measured, 1.3 * predicted) << "predicted " << predicted;
}

TEST(Cusum, DetectionDelayOfAChangeMatchesTheory) {
  const fdi::CusumParams p{1.0, 12.0};
  const double mu = 3.0;
  const double delay = mean_run_length(p, mu, 200, 2);
  EXPECT_NEAR(delay, (p.threshold + 1.166) / (mu - p.drift), 1.5);
  fdi::Cusum c(p);
  for (int k = 0; k < 100; ++k) c.update(-mu);
  EXPECT_TRUE(c.alarm());
  EXPECT_EQ(c.sign(), -1);
  EXPECT_FALSE(c.update(std::nan("")));  // a non-finite sample changes nothing
}

TEST(Cusum, ThresholdForArl0InvertsArl0) {
  const double h = fdi::threshold_for_arl0(1.0, 3.6e7);  // 10 h at 1 kHz
  EXPECT_NEAR(0.5 * fdi::arl0({1.0, h}), 3.6e7, 3.6e7 * 1e-6);
  EXPECT_GT(h, 5.0);
  EXPECT_LT(h, 12.0);
}

TEST(FdiIsolation, SignatureTableNamesEachComponent) {
  std::vector<fdi::JointSignature> s(2);
  EXPECT_EQ(fdi::isolate(s).component, Component::None);
  s[1].encoder = 1;
  s[1].torque = -1;
  EXPECT_EQ(fdi::isolate(s).component, Component::Encoder);
  EXPECT_EQ(fdi::isolate(s).joint, 1u);
  s.assign(2, {});
  s[0].agonist = 1;
  s[0].antagonist = -1;
  EXPECT_EQ(fdi::isolate(s).component, Component::Valve);
  s[1].frozen = true;  // joint 2's reading stood still after moving: its encoder, whoever alarmed
  EXPECT_EQ(fdi::isolate(s).component, Component::Encoder);
  EXPECT_EQ(fdi::isolate(s).joint, 1u);
  s[1] = {};
  s[1].frozen = true;  // ... but a frozen reading alone is no alarm
  s[0] = {};
  EXPECT_EQ(fdi::isolate(s).component, Component::None);
  s.assign(2, {});
  s[0].antagonist = -1;  // a lone falling chamber, valve centred: a leak
  EXPECT_EQ(fdi::isolate(s).component, Component::MuscleAntagonist);
  s[0].antagonist = 1;  // a lone rising chamber: the valve fills it
  EXPECT_EQ(fdi::isolate(s).component, Component::Valve);
  s.assign(2, {});
  s[1].agonist = -1;  // open to the supply, filling in the model, falling in the measurement
  s[1].supply_side = 1;
  s[1].predicted_sum[0] = 2000.0;
  s[1].nu_sum[0] = -5000.0;
  EXPECT_EQ(fdi::isolate(s).component, Component::Supply);
  s[1].nu_sum[0] = -1000.0;  // filled less than predicted, but filled: a leak
  EXPECT_EQ(fdi::isolate(s).component, Component::MuscleAgonist);
  s.assign(2, {});
  s[0].torque = 1;
  EXPECT_EQ(fdi::isolate(s).component, Component::Coupling);
}

// Ten samples of evidence on chamber c (2 j + side) of the signatures: the raw residual, the supply
// hypotheses' deltas (every level the same here) and the valve-shut delta, in σ units.
void evidence(std::vector<fdi::JointSignature>& s, std::size_t c, double raw, double lost, double valve) {
  const double l[fdi::kSupplyHypotheses] = {lost, lost, lost, lost};
  for (int k = 0; k < 10; ++k) s[c / 2].evidence[c % 2].add(raw, l, valve);
}

TEST(FdiIsolation, TheHypothesesTellALostSupplyAShutValveAndAHoleApart) {
  // Joint 1's agonist alone falls (alarm −); joint 2's antagonist is open to the supply too.
  const auto lone = [] {
    std::vector<fdi::JointSignature> s(2);
    s[0].agonist = -1;
    return s;
  };
  std::vector<fdi::JointSignature> s = lone();  // every chamber open to the supply falls as a lost one would
  evidence(s, 0, -3.0, -3.0, -1.0);
  evidence(s, 1, 0.0, 0.0, 1.0);
  evidence(s, 3, -2.0, -2.0, 0.0);
  fdi::Isolation i = fdi::isolate(s, 2.0);
  EXPECT_EQ(i.component, Component::Supply);
  EXPECT_TRUE(i.settled);
  s = lone();  // joint 1's two chambers move as a valve passing less would; joint 2 as nominal
  evidence(s, 0, -3.0, -1.0, -3.0);
  evidence(s, 1, 1.0, 0.0, 1.0);
  evidence(s, 3, 0.0, -2.0, 0.0);
  i = fdi::isolate(s, 2.0);
  EXPECT_EQ(i.component, Component::Valve);
  EXPECT_EQ(i.joint, 0u);
  s = lone();  // the agonist alone: neither the supply nor the valve explains the rest
  evidence(s, 0, -3.0, -1.0, -1.0);
  evidence(s, 1, 0.0, 0.0, 1.5);
  evidence(s, 3, 0.0, -2.0, 0.0);
  i = fdi::isolate(s, 2.0);
  EXPECT_EQ(i.component, Component::MuscleAgonist);
  EXPECT_TRUE(i.settled);
  s = lone();  // falls faster than even a total loss of the supply would empty it: a hole
  evidence(s, 0, -6.0, -2.0, 0.0);
  EXPECT_EQ(fdi::isolate(s, 2.0).component, Component::MuscleAgonist);
  s = lone();  // nothing but the falling chamber, which a lost supply explains as well as a hole
  evidence(s, 0, -3.0, -3.0, 0.0);
  i = fdi::isolate(s, 2.0);
  EXPECT_EQ(i.component, Component::MuscleAgonist);
  EXPECT_FALSE(i.settled);  // the diagnoser waits for more samples (isolation_window_max)
  const fdi::HypothesisFit h = fdi::hypothesis_fit(s, 0, 0);
  EXPECT_NEAR(h.supply, 0.0, 1e-9);
  EXPECT_NEAR(h.muscle, 0.0, 1e-9);
  EXPECT_EQ(h.samples, 10u);
  s = lone();  // a lost supply's fall that is too small for its level (α < kSupplyShareMin): not it
  evidence(s, 0, -1.0, -4.0, 0.0);
  evidence(s, 3, -1.0, -4.0, 0.0);
  EXPECT_NE(fdi::isolate(s, 2.0).component, Component::Supply);
  s = lone();  // two falling chambers of one joint: the supply or the valve, never a muscle
  s[0].antagonist = -1;
  evidence(s, 0, -3.0, -3.0, -1.0);
  evidence(s, 1, -2.0, -2.0, 1.0);
  EXPECT_EQ(fdi::isolate(s, 2.0).component, Component::Supply);
}

// The rig model driven open loop by a command sequence; exact pressures and angles sampled at 1 kHz.
struct RigRun {
  std::vector<std::vector<double>> q, p, u;
};
RigRun run_rig(const PamArmPlant& plant, double duration) {
  const double Ts = 1e-3;
  const int sub = 8;
  std::vector<double> x(plant.state_size()), k(x.size());
  plant.initial_state(x);
  RigRun out;
  std::vector<double> u(plant.dof());
  for (int step = 0; step * Ts < duration; ++step) {
    const double t = step * Ts;
    for (std::size_t j = 0; j < plant.dof(); ++j) u[j] = 5.0 + 1.5 * std::sin(2.0 * M_PI * (1.0 + j) * t);
    std::vector<double> q(plant.dof()), p(2 * plant.dof());
    for (std::size_t j = 0; j < plant.dof(); ++j) q[j] = x[j];
    plant.sense_pressures(x, p.data());
    out.q.push_back(q);
    out.p.push_back(p);
    out.u.push_back(u);
    for (int s = 0; s < sub; ++s) {  // explicit Euler with small steps is enough for a reference
      for (int h = 0; h < 8; ++h) {
        plant.derivative(t, x, u, k);
        for (std::size_t i = 0; i < x.size(); ++i) x[i] += Ts / sub / 8 * k[i];
      }
    }
  }
  return out;
}

PamRigConfig rig_config() { return parse_scenario("plant: {type: pam-rig}\n", "rig.yaml").plant.rig; }

TEST(FdiChamberResidual, ZeroToNoiseOnTheNominalRig) {
  const PamRigConfig cfg = rig_config();
  const PamArmPlant plant(cfg);
  const RigRun run = run_rig(plant, 2.0);
  fdi::ChamberResidual r(cfg, 0.1);
  r.reset(run.q[0], run.p[0]);
  double worst = 0.0, fill = 0.0, sq = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 1; k < run.q.size(); ++k) {
    ASSERT_TRUE(r.update(run.q[k], run.u[k - 1], run.p[k], 1e-3));
    for (std::size_t c = 0; c < 4; ++c) {
      if (k > 50) {  // past the predictor's start
        worst = std::max(worst, std::abs(r.innovation(c)));
        sq += r.innovation(c) * r.innovation(c);
        ++count;
      }
      fill = std::max(fill, std::abs(r.predicted_change(c)));
    }
  }
  // The chambers fill and empty by hundreds of Pa per period; the predictor explains it to a few
  // tens of Pa (the plant's integration here and the predictor's linear angle between samples
  // differ): the RMS far below the 300 Pa floor of the residual's sigma.
  EXPECT_GT(fill, 300.0);
  EXPECT_LT(std::sqrt(sq / static_cast<double>(count)), 30.0);
  EXPECT_LT(worst, 600.0);  // measured 419 Pa, while the valve opens fast: two floors
  EXPECT_FALSE(r.update(run.q[1], run.u[0], std::vector<double>(4, std::nan("")), 1e-3));
}

TEST(FdiChamberResidual, TheHypothesesExplainALostSupplyAndStayQuietOnTheNominalRig) {
  PamRigConfig cfg = rig_config();
  cfg.initial_pressure = 0.5e5;  // below every supply level here
  PamRigConfig lost = cfg;
  lost.supply_pressure *= fdi::kSupplyLevels[1];  // the plant's supply at a quarter
  for (const PamRigConfig* plant_cfg : {&cfg, &lost}) {
    const PamArmPlant plant(*plant_cfg);
    const RigRun run = run_rig(plant, 1.0);
    fdi::ChamberResidual r(cfg, 0.1);  // the nominal model either way
    r.reset(run.q[0], run.p[0]);
    r.set_hypotheses(true);
    double raw = 0.0, left = 0.0, worst = 0.0;
    for (std::size_t k = 1; k < run.q.size(); ++k) {
      ASSERT_TRUE(r.update(run.q[k], run.u[k - 1], run.p[k], 1e-3));
      ASSERT_TRUE(r.hypotheses_valid());
      for (std::size_t c = 0; c < 4; ++c) {
        raw += r.raw(c) * r.raw(c);
        left += std::pow(r.raw(c) - r.lost_delta(c, 1), 2);
        worst = std::max(worst, std::abs(r.raw(c)));
      }
    }
    if (plant_cfg == &cfg) {
      EXPECT_LT(worst, 600.0);  // the one-step prediction from the readings: tens to hundreds of Pa
    } else {
      EXPECT_GT(std::sqrt(raw / 4000.0), 1000.0);  // the lost supply moves the raw residuals
      EXPECT_LT(left, 0.05 * raw);                 // and its quarter-level hypothesis explains them
    }
  }
  fdi::ChamberResidual off(cfg, 0.1);  // off (the default): nothing computed
  const PamArmPlant plant(cfg);
  const RigRun run = run_rig(plant, 0.01);
  off.reset(run.q[0], run.p[0]);
  ASSERT_TRUE(off.update(run.q[1], run.u[0], run.p[1], 1e-3));
  EXPECT_FALSE(off.hypotheses_valid());
}

TEST(FdiMotionResidual, ZeroOnTheExactArmAndTheExternalTorqueWhenOneActs) {
  const TwoLinkArm arm;
  fdi::MotionResidual m(arm, {100.0, 0.5, 0.1});
  const double Ts = 1e-3;
  Eigen::Vector2d q(0.5, 0.3), dq(0.0, 0.0), ddq, tau, ext(0.0, 0.0);
  m.reset(q, dq);
  double worst_nu = 0.0, worst_r = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    const double t = k * Ts;
    tau << 2.0 * std::sin(3.0 * t), 1.0 * std::cos(2.0 * t);
    if (k == 2000) ext << 0.0, 0.5;
    for (int s = 0; s < 20; ++s) {  // the true arm, finely integrated
      arm.forward_dynamics(q, dq, tau + ext, ddq);
      q += Ts / 20 * dq;
      dq += Ts / 20 * ddq;
    }
    ASSERT_TRUE(m.update(q, dq, tau, Ts));
    if (k < 2000 && k > 100) {
      worst_nu = std::max(worst_nu, m.innovation().cwiseAbs().maxCoeff());
      worst_r = std::max(worst_r, m.torque_residual().cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst_nu, 1e-5);  // rad: the one-step prediction of the exact arm
  EXPECT_LT(worst_r, 0.02);   // N m: the rectangle rule at 1 ms
  EXPECT_NEAR(m.torque_residual()[1], 0.5, 0.02);
  EXPECT_NEAR(m.torque_residual()[0], 0.0, 0.02);
}

// A rig scenario with the diagnosis on, a fault, and the run's outcome.
RunOutcome fault_run(const std::string& fault, double duration = 8.0, const std::string& extra = "") {
  const std::string yaml =
      "plant: {type: pam-rig}\nsensors: {noise_std: 2.0e-4, noise_seed: 3}\n"
      "controller: {type: eafsmc}\nsimulation: {duration: " +
      std::to_string(duration) + "}\nfdi: {enabled: true}\n" + extra +
      (fault.empty() ? "" : "faults:\n  - " + fault + "\n");
  return simulate_scenario(parse_scenario(yaml, "fdi.yaml"), false);
}

TEST(FdiLoop, HealthyRigRaisesNoAlarm) {
  const RunOutcome r = fault_run("", 20.0);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_TRUE(r.sim.fdi.enabled);
  EXPECT_FALSE(r.sim.fdi.detected) << r.sim.fdi.detail;
  EXPECT_FALSE(r.sim.safe_state) << r.sim.fault_reason;
  EXPECT_LT(r.sim.fdi.peak_encoder, r.sim.fdi.threshold_encoder);
  EXPECT_LT(r.sim.fdi.peak_chamber, r.sim.fdi.threshold_chamber);
  EXPECT_LT(r.sim.fdi.peak_torque, r.sim.fdi.threshold_torque);
}

struct Case {
  const char* fault;
  const char* component;
  std::size_t joint;
  double max_delay;  // [s] from the onset at 6 s
};

TEST(FdiLoop, IsolatesEachFaultOfTheScenariosQuickly) {
  // Onset 6 s; the supervisor alone reacts 0.5-5 s later (docs/fault-diagnosis.md, the table).
  const Case cases[] = {
      {"{type: valve-stuck, joint: 1, start: 6.0, value: 7.0}", "valve", 1, 0.01},
      {"{type: supply-loss, joint: 1, start: 6.0, value: 0.0}", "supply", 1, 0.015},
      {"{type: muscle-burst, joint: 1, muscle: agonist, start: 6.0}", "muscle-agonist", 1, 0.01},
      {"{type: muscle-leak, joint: 2, muscle: antagonist, start: 6.0, value: 5.0e-9}", "muscle-antagonist", 2, 0.1},
      {"{type: valve-blockage, joint: 2, start: 6.0, value: 0.2}", "valve", 2, 0.03},
      {"{type: encoder-slip, joint: 1, start: 6.0, value: 0.02}", "encoder", 1, 0.005},
  };
  for (const Case& c : cases) {
    const RunOutcome r = fault_run(c.fault);
    ASSERT_FALSE(r.sim.aborted) << c.fault << ": " << r.sim.abort_reason;
    EXPECT_EQ(r.sim.fdi.component, c.component) << c.fault << ": " << r.sim.fdi.detail;
    if (std::string(c.component) != "supply") {
      EXPECT_EQ(r.sim.fdi.joint, c.joint) << c.fault;
    }
    EXPECT_TRUE(r.sim.safe_state) << c.fault;
    // Detected within max_delay; named and acted on within the isolation window after it (10 ms,
    // up to 50 ms while two explanations are within the margin).
    EXPECT_GE(r.sim.fdi.detection_time, 6.0) << c.fault << ": " << r.sim.fault_reason;
    EXPECT_LE(r.sim.fdi.detection_time, 6.0 + c.max_delay) << c.fault << ": " << r.sim.fault_reason;
    EXPECT_GE(r.sim.safe_state_time, r.sim.fdi.detection_time + 0.01 - 1e-9) << c.fault;
    EXPECT_LE(r.sim.safe_state_time, r.sim.fdi.detection_time + 0.05 + 1e-9) << c.fault << ": " << r.sim.fault_reason;
    EXPECT_NE(r.sim.fault_reason.find("fault diagnosis: "), std::string::npos) << r.sim.fault_reason;
  }
}

TEST(FdiLoop, AFrozenReadingWhileTheArmMovesIsTheEncoders) {
  // Without the frozen-reading rule (fdi.frozen_samples: 0) the chamber residuals see the stuck
  // encoder's wrong volumes first and name the valve; with it (the default) the encoder.
  const char* stuck = "{type: encoder-stuck, joint: 2, start: 6.0}";
  const auto run = [&](const char* fdi) {
    const std::string yaml =
        "plant: {type: pam-rig}\nsensors: {noise_std: 2.0e-4, noise_seed: 3}\ncontroller: {type: eafsmc}\n"
        "simulation: {duration: 8}\nfdi: " +
        std::string(fdi) + "\nfaults:\n  - " + stuck + "\n";
    return simulate_scenario(parse_scenario(yaml, "fdi.yaml"), false);
  };
  const RunOutcome off = run("{enabled: true, frozen_samples: 0}");
  EXPECT_EQ(off.sim.fdi.component, "valve") << off.sim.fdi.detail;
  const RunOutcome r = run("{enabled: true}");
  EXPECT_EQ(r.sim.fdi.component, "encoder") << r.sim.fdi.detail;
  EXPECT_EQ(r.sim.fdi.joint, 2u);
  EXPECT_EQ(r.sim.safe_state_time, off.sim.safe_state_time) << "the rule relabels, it does not detect";
  EXPECT_LE(r.sim.safe_state_time, 6.05) << r.sim.fault_reason;
}

TEST(FdiLoop, ReportOnlyKeepsTheRunGoing) {
  const RunOutcome r =
      fault_run("{type: valve-stuck, joint: 1, start: 6.0, value: 7.0}", 7.0, "supervisor: {enabled: false}\n");
  EXPECT_FALSE(r.sim.safe_state);
  EXPECT_EQ(r.sim.fdi.component, "valve");
  const auto names = r.sim.log.names();
  EXPECT_NE(std::find(names.begin(), names.end(), "fdi.nu_ag1"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "fdi.alarm"), names.end());
}

TEST(FdiLoop, NoAllocationInTheDiagnosis) {
  const Scenario s = parse_scenario("plant: {type: pam-rig}\nfdi: {enabled: true}\n", "rig.yaml");
  const auto plant = make_plant(s);
  fdi::FdiSensing sensing{true, 2 * M_PI / 14400, 2e-4, 1000.0};
  fdi::FaultDiagnoser d(*plant, s.simulation.fdi, sensing, 1e-3);
  Measurement m(2);
  m.q << 0.5, 0.5;
  m.p = Eigen::VectorXd::Constant(4, 3.0e5);
  Eigen::Vector2d u(5.0, 5.0);
  d.reset(m);
  std::vector<double> row(d.signal_count());
  {
    testing::AllocationCounter count;
    for (int k = 1; k < 200; ++k) {
      m.q[0] += 1e-4;
      d.update(k * 1e-3, m, u);
      d.write(row.data());
    }
    EXPECT_EQ(count.count(), 0u);
  }
}

}  // namespace
}  // namespace pamctl
