// Robust adaptation (issue 16 item 2, control/robust_adaptation.hpp) in SOFSMC, ASOFSMC and
// fuzzy-CMAC: the dead zone stops learning inside its width and scales the error signal outside,
// its width follows the sensing noise in `noise` mode, sigma leakage pulls the learned state
// toward its initial values at the rate (1 − dt σ)^k, the section reads from a scenario file and
// update() stays allocation-free with every modification on.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "pamctl/control/fcmac_smc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/closed_loop.hpp"
#include "support/input_files.hpp"

using namespace pamctl;

namespace {

constexpr double kDt = 1e-3;

// A constant error e (dq = 0, reference at rest): s = λ e on both joints.
struct Held {
  Measurement m{2};
  ReferenceSample r{2};
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
  explicit Held(double e) { m.q.setConstant(e); }
  void set(double e) { m.q.setConstant(e); }
  void run(Controller& c, int steps) {
    for (int k = 0; k < steps; ++k) ASSERT_EQ(c.update(kDt * k, kDt, m, r, u), ControlStatus::Ok);
  }
};

FsmcConfig fsmc(FsmcMode mode) {
  FsmcConfig c;
  c.mode = mode;
  c.delay = 0;  // the correction uses this sample's firing vector: constant inputs, constant increments
  return c;
}

RobustAdaptationConfig width_zone(double w) {
  RobustAdaptationConfig a;
  a.dead_zone = DeadZoneMode::Width;
  a.dead_zone_width = Eigen::Vector2d::Constant(w);
  return a;
}

RobustAdaptationConfig sigma_leak(double rate) {
  RobustAdaptationConfig a;
  a.leakage = LeakageMode::Sigma;
  a.leakage_rate = rate;
  return a;
}

SensingNoise some_noise() {
  SensingNoise n;
  n.q_std = Eigen::Vector2d(1e-3, 2e-3);
  n.dq_std = Eigen::Vector2d(0.02, 0.05);
  n.q_dq_cov = Eigen::Vector2d(1e-5, -2e-5);
  return n;
}

// √(σ_v² + λ² σ_q² + 2 λ c) of joint j, written out (not SensingNoise::surface_std).
double surface_std(const SensingNoise& n, Eigen::Index j, double lambda) {
  return std::sqrt(n.dq_std[j] * n.dq_std[j] + lambda * lambda * n.q_std[j] * n.q_std[j] +
                   2.0 * lambda * n.q_dq_cov[j]);
}

// e giving s_n = G_s λ e = sn on the FSMC defaults (λ = 2, G_s = 2).
double fsmc_error_for(double sn) { return sn / 4.0; }

// The fuzzy-CMAC with one law and without the Lyapunov law's own σ-modification, so that only
// the robust modifications act besides the law.
FcmacSmcConfig fcmac(FcmacLaw law, double w0 = 0.0) {
  FcmacSmcConfig c;
  c.law = law;
  c.sigma_modification = false;
  c.w0 = w0;
  return c;
}

}  // namespace

// ---- (a) dead zone: nothing learned inside the width, the error signal scaled outside ----------

TEST(RobustFsmc, DeadZoneWiderThanTheSurfaceFreezesEveryLearnedQuantity) {
  for (const auto mode : {FsmcMode::SelfOrganizing, FsmcMode::Adaptive}) {
    FsmcConfig c = fsmc(mode);
    c.adaptation = width_zone(0.5);  // |s_n| = 0.3 below: inside
    FuzzySlidingModeController f(c);
    Held h(fsmc_error_for(0.3));
    f.reset(h.m, h.r);
    const Eigen::VectorXd U0 = f.table(0), U1 = f.table(1);
    h.run(f, 500);
    EXPECT_EQ(f.table(0), U0);
    EXPECT_EQ(f.table(1), U1);
    EXPECT_EQ(f.eta(0), c.eta);
    EXPECT_EQ(f.weight_s(0), c.W_s);
    EXPECT_EQ(f.eta(1), c.eta);
    EXPECT_EQ(f.weight_s(1), c.W_s);
  }
}

