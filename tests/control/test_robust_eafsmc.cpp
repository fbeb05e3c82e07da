// Robust adaptation of EAFSMC (control/robust_adaptation.hpp, issue 16): the dead zone stops
// learning inside its band and only there, the leakage pulls θ back at its stated rate and keeps
// every B_l in the projection set, the premise gain scales what the membership functions see,
// the noise-derived width follows the sensing chain, and on the rig's noisy sinusoid the rig
// defaults track within 1.5× of their noise-free RMSE where the previous defaults did not.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "alloc_counter.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/robust_adaptation.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/study/run.hpp"
#include "support/input_files.hpp"

using namespace pamctl;

namespace {

// Feeds `steps` updates with a constant surface s (e = 0, ė = s, q̈_d = 0): the law adapts with
// that s every step after the first.
void drive(Eafsmc& c, const Eigen::Vector2d& s, int steps, bool do_reset = true) {
  Measurement m(2);
  ReferenceSample r(2);
  m.dq = s;
  if (do_reset) c.reset(m, r);
  Eigen::VectorXd u(2);
  for (int k = 0; k < steps; ++k) ASSERT_EQ(c.update(1e-3 * k, 1e-3, m, r, u), ControlStatus::Ok);
}

EafsmcConfig with_dead_zone(double width) {
  EafsmcConfig c = eafsmc_preset("tuned");
  c.adaptation.dead_zone = DeadZoneMode::Width;
  c.adaptation.dead_zone_width = Eigen::Vector2d::Constant(width);
  return c;
}

// Premise gain, dead zone and the given leakage all on (the paths and allocation tests).
EafsmcConfig everything_on(LeakageMode leakage, double rate) {
  EafsmcConfig cfg = eafsmc_preset("tuned");
  cfg.premise_gain = Eigen::Vector2d(0.3, 0.6);
  cfg.adaptation.dead_zone = DeadZoneMode::Width;
  cfg.adaptation.dead_zone_width = Eigen::Vector2d(0.05, 0.1);
  cfg.adaptation.leakage = leakage;
  cfg.adaptation.leakage_rate = rate;
  return cfg;
}

double max_change(const EafsmcState& a, const EafsmcState& b) {
  return std::max((a.grid - b.grid).cwiseAbs().maxCoeff(), (a.theta_h - b.theta_h).cwiseAbs().maxCoeff());
}

}  // namespace

TEST(RobustEafsmc, DeadZoneStopsLearningInsideTheBand) {
  Eafsmc c(with_dead_zone(0.5));
  drive(c, Eigen::Vector2d(0.3, -0.45), 500);  // |s_j| ≤ δ on both joints
  const Eafsmc fresh(with_dead_zone(0.5));
  EXPECT_EQ(max_change(c.state(), fresh.state()), 0.0);
  EXPECT_EQ(c.dead_zone_samples(), 499u);  // every adaptation step (the first update has none)
}

