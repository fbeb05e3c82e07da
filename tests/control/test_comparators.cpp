// The comparators (SPEC §6, issue 4): FSMC / SOFSMC / ASOFSMC (reconstructions), PID, computed
// torque, the common interface and `compare`.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "pamctl/control/baselines.hpp"
#include "pamctl/control/fcmac_smc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/control/smc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/compare.hpp"
#include "support/log_checks.hpp"

using namespace pamctl;
using pamctl::testing::max_error_after;

// Bounds: measured max |e| for t ≥ 2 s on paper-steps (docs/paper.md comparator table) with a
// margin of about 1.5x, so a regression shows but round-off does not.
TEST(Comparators, EachTracksPaperStepsWithinItsBound) {
  const Scenario base = builtin_scenario("paper-steps");
  const std::map<std::string, double> bounds{{"smc", 0.025},     {"fsmc", 0.04},        {"sofsmc", 0.025},
                                             {"asofsmc", 0.025}, {"fcmac-smc", 0.0155}, {"pid", 0.08},
                                             {"ctc", 0.07},      {"eafsmc", 0.015},     {"sta", 0.018}};
  // A registered type without an entry here meets the common bound of test_registry.cpp
  // (RegistryLoop.EveryControllerTracksPaperSteps); these are each law's own, tighter ones.
  for (const auto& [type, bound] : bounds) {
    const RunOutcome r = simulate_scenario(with_controller(base, type));
    ASSERT_FALSE(r.sim.aborted) << type << ": " << r.sim.abort_reason;
    EXPECT_EQ(r.controller, type);
    EXPECT_LT(max_error_after(r.sim.log, 2.0), bound) << type;
  }
}

TEST(Comparators, SelfOrganisingTableChangesOnlyWhereRulesFired) {
  FsmcConfig c;
  c.mode = FsmcMode::SelfOrganizing;
  c.eta = 0.05;
  c.delay = 0;
  FuzzySlidingModeController f(c);
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.125, -0.3;  // s = λ e = (0.25, −0.6) → s_n = (0.5, −1) with G_s = 2; ṡ ≈ 0
  f.reset(m, r);
  const Eigen::VectorXd U0 = f.table(0), U1 = f.table(1);
  Eigen::VectorXd u(2);
  for (int k = 0; k < 500; ++k) ASSERT_EQ(f.update(1e-3 * k, 1e-3, m, r, u), ControlStatus::Ok);
  // Joint 1: s_n = 0.5 fires PS (centre 1/3) and PM (2/3) only; ṡ_n ≈ 0 fires ZE and at most
  // a neighbour. Rules whose s-MF is neither PS nor PM must be untouched, the others changed.
  const auto& T0 = f.table(0);
  std::size_t changed = 0;
  for (Eigen::Index l = 0; l < T0.size(); ++l) {
    const std::size_t a_s = static_cast<std::size_t>(l) / 7;  // input 0 is the most significant
    if (a_s != 4 && a_s != 5) {
      EXPECT_EQ(T0[l], U0[l]) << "rule " << l << " changed without firing";
    } else if (T0[l] != U0[l]) {
      ++changed;
    }
  }
  EXPECT_GE(changed, 2u);
  // Joint 2: s_n = −1 fires NB only.
  for (Eigen::Index l = 0; l < U1.size(); ++l)
    if (static_cast<std::size_t>(l) / 7 != 0) {
      EXPECT_EQ(f.table(1)[l], U1[l]) << "joint 2, rule " << l;
    }
  // Positive s must lower the fired consequents (e = q − q_d: torque down).
  for (Eigen::Index l = 4 * 7; l < 6 * 7; ++l) EXPECT_LE(T0[l], U0[l]);
}

TEST(Comparators, RuleCountsAreThoseOfTheConfiguration) {
  FsmcConfig a;
  EXPECT_EQ(FuzzySlidingModeController(a).rule_count(), 49u);
  FsmcConfig b;
  b.inputs = FsmcInputs::AllJointErrors;
  const FuzzySlidingModeController fb(b);
  EXPECT_EQ(fb.rule_count(), 2401u);   // k^(2m) per joint
  EXPECT_EQ(fb.rules_total(), 4802u);  // m k^(2m): Table 2's count for the comparators
  FsmcConfig c;
  c.mfs = 5;
  EXPECT_EQ(FuzzySlidingModeController(c).rule_count(), 25u);
  FsmcConfig bad;
  bad.mfs = 4;
  EXPECT_THROW(FuzzySlidingModeController{bad}, std::invalid_argument);
}