TEST(RobustFsmc, DeadZoneNarrowerThanTheSurfaceLetsEveryLearnedQuantityMove) {
  for (const auto mode : {FsmcMode::SelfOrganizing, FsmcMode::Adaptive}) {
    FsmcConfig c = fsmc(mode);
    c.adaptation = width_zone(0.1);  // |s_n| = 0.3: outside
    FuzzySlidingModeController f(c);
    Held h(fsmc_error_for(0.3));
    f.reset(h.m, h.r);
    const Eigen::VectorXd U0 = f.table(0);
    h.run(f, 500);
    EXPECT_GT((f.table(0) - U0).cwiseAbs().maxCoeff(), 1e-3);
    if (mode == FsmcMode::Adaptive) {
      EXPECT_NE(f.eta(0), c.eta);
      EXPECT_NE(f.weight_s(0), c.W_s);
    } else {
      EXPECT_EQ(f.eta(0), c.eta);  // SOFSMC does not adapt η or W_s
    }
  }
}

// Outside the zone s_n enters the table update as s_n − δ: with constant inputs (ṡ_n = 0,
// d = 0) and no clamping the table moves by η W_s s_Δ ξ per sample, (0.3 − 0.1)/0.3 of the plain
// law's; a zero width is the plain law exactly.
TEST(RobustFsmc, DeadZoneScalesTheTableUpdateBySDeltaOverS) {
  FsmcConfig plain = fsmc(FsmcMode::SelfOrganizing);
  FsmcConfig zoned = plain, zero = plain;
  zoned.adaptation = width_zone(0.1);
  zero.adaptation = width_zone(0.0);
  FuzzySlidingModeController a(plain), b(zoned), z(zero);
  Held h(fsmc_error_for(0.3));
  for (auto* f : {&a, &b, &z}) f->reset(h.m, h.r);
  const Eigen::VectorXd U0 = a.table(0);
  for (auto* f : {&a, &b, &z}) h.run(*f, 50);
  EXPECT_EQ(z.table(0), a.table(0));
  std::size_t moved = 0;
  for (Eigen::Index l = 0; l < U0.size(); ++l) {
    const double da = a.table(0)[l] - U0[l], db = b.table(0)[l] - U0[l];
    if (std::abs(da) < 1e-12) {
      EXPECT_EQ(db, 0.0) << "rule " << l;
      continue;
    }
    ++moved;
    ASSERT_LT(std::abs(a.table(0)[l]), 1.0) << "rule " << l << " reached the clamp";
    EXPECT_NEAR(db / da, 2.0 / 3.0, 1e-9) << "rule " << l;
  }
  EXPECT_GE(moved, 2u);
}

TEST(RobustFcmac, DeadZoneWiderThanTheSurfaceFreezesTheMemoryForBothLaws) {
  for (const auto law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    FcmacSmcConfig c = fcmac(law, 0.5);
    c.adaptation = width_zone(0.5);  // |s| = 0.3 rad/s below
    FcmacSmc f(c);
    Held h(0.15);  // s = λ e = 0.3 rad/s
    f.reset(h.m, h.r);
    const Eigen::MatrixXd w0 = f.weights();
    const double out0 = f.evaluate(0, 0.3, 0.0);
    h.run(f, 500);
    EXPECT_EQ(f.weights(), w0) << static_cast<int>(law);
    EXPECT_EQ(f.evaluate(0, 0.3, 0.0), out0);
  }
}

TEST(RobustFcmac, DeadZoneNarrowerThanTheSurfaceLetsTheMemoryLearn) {
  for (const auto law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    FcmacSmcConfig c;
    c.law = law;
    c.adaptation = width_zone(0.1);
    FcmacSmc f(c);
    Held h(0.15);
    f.reset(h.m, h.r);
    const double out0 = f.evaluate(0, 0.3, 0.0);
    h.run(f, 500);
    // s > 0 lowers the learned output (both laws; fcmac_smc.hpp, "Sign").
    EXPECT_LT(f.evaluate(0, 0.3, 0.0), out0 - 1e-3) << static_cast<int>(law);
  }
}

// Outside the zone both laws learn from s_Δ = s − δ: Lyapunov w += −dt Γ s_Δ b̄, feedback-error
// teacher u_SMC(s_Δ) = −K_s s_Δ/Φ inside the boundary layer (s = 0.08, Φ = 0.1, δ = 0.04: half).
TEST(RobustFcmac, DeadZoneScalesBothLawsBySDeltaOverS) {
  for (const auto law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    const FcmacSmcConfig plain = fcmac(law);
    FcmacSmcConfig zoned = plain;
    zoned.adaptation = width_zone(0.04);
    FcmacSmc a(plain), b(zoned);
    Held h(0.04);  // s = 0.08 rad/s
    for (auto* f : {&a, &b}) {
      f->reset(h.m, h.r);
      h.run(*f, 5);  // 4 learning steps (the first update has no previous sample): below w_max
    }
    ASSERT_EQ(a.clamp_events(), 0u);
    std::size_t moved = 0;
    for (Eigen::Index k = 0; k < a.weights().rows(); ++k) {
      const double da = a.weights()(k, 0), db = b.weights()(k, 0);  // w0 = 0
      if (std::abs(da) < 1e-12) continue;
      ++moved;
      EXPECT_NEAR(db / da, 0.5, 1e-9) << "cell " << k << ", law " << static_cast<int>(law);
    }
    EXPECT_GE(moved, 4u);
  }
}

