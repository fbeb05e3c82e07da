// Scenario files: typed config, defaults = paper-steps, strict errors naming file, line, key.
#include <gtest/gtest.h>

#include <fstream>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/smc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/input_files.hpp"

using namespace pamctl;

namespace {
std::string error_of(const std::string& yaml) { return pamctl::test::scenario_error(yaml); }
}  // namespace

TEST(Scenario, ShippedPaperStepsEqualsTheBuiltIn) {
  const Scenario file = load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/paper-steps.yaml");
  const Scenario builtin = builtin_scenario("paper-steps");
  EXPECT_EQ(file.effective_yaml, builtin.effective_yaml);
  EXPECT_EQ(builtin.controller.get<SmcConfig>().K[0], 45.0);
  EXPECT_EQ(builtin.controller.get<SmcConfig>().estimate.P1, 1.5);
  EXPECT_EQ(builtin.plant.q0[0], 0.5);
  EXPECT_EQ(builtin.reference.steps.prefilter.gain, 4.0);
}

TEST(Scenario, EffectiveConfigReloadsToTheSameConfig) {
  const Scenario a =
      parse_scenario("controller: {K: [30, 12], switching: sign}\nsimulation: {period: 0.002}\n", "a.yaml");
  const Scenario b = parse_scenario(a.effective_yaml, "effective.yaml");
  EXPECT_EQ(a.effective_yaml, b.effective_yaml);
  EXPECT_EQ(b.controller.get<SmcConfig>().K[1], 12.0);
  EXPECT_EQ(b.controller.get<SmcConfig>().switching, Switching::Sign);
  EXPECT_EQ(b.simulation.period, 0.002);
}

TEST(Scenario, UnknownKeyIsNamedWithLineAndAllowedKeys) {
  const std::string msg = error_of("name: x\ncontroller:\n  type: smc\n  Kp: [1, 2]\n");
  EXPECT_NE(msg.find("bad.yaml:4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key 'controller.Kp'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("allowed here:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("K,"), std::string::npos) << msg;
}

TEST(Scenario, WrongTypeIsNamed) {
  const std::string msg = error_of("simulation:\n  duration: twenty\n");
  EXPECT_NE(msg.find("bad.yaml:2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("key 'simulation.duration'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'twenty'"), std::string::npos) << msg;
}

TEST(Scenario, NegativePeriodIsNamedWithTheAllowedRange) {
  const std::string msg = error_of("simulation:\n  period: -0.001\n");
  EXPECT_NE(msg.find("key 'simulation.period'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(0, 1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("-0.001"), std::string::npos) << msg;
}

TEST(Scenario, MoreBadInputs) {
  EXPECT_NE(error_of("controller: {K: [1, 2, 3]}").find("key 'controller.K': expected a list of 2 numbers"),
            std::string::npos);
  EXPECT_NE(error_of("controller: {switching: bang}").find("expected one of sign, saturation"), std::string::npos);
  EXPECT_NE(error_of("simulation: {duration: .nan}").find("NaN and Inf are not allowed"), std::string::npos);
  EXPECT_NE(error_of("plant: [1, 2]").find("key 'plant': expected a mapping"), std::string::npos);
  EXPECT_NE(error_of("reference: {type: csv}").find("key 'reference.file': required"), std::string::npos);
  EXPECT_NE(error_of("metrics: {from: 5, to: 3}").find("key 'metrics.to'"), std::string::npos);
  EXPECT_NE(error_of("simulation: {substeps: 2.5}").find("expected an integer"), std::string::npos);
  EXPECT_NE(error_of("a: [1, 2\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(error_of("plant: {P1: -1}").find("key 'plant.P1': expected a number > 0"), std::string::npos);
}

TEST(Scenario, MissingAndBinaryFilesAreErrors) {
  EXPECT_THROW(load_scenario("/nonexistent/x.yaml"), InputError);
  const auto p = std::filesystem::temp_directory_path() / "pamctl_binary.yaml";
  {
    std::ofstream f(p, std::ios::binary);
    const char junk[] = {'\x7f', 'E', 'L', 'F', '\0', '\x01', '\x02'};
    f.write(junk, sizeof junk);
  }
  try {
    (void)load_scenario(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a text file"), std::string::npos);
  }
}

TEST(Scenario, SerialPlantScenariosLoadWithNJoints) {
  const Scenario a3 = load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/arm3-eafsmc.yaml");
  EXPECT_EQ(a3.plant.dof(), 3u);
  EXPECT_EQ(a3.controller.get<EafsmcConfig>().lambda.size(), 3);  // two-joint defaults repeated per joint
  EXPECT_EQ(a3.controller.get<EafsmcConfig>().chi_b.rows(), 3);
  EXPECT_EQ(make_plant(a3)->dof(), 3u);
  EXPECT_EQ(make_reference(a3)->dof(), 3u);
  const Scenario a6 = load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/arm6-eafsmc.yaml");
  EXPECT_EQ(a6.plant.dof(), 6u);
  EXPECT_GT(a6.controller.get<EafsmcConfig>().sparse_rule_threshold, 0.0);
  // Model-based laws carry a two-link estimate: rejected on serial plants, naming the key.
  EXPECT_NE(error_of("plant: {type: serial, links: [{length: 1, mass: 1}, {length: 1, mass: 1}, {length: 1, mass: "
                     "1}]}\nreference: {levels: [[1], [1], [1]]}\ncontroller: {type: smc}\n")
                .find("key 'controller.type'"),
            std::string::npos);
  // A 3-joint plant needs 3 rows of step levels.
  EXPECT_NE(error_of("plant: {type: serial, links: [{length: 1, mass: 1}, {length: 1, mass: 1}, {length: 1, mass: "
                     "1}]}\ncontroller: {type: pid}\n")
                .find("key 'reference.levels'"),
            std::string::npos);
  EXPECT_NE(error_of("plant: {type: serial, links: [{length: -1, mass: 1}]}").find("plant.links[0].length"),
            std::string::npos);
}

// The command line's overrides (with_settings) and campaigns and tunings
// (apply_scenario_settings) set keys through the one key override (io/key_override.hpp): a list's
// entry by name[i] too, and a path past a list's end is named.
TEST(Scenario, KeyOverrideIsOneForEveryCaller) {
  const Scenario s = with_controller(builtin_scenario("paper-steps"), "smc");
  const Scenario cli = with_settings(s, {{"controller.lambda[1]", "7"}}, "test");
  const Scenario job = apply_scenario_settings(s, {{"controller.lambda[1]", "7"}}, "test", s.name);
  EXPECT_NE(cli.effective_yaml, s.effective_yaml);
  EXPECT_EQ(cli.effective_yaml, job.effective_yaml);
  for (const auto& bad : {"controller.lambda[2]", "controller.lambda[x]", "controller..lambda"}) {
    std::string a, b;
    try {
      (void)with_settings(s, {{bad, "1"}}, "test");
    } catch (const InputError& e) {
      a = e.what();
    }
    try {
      (void)apply_scenario_settings(s, {{bad, "1"}}, "test", s.name);
    } catch (const InputError& e) {
      b = e.what();
    }
    EXPECT_FALSE(a.empty()) << bad;
    EXPECT_EQ(a, b) << bad;
    EXPECT_NE(a.find(bad), std::string::npos) << a;
  }
  EXPECT_THROW(check_key_path("plant.P2[1"), InputError);
  EXPECT_NO_THROW(check_key_path("controller.lambda[1]"));
}