TEST(Comparators, AllJointErrorInputSetTracks) {
  Scenario s = with_controller(builtin_scenario("paper-steps"), "asofsmc");
  s.controller.get<FsmcConfig>().inputs = FsmcInputs::AllJointErrors;
  const RunOutcome r = simulate_scenario(s);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_EQ(r.rule_count, 2401u);
  EXPECT_LT(max_error_after(r.sim.log, 2.0), 0.06);
}

TEST(Comparators, PidAntiWindupKeepsTheIntegralBounded) {
  Scenario s = with_controller(builtin_scenario("paper-steps"), "pid");
  s.controller.get<PidConfig>().u_max = Eigen::Vector2d(5.0, 5.0);  // far too little torque: long saturation
  s.simulation.duration = 6.0;
  const RunOutcome r = simulate_scenario(s);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  const auto tau = r.sim.log.column("tau1");
  for (double v : tau) EXPECT_LE(std::abs(v), 5.0 + 1e-12);
  // Conditional integration: the integral never grows beyond what ∫e dt could give.
  const auto integ = r.sim.log.column("ctrl.integral1");
  double bound = 0;
  for (std::size_t k = 0; k < integ.size(); ++k) bound += std::abs(r.sim.log.at(k, r.sim.log.index("e1"))) * 1e-3;
  for (double v : integ) EXPECT_LE(std::abs(v), bound + 1e-12);
}

TEST(Comparators, ScenarioSwitchesControllerByNameAndRejectsUnknown) {
  const Scenario s = parse_scenario(
      "controller: {type: smc}\ncontrollers:\n  pid: {Kp: [10, 5]}\n  asofsmc: {eta: 0.02, delay: 3}\n", "c.yaml");
  EXPECT_EQ(with_controller(s, "pid").controller.get<PidConfig>().Kp[0], 10.0);
  EXPECT_EQ(with_controller(s, "asofsmc").controller.get<FsmcConfig>().delay, 3);
  EXPECT_EQ(with_controller(s, "ctc").controller.type, "ctc");
  EXPECT_THROW(with_controller(s, "lqr"), InputError);
  EXPECT_THROW(parse_controller_list("smc,lqr"), InputError);
  EXPECT_THROW(parse_controller_list("smc,smc"), InputError);
  try {
    (void)parse_scenario("controllers:\n  pid: {Kq: [1, 2]}\n", "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'controllers.pid.Kq'"), std::string::npos) << e.what();
  }
  try {
    (void)parse_scenario("controller: {type: fsmc, mfs: 6}\n", "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.mfs"), std::string::npos) << e.what();
  }
}

TEST(Comparators, CompareWritesTheTableAndOverlays) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl_compare";
  std::filesystem::remove_all(dir);
  Scenario s = builtin_scenario("paper-steps");
  s.simulation.duration = 6.0;
  s.metrics.t_to = 6.0;
  const CompareResult r = run_compare(s, {"smc", "pid", "eafsmc"}, dir, RunOptions{});
  ASSERT_FALSE(r.any_aborted());
  for (const char* f : {"comparison.md", "comparison.csv", "plots/tracking_1.png", "plots/error_2.png",
                        "plots/control_1.png", "smc/log.csv", "pid/metrics.json", "eafsmc/config.yaml"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  std::ifstream csv(dir / "comparison.csv");
  std::string line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 1u + 3u * 2u);  // header + controllers × joints
  EXPECT_NE(r.table_markdown.find("| eafsmc | 1 |"), std::string::npos);
}

TEST(Comparators, FcmacSmcParametersComeFromTheScenario) {
  const Scenario s = parse_scenario(
      "controller: {type: fcmac-smc, law: lyapunov, layers: 3, fields: 5, K_s: [30, 15], sigma_modification: false}\n",
      "f.yaml");
  EXPECT_EQ(s.controller.get<FcmacSmcConfig>().law, FcmacLaw::Lyapunov);
  auto c = make_controller(s);
  EXPECT_EQ(c->name(), "fcmac-smc");
  EXPECT_EQ(introspect(*c).rule_count(), 3u * 5u * 5u);  // n_l · n_e² cells per joint
  EXPECT_EQ(introspect(*c).rules_total(), 2u * 75u);
  try {
    (void)parse_scenario("controller: {type: fcmac-smc, law: hebbian}\n", "f.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("feedback-error, lyapunov"), std::string::npos) << e.what();
  }
}