// ---- (b) noise mode: δ_j = k · scale · σ_s,j from the noise set before reset ------------------

TEST(RobustFsmc, NoiseDeadZoneIsSigmasTimesGsTimesTheSurfaceStd) {
  FsmcConfig c = fsmc(FsmcMode::Adaptive);
  c.adaptation.dead_zone = DeadZoneMode::Noise;
  c.adaptation.dead_zone_sigmas = 3.0;
  c.G_s = 4.0;
  FuzzySlidingModeController f(c);
  Held h(0.0);
  f.reset(h.m, h.r);  // no noise known yet: no width
  EXPECT_TRUE((f.robust_adaptation().width().array() == 0.0).all());
  const SensingNoise n = some_noise();
  f.set_sensing_noise(n);
  EXPECT_TRUE((f.robust_adaptation().width().array() == 0.0).all());  // resolved at reset only
  f.reset(h.m, h.r);
  for (Eigen::Index j = 0; j < 2; ++j) {
    const double expected = 3.0 * 4.0 * surface_std(n, j, c.lambda[j]);
    EXPECT_GT(expected, 0.1);
    EXPECT_NEAR(f.robust_adaptation().width()[j], expected, 1e-15) << j;
  }
  // Learning stops below that width and resumes above it.
  const double d0 = f.robust_adaptation().width()[0];
  h.set(0.8 * d0 / (c.G_s * c.lambda[0]));
  f.reset(h.m, h.r);
  const Eigen::VectorXd U0 = f.table(0);
  h.run(f, 200);
  EXPECT_EQ(f.table(0), U0);
  EXPECT_EQ(f.eta(0), c.eta);
  h.set(1.5 * d0 / (c.G_s * c.lambda[0]));
  f.reset(h.m, h.r);
  h.run(f, 200);
  EXPECT_NE(f.table(0), U0);
  EXPECT_NE(f.eta(0), c.eta);
}

TEST(RobustFcmac, NoiseDeadZoneIsSigmasTimesTheSurfaceStd) {
  FcmacSmcConfig c;
  c.lambda = Eigen::Vector2d(3.0, 5.0);
  c.adaptation.dead_zone = DeadZoneMode::Noise;
  c.adaptation.dead_zone_sigmas = 2.5;
  FcmacSmc f(c);
  const SensingNoise n = some_noise();
  f.set_sensing_noise(n);
  Held h(0.0);
  f.reset(h.m, h.r);
  for (Eigen::Index j = 0; j < 2; ++j)
    EXPECT_NEAR(f.robust_adaptation().width()[j], 2.5 * surface_std(n, j, c.lambda[j]), 1e-15) << j;
}

// ---- (c) leakage: geometric pull toward the initial values -------------------------------------

// Learn at s_n = 0.3, then hold zero error (s_n = 0 is below the hard dead_zone: nothing is
// learned): every learned quantity θ then obeys θ − θ_0 = (1 − dt σ)^k (θ_k0 − θ_0).
TEST(RobustFsmc, SigmaLeakagePullsTableEtaAndWsBackGeometrically) {
  for (const auto mode : {FsmcMode::SelfOrganizing, FsmcMode::Adaptive}) {
    FsmcConfig c = fsmc(mode);
    c.adaptation = sigma_leak(5.0);
    FuzzySlidingModeController f(c);
    Held h(fsmc_error_for(0.3));
    f.reset(h.m, h.r);
    const Eigen::VectorXd U0 = f.table(0);
    h.run(f, 300);
    h.set(0.0);
    h.run(f, 1);  // the ṡ filter's step: still no learning at s_n = 0
    const Eigen::VectorXd Uk = f.table(0);
    const double eta_k = f.eta(0), ws_k = f.weight_s(0);
    ASSERT_GT((Uk - U0).cwiseAbs().maxCoeff(), 0.05);
    if (mode == FsmcMode::Adaptive) {
      ASSERT_GT(std::abs(eta_k - c.eta), 1e-4);
      ASSERT_GT(std::abs(ws_k - c.W_s), 1e-6);
    }
    const int K = 400;
    h.run(f, K);
    const double g = std::pow(1.0 - kDt * 5.0, K);  // 0.135
    for (Eigen::Index l = 0; l < U0.size(); ++l)
      EXPECT_NEAR(f.table(0)[l] - U0[l], g * (Uk[l] - U0[l]), 1e-12) << "rule " << l;
    EXPECT_NEAR(f.eta(0) - c.eta, g * (eta_k - c.eta), 1e-12);
    EXPECT_NEAR(f.weight_s(0) - c.W_s, g * (ws_k - c.W_s), 1e-12);
  }
}