TEST(RobustEafsmc, DeadZoneLearnsOutsideWithTheShiftedSurface) {
  // Outside the band the law runs on s_Δ = s − δ sat(s/δ): with δ = 0.5, s = (0.8, −0.9) learns
  // with (0.3, −0.4), against a controller without a dead zone fed the same s.
  Eafsmc zone(with_dead_zone(0.5));
  drive(zone, Eigen::Vector2d(0.8, -0.9), 2);  // one adaptation step
  EafsmcConfig plain_c = eafsmc_preset("tuned");
  Eafsmc plain(plain_c);
  drive(plain, Eigen::Vector2d(0.8, -0.9), 2);
  const Eafsmc fresh(plain_c);
  const Eigen::MatrixXd dz = zone.state().theta_h - fresh.state().theta_h;
  const Eigen::MatrixXd dp = plain.state().theta_h - fresh.state().theta_h;
  ASSERT_GT(dp.cwiseAbs().maxCoeff(), 0.0);
  // θ_h's step is linear in s: the dead-zoned step is (s_Δ / s) times the plain one, per joint.
  EXPECT_NEAR(dz.col(0).norm() / dp.col(0).norm(), 0.3 / 0.8, 1e-12);
  EXPECT_NEAR(dz.col(1).norm() / dp.col(1).norm(), 0.4 / 0.9, 1e-12);
  // F̂'s consequents move too (the grid learns outside the band).
  EXPECT_GT((zone.state().grid - fresh.state().grid).leftCols(2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(zone.dead_zone_samples(), 0u);
}

TEST(RobustEafsmc, NoiseModeWidthComesFromTheSensingChain) {
  EafsmcConfig cfg = eafsmc_preset("tuned");
  cfg.lambda = Eigen::Vector2d(2.0, 4.0);
  cfg.adaptation.dead_zone = DeadZoneMode::Noise;
  cfg.adaptation.dead_zone_sigmas = 3.0;
  Eafsmc c(cfg);
  SensingNoise n;
  n.q_std = Eigen::Vector2d(1e-3, 2e-3);
  n.dq_std = Eigen::Vector2d(0.05, 0.1);
  n.q_dq_cov = Eigen::Vector2d(1e-6, -2e-6);
  c.set_sensing_noise(n);
  drive(c, Eigen::Vector2d::Zero(), 1);
  EXPECT_NEAR(c.robust_adaptation().width()[0], 3.0 * std::sqrt(0.05 * 0.05 + 4.0 * 1e-6 + 4.0 * 1e-6), 1e-15);
  EXPECT_NEAR(c.robust_adaptation().width()[1], 3.0 * std::sqrt(0.01 + 16.0 * 4e-6 - 16e-6), 1e-15);
  // The Lyapunov monitor's band widens to the zone (eq 40 holds outside it only).
  EXPECT_NEAR(c.lyapunov_rerun().s_bound, c.robust_adaptation().width()[1], 1e-15);
}

TEST(RobustEafsmc, MeasuredSensingNoiseMatchesTheEncoderAndTheDifference) {
  // Quantisation alone: q̂ − q is uniform over one count, std lsb/√12; ideal joints: all zero.
  SensorConfig s;
  s.encoder_counts = 14400;
  const double lsb = s.resolution();
  const SensingNoise q = measure_sensing_noise(s, 2, 1e-3);
  ASSERT_EQ(q.q_std.size(), 2);
  EXPECT_NEAR(q.q_std[0] / (lsb / std::sqrt(12.0)), 1.0, 0.05);
  EXPECT_EQ(q.dq_std[0], 0.0);  // the velocity is the (ideal) tachometer's
  EXPECT_EQ(measure_sensing_noise(SensorConfig{}, 2, 1e-3).q_std.norm(), 0.0);
  // White angle noise σ through the difference and its low-pass y_k = y_{k−1} + α (d_k − y_{k−1}),
  // d_k = (n_k − n_{k−1})/Ts: Var y = 2σ²/Ts² · α/(2 − α) · 2/(2 − α) ... computed exactly below
  // from the filter's impulse response h_0 = α, h_i = α (1 − α)^i applied to (n_k − n_{k−1}).
  SensorConfig d;
  d.noise_std = 5e-4;
  d.velocity = VelocitySource::Difference;
  const double Ts = 1e-3, a = 1.0 - std::exp(-2.0 * M_PI * d.velocity_cutoff_hz * Ts);
  double var = 0.0, prev = 0.0;
  for (int i = 0; i < 10000; ++i) {  // g_i = h_i − h_{i−1}: the response to n_k, through the difference
    const double h = a * std::pow(1.0 - a, i);
    var += (h - prev) * (h - prev);
    prev = h;
  }
  const double expected = d.noise_std / Ts * std::sqrt(var);
  const SensingNoise v = measure_sensing_noise(d, 1, Ts);
  EXPECT_NEAR(v.dq_std[0] / expected, 1.0, 0.05) << v.dq_std[0] << " vs " << expected;
  EXPECT_NEAR(v.q_std[0] / d.noise_std, 1.0, 0.05);
}

TEST(RobustEafsmc, SigmaLeakageDecaysAtItsRateAndKeepsBInTheProjectionSet) {
  EafsmcConfig cfg = eafsmc_preset("tuned");
  cfg.adaptation.leakage = LeakageMode::Sigma;
  cfg.adaptation.leakage_rate = 2.0;
  Eafsmc c(cfg);
  drive(c, Eigen::Vector2d(0.4, -0.3), 300);  // learn something (and leak meanwhile)
  EXPECT_GE(c.min_rule_sym_eigenvalue(), cfg.sigma_min - 1e-12);
  // Then s = 0: nothing is learnt and θ − θ_0 shrinks by (1 − Ts σ) per step.
  const EafsmcState learnt = c.state();
  const Eafsmc fresh(cfg);
  const int k = 400;
  drive(c, Eigen::Vector2d::Zero(), k, false);
  const double factor = std::pow(1.0 - 1e-3 * cfg.adaptation.leakage_rate, k);
  const Eigen::MatrixXd before = learnt.grid - fresh.state().grid;
  const Eigen::MatrixXd after = c.state().grid - fresh.state().grid;
  ASSERT_GT(before.cwiseAbs().maxCoeff(), 1e-3);
  // s = 0 for the whole tail: each update leaks once (k updates, the first with the last s of the
  // learning phase, which adds one more learning step — so compare from the second update on).
  EXPECT_LT((after - factor * before).cwiseAbs().maxCoeff(), 0.02 * before.cwiseAbs().maxCoeff());
  EXPECT_GE(c.min_rule_sym_eigenvalue(), cfg.sigma_min - 1e-12);
}

TEST(RobustEafsmc, ELeakageScalesWithTheSurface) {
  EafsmcConfig cfg = eafsmc_preset("tuned");
  cfg.adaptation.leakage = LeakageMode::E;
  cfg.adaptation.leakage_rate = 5.0;
  const RobustAdaptation r(cfg.adaptation, 2);
  EXPECT_DOUBLE_EQ(r.leak_factor(1e-3, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(r.leak_factor(1e-3, 0.2), 1.0 - 1e-3 * 5.0 * 0.2);
  EXPECT_DOUBLE_EQ(r.leak_factor(1.0, 10.0), 0.0);  // floored at 0
}

TEST(RobustEafsmc, PremiseGainScalesWhatTheMembershipFunctionsSee) {
  // With gain g the estimates at s are the gain-1 controller's at g s, for the same θ.
  EafsmcConfig g = eafsmc_preset("tuned");
  g.premise_gain = Eigen::Vector2d(0.25, 0.5);
  Eafsmc scaled(g);
  drive(scaled, Eigen::Vector2d(0.7, -0.4), 200);
  const Eigen::Vector2d s(0.9, -0.6);
  Eigen::VectorXd F, H;
  Eigen::MatrixXd B;
  scaled.evaluate(s, F, B, H);
  fuzzy::GridBasis grid(std::vector<fuzzy::InputPartition>(2, g.mf_grid));
  auto ws = grid.make_workspace();
  const double gs[2] = {0.25 * 0.9, 0.5 * -0.6};
  Eigen::VectorXd xi(static_cast<Eigen::Index>(grid.rule_count()));
  (void)grid.eval(std::span<const double>(gs, 2), std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())),
                  ws);
  const Eigen::VectorXd est = scaled.state().grid.transpose() * xi;
  EXPECT_NEAR(F[0], est[0], 1e-12);
  EXPECT_NEAR(F[1], est[1], 1e-12);
  EXPECT_NEAR(B(0, 1), est[3], 1e-12);
}

TEST(RobustEafsmc, FixedTwoJointPathEqualsTheGeneralPathWithEverythingOn) {
  EafsmcConfig cfg = everything_on(LeakageMode::E, 3.0);
  cfg.theta_f_max = 50.0;
  Eafsmc fast(cfg), general(cfg);
  general.allow_fixed_two_path(false);
  ASSERT_TRUE(fast.fixed_two_path());
  ASSERT_FALSE(general.fixed_two_path());
  const SinusoidReference ref({{0.1, -0.2}, {0.5, 0.3}, {0.2, 0.3}, {0.0, 0.5}});
  Measurement m(2);
  ReferenceSample r(2);
  ref.sample(0.0, r);
  fast.reset(m, r);
  general.reset(m, r);
  Eigen::VectorXd ua(2), ub(2);
  for (int k = 0; k < 3000; ++k) {
    const double t = 1e-3 * k;
    ref.sample(t, r);
    m.q = r.q + Eigen::Vector2d(0.05 * std::sin(3.0 * t), -0.04 * std::cos(2.0 * t));
    m.dq = r.dq + Eigen::Vector2d(0.15 * std::cos(3.0 * t), 0.08 * std::sin(2.0 * t));
    ASSERT_EQ(fast.update(t, 1e-3, m, r, ua), ControlStatus::Ok);
    ASSERT_EQ(general.update(t, 1e-3, m, r, ub), ControlStatus::Ok);
    ASSERT_EQ(ua[0], ub[0]) << "step " << k;
    ASSERT_EQ(ua[1], ub[1]) << "step " << k;
  }
  EXPECT_EQ(max_change(fast.state(), general.state()), 0.0);
  EXPECT_GT(fast.dead_zone_samples(), 0u);
  EXPECT_EQ(fast.dead_zone_samples(), general.dead_zone_samples());
}

TEST(RobustEafsmc, UpdateAllocatesNothingWithEverythingOn) {
  const EafsmcConfig cfg = everything_on(LeakageMode::Sigma, 0.5);
  for (bool fixed : {true, false}) {
    Eafsmc c(cfg);
    c.allow_fixed_two_path(fixed);
    Measurement m(2);
    ReferenceSample r(2);
    c.reset(m, r);
    Eigen::VectorXd u(2);
    std::size_t allocations = 0;
    for (int k = 0; k < 500; ++k) {
      m.dq = Eigen::Vector2d(0.2 * std::sin(0.01 * k), -0.1);
      pamctl::testing::AllocationCounter count;
      (void)c.update(1e-3 * k, 1e-3, m, r, u);
      allocations += count.count();
    }
    EXPECT_EQ(allocations, 0u) << (fixed ? "fixed two-joint path" : "general path");
  }
}

TEST(RobustEafsmc, BadSettingsNameTheirKey) {
  const std::string head = "controller:\n  type: eafsmc\n";
  EXPECT_NE(test::scenario_error(head + "  adaptation: {dead_zone: maybe}\n").find("controller.adaptation.dead_zone"),
            std::string::npos);
  EXPECT_NE(test::scenario_error(head + "  adaptation: {dead_zone: maybe}\n").find("noise"), std::string::npos);
  EXPECT_NE(
      test::scenario_error(head + "  adaptation: {leakage_rate: -1}\n").find("controller.adaptation.leakage_rate"),
      std::string::npos);
  EXPECT_NE(test::scenario_error(head + "  premise_gain: [0, 1]\n").find("controller.premise_gain"), std::string::npos);
  // Leakage would touch every rule of a sparse grid every step: refused at its key.
  const std::string sparse =
      test::scenario_error(head + "  sparse_threshold: 0.01\n  adaptation: {leakage: sigma, leakage_rate: 0.1}\n");
  EXPECT_NE(sparse.find("controller.adaptation.leakage"), std::string::npos) << sparse;
  EXPECT_EQ(test::scenario_error(head + "  adaptation: {dead_zone: noise, dead_zone_sigmas: 1.5}\n"), "");
}

// The case: the rig's sinusoid with σ = 5e-4 rad of angle noise (≈ 1.15 counts) through
// the rig's default (difference) velocity. The rig defaults must track within 1.5× of their
// noise-free RMSE; the previous defaults (premise gain 1, χ_f = 500, no leakage) chattered to
// 0.19 / 0.22 rad (the test proves it still discriminates).
namespace {
Metrics rig_sinusoid(double noise, const std::string& controller_extra) {
  const std::string yaml =
      "plant: {type: pam-rig}\n"
      "reference: {type: sinusoid, amplitude: [0.6, 0.6], frequency: [0.1, 0.13]}\n"
      "sensors: {noise_std: " +
      std::to_string(noise) +
      "}\n"
      "controller: {type: eafsmc" +
      controller_extra +
      "}\n"
      "simulation: {duration: 60}\nmetrics: {from: 10}\n";
  const RunOutcome r = simulate_scenario(parse_scenario(yaml, "<rig-sinusoid>"), false);
  EXPECT_FALSE(r.sim.aborted);
  return r.metrics;
}
}  // namespace

TEST(RobustEafsmc, RigDefaultsTrackTheNoisySinusoid) {
  const Metrics clean = rig_sinusoid(0.0, "");
  const Metrics noisy = rig_sinusoid(5e-4, "");
  const Metrics before = rig_sinusoid(5e-4, ", premise_gain: [1, 1], chi_f: [500, 500], adaptation: {leakage: off}");
  ASSERT_EQ(noisy.joints.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_LE(noisy.joints[j].rmse, 1.5 * clean.joints[j].rmse) << "joint " << j + 1;
    EXPECT_LE(noisy.joints[j].rmse, 0.02) << "joint " << j + 1;
    EXPECT_GT(before.joints[j].rmse, 1.5 * clean.joints[j].rmse) << "joint " << j + 1 << ": the old defaults";
  }
}