// e-modification's rate ν |s_n| vanishes with the surface: at zero error the table stays put.
TEST(RobustFsmc, ELeakageDoesNothingAtZeroSurface) {
  FsmcConfig c = fsmc(FsmcMode::Adaptive);
  c.adaptation.leakage = LeakageMode::E;
  c.adaptation.leakage_rate = 50.0;
  FuzzySlidingModeController f(c);
  Held h(fsmc_error_for(0.3));
  f.reset(h.m, h.r);
  h.run(f, 300);
  h.set(0.0);
  h.run(f, 1);
  const Eigen::VectorXd Uk = f.table(0);
  const double eta_k = f.eta(0);
  h.run(f, 400);
  EXPECT_EQ(f.table(0), Uk);
  EXPECT_EQ(f.eta(0), eta_k);
}

// The leak also runs inside the robust dead zone (s ≠ 0 there, but nothing is learned).
TEST(RobustFcmac, SigmaLeakagePullsTheMemoryTowardW0ForBothLaws) {
  for (const auto law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    FcmacSmcConfig c = fcmac(law, 1.0);
    c.adaptation = sigma_leak(2.0);
    c.adaptation.dead_zone = DeadZoneMode::Width;
    c.adaptation.dead_zone_width = Eigen::Vector2d::Constant(0.05);
    FcmacSmc f(c);
    Held h(0.15);  // s = 0.3 rad/s: learning
    f.reset(h.m, h.r);
    h.run(f, 300);
    h.set(0.01);  // s = 0.02 rad/s: inside the zone
    h.run(f, 1);  // this step still learns from the previous sample's s
    const Eigen::MatrixXd wk = f.weights();
    ASSERT_GT((wk.array() - c.w0).abs().maxCoeff(), 0.1);
    const int K = 500;
    h.run(f, K);
    const double g = std::pow(1.0 - kDt * 2.0, K);  // 0.37
    const Eigen::MatrixXd expected = (c.w0 + g * (wk.array() - c.w0)).matrix();
    EXPECT_LT((f.weights() - expected).cwiseAbs().maxCoeff(), 1e-12) << static_cast<int>(law);
  }
}

// With the Lyapunov law's own σ-modification (toward 0) and the shared leakage (toward w0 = 0),
// the factors multiply.
TEST(RobustFcmac, SigmaModificationAndLeakageFactorsMultiply) {
  FcmacSmcConfig c;
  c.law = FcmacLaw::Lyapunov;
  c.adaptation = sigma_leak(2.0);
  FcmacSmc f(c);
  Held h(0.15);
  f.reset(h.m, h.r);
  h.run(f, 300);
  h.set(0.0);
  h.run(f, 1);
  const Eigen::MatrixXd wk = f.weights();
  ASSERT_GT(wk.cwiseAbs().maxCoeff(), 0.1);
  const int K = 300;
  h.run(f, K);
  const double g = std::pow((1.0 - kDt * c.gamma * c.sigma) * (1.0 - kDt * 2.0), K);
  EXPECT_LT((f.weights() - g * wk).cwiseAbs().maxCoeff(), 1e-10);
}

// ---- (d) the section in a scenario file --------------------------------------------------------

TEST(RobustFsmc, AdaptationSectionReadsAndWritesBackForEveryAdaptiveType) {
  for (const std::string type : {"sofsmc", "asofsmc", "fcmac-smc"}) {
    const std::string yaml = "controller: {type: " + type + ", adaptation: {dead_zone: noise, dead_zone_sigmas: 3}}\n";
    const Scenario s = parse_scenario(yaml, "t.yaml");
    const YAML::Node a = YAML::Load(s.effective_yaml)["controller"]["adaptation"];
    ASSERT_TRUE(a.IsMap()) << type;
    EXPECT_EQ(a["dead_zone"].as<std::string>(), "noise") << type;
    EXPECT_EQ(a["dead_zone_sigmas"].as<double>(), 3.0) << type;
    EXPECT_EQ(a["leakage"].as<std::string>(), "off") << type;
    EXPECT_EQ(a["dead_zone_width"].size(), 2u) << type;
    const Scenario again = parse_scenario(s.effective_yaml, "config.yaml");
    EXPECT_EQ(again.effective_yaml, s.effective_yaml) << type;
    const auto c = make_controller(again);
    const RobustAdaptation* ra = nullptr;
    if (const auto* f = dynamic_cast<const FuzzySlidingModeController*>(c.get())) ra = &f->robust_adaptation();
    if (const auto* f = dynamic_cast<const FcmacSmc*>(c.get())) ra = &f->robust_adaptation();
    ASSERT_NE(ra, nullptr) << type;
    EXPECT_EQ(ra->config().dead_zone, DeadZoneMode::Noise) << type;
    EXPECT_EQ(ra->config().dead_zone_sigmas, 3.0) << type;
  }
  const Scenario s = parse_scenario("controller: {type: sofsmc, adaptation: {leakage: e, leakage_rate: 0.5}}\n", "t");
  EXPECT_EQ(s.controller.get<FsmcConfig>().adaptation.leakage, LeakageMode::E);
  EXPECT_EQ(s.controller.get<FsmcConfig>().adaptation.leakage_rate, 0.5);
}

TEST(RobustFsmc, BadAdaptationValuesNameTheirKey) {
  for (const std::string type : {"sofsmc", "asofsmc", "fcmac-smc"}) {
    const std::string bad =
        pamctl::test::scenario_error("controller: {type: " + type + ", adaptation: {dead_zone: maybe}}\n");
    EXPECT_NE(bad.find("controller.adaptation.dead_zone"), std::string::npos) << bad;
    EXPECT_NE(bad.find("off, width, noise"), std::string::npos) << bad;
    const std::string rate =
        pamctl::test::scenario_error("controller: {type: " + type + ", adaptation: {leakage_rate: -1}}\n");
    EXPECT_NE(rate.find("controller.adaptation.leakage_rate"), std::string::npos) << rate;
    const std::string leak =
        pamctl::test::scenario_error("controller: {type: " + type + ", adaptation: {leakage: sometimes}}\n");
    EXPECT_NE(leak.find("off, sigma, e"), std::string::npos) << leak;
  }
  // The static FSMC learns nothing: it has no adaptation section.
  const std::string fixed = pamctl::test::scenario_error("controller: {type: fsmc, adaptation: {dead_zone: noise}}\n");
  EXPECT_NE(fixed.find("adaptation"), std::string::npos) << fixed;
  // The constructor's own check reaches the reader at its key.
  FsmcConfig c = fsmc(FsmcMode::SelfOrganizing);
  c.adaptation = width_zone(0.1);
  c.adaptation.dead_zone_width = Eigen::Vector3d::Constant(0.1);
  try {
    FuzzySlidingModeController f(c);
    FAIL() << "a width per joint of the wrong size was accepted";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "adaptation.dead_zone_width");
  }
}

// ---- update() stays real-time safe with every modification on ----------------------------------

TEST(RobustFsmc, UpdateAllocatesNothingWithDeadZoneAndLeakage) {
  const std::string on =
      "adaptation: {dead_zone: width, dead_zone_width: [0.02, 0.02], leakage: sigma, leakage_rate: 0.5}";
  const std::string e_mod = "adaptation: {dead_zone: noise, leakage: e, leakage_rate: 0.5}";
  for (const std::string plant : {"", "plant: {type: pam-rig}\n"}) {
    for (const std::string type : {"sofsmc", "asofsmc", "fcmac-smc"}) {
      for (const std::string& extra : {on, e_mod, on + ", law: lyapunov"}) {
        if (type != "fcmac-smc" && extra.find("law:") != std::string::npos) continue;
        const Scenario s = parse_scenario(plant + "controller: {type: " + type + ", " + extra + "}\n", "t.yaml");
        auto p = make_plant(s);
        auto r = make_reference(s);
        auto c = make_controller(s);
        c->set_sensing_noise(some_noise());
        const auto n = pamctl::testing::closed_loop(*p, *r, *c, 2000, s.simulation.period);
        EXPECT_EQ(n.not_ok, 0u) << type << " " << extra;
        EXPECT_EQ(n.allocations, 0u) << type << " " << extra;
      }
    }
  }
}
