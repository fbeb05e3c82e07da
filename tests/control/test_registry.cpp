// The controller registry (issue 15): every registered type goes through the same checks, with
// no hand-kept list of types — a new row is tested the moment it is added.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>

#include "pamctl/control/pam_drive.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"
#include "support/closed_loop.hpp"
#include "support/log_checks.hpp"
#include "support/process.hpp"

using namespace pamctl;

namespace {

const char* kSerial3 =
    "plant: {type: serial, links: [{length: 0.5, mass: 1}, {length: 0.4, mass: 0.8}, {length: 0.3, mass: 0.5}]}\n"
    "reference: {levels: [[0.5, 0], [0.3, 0], [0.2, 0]]}\n";
const char* kRig = "plant: {type: pam-rig}\n";

std::string section_yaml(const std::string& type, const std::string& extra = "") {
  return "controller: {type: " + type + (extra.empty() ? "" : ", " + extra) + "}\n";
}

// Every key path below a YAML mapping ("projection.sigma_max").
void key_paths(const YAML::Node& n, const std::string& prefix, std::set<std::string>& out) {
  for (const auto& kv : n) {
    const std::string k = prefix + kv.first.as<std::string>();
    if (kv.second.IsMap() && k != "type")
      key_paths(kv.second, k + ".", out);
    else
      out.insert(k);
  }
}

std::string message_of(const std::string& yaml) {
  try {
    (void)parse_scenario(yaml, "t.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Registry, NamesAreUniqueAndEveryRowIsComplete) {
  std::set<std::string> names;
  for (const auto& row : controller_registry()) {
    EXPECT_TRUE(names.insert(row.name).second) << row.name;
    EXPECT_FALSE(row.summary.empty()) << row.name;
    ASSERT_NE(row.defaults, nullptr) << row.name;
    ASSERT_NE(row.visit, nullptr) << row.name;
    ASSERT_NE(row.make, nullptr) << row.name;
  }
  EXPECT_EQ(controller_types().size(), controller_registry().size());
}

// The reader and the parameter table are two visitors over one declaration: the effective
// config.yaml holds exactly the keys `pamctl controllers TYPE` lists (plus `type`).
TEST(Registry, EffectiveConfigHoldsExactlyTheDeclaredParameters) {
  for (const auto& type : controller_types()) {
    const Scenario s = parse_scenario(section_yaml(type), "t.yaml");
    std::set<std::string> written;
    key_paths(YAML::Load(s.effective_yaml)["controller"], "", written);
    std::set<std::string> declared{"type"};
    for (const auto& p : controller_parameters(type)) declared.insert(p.key);
    EXPECT_EQ(written, declared) << type;
    for (const auto& p : controller_parameters(type)) {
      EXPECT_FALSE(p.help.empty()) << type << "." << p.key;
      EXPECT_FALSE(p.allowed.empty()) << type << "." << p.key;
    }
  }
}

// Defaults on every plant type build a controller of the plant's size, and the effective
// configuration reads back to itself.
TEST(Registry, DefaultsBuildOnEveryPlantAndTheEffectiveConfigReadsBack) {
  for (const auto& row : controller_registry()) {
    for (const std::string plant : {"", kSerial3, kRig}) {
      if (row.needs_two_link_model && plant == kSerial3) continue;
      const Scenario s = parse_scenario(plant + section_yaml(row.name), "t.yaml");
      const auto c = make_controller(s);
      EXPECT_EQ(c->dof(), s.plant.dof()) << row.name;
      EXPECT_EQ(c->name(), row.name);
      const Scenario again = parse_scenario(s.effective_yaml, "config.yaml");
      EXPECT_EQ(again.effective_yaml, s.effective_yaml) << row.name << " on " << s.plant.type;
    }
  }
}

TEST(Registry, SerialPlantGetsEveryPerJointValueForEveryJoint) {
  for (const auto& row : controller_registry()) {
    if (row.needs_two_link_model) {
      EXPECT_NE(message_of(kSerial3 + section_yaml(row.name))
                    .find("key 'controller.type': " + row.name + " needs an estimated model"),
                std::string::npos)
          << row.name;
      continue;
    }
    const Scenario s = parse_scenario(kSerial3 + section_yaml(row.name), "t.yaml");
    const YAML::Node c = YAML::Load(s.effective_yaml)["controller"];
    for (const auto& p : controller_parameters(row.name)) {
      if (p.kind != "per joint" && p.kind != "n x n") continue;
      YAML::Node v = YAML::Clone(c);  // Node::reset, not operator= (which writes into the node)
      std::size_t a = 0;
      for (std::size_t b; (b = p.key.find('.', a)) != std::string::npos; a = b + 1) v.reset(v[p.key.substr(a, b - a)]);
      v.reset(v[p.key.substr(a)]);
      ASSERT_TRUE(v.IsSequence()) << row.name << "." << p.key;
      EXPECT_EQ(v.size(), 3u) << row.name << "." << p.key;
      if (p.kind == "n x n") {
        EXPECT_EQ(v[2].size(), 3u) << row.name << "." << p.key;
      }
    }
  }
}

TEST(Registry, UnknownTypeIsAnInputErrorNamingEveryRegisteredType) {
  const std::string msg = message_of(section_yaml("lqr"));
  EXPECT_NE(msg.find("t.yaml:1: key 'controller.type'"), std::string::npos) << msg;
  for (const auto& t : controller_types()) EXPECT_NE(msg.find(t), std::string::npos) << t << ": " << msg;
  EXPECT_THROW((void)controller_type("lqr"), InputError);
  EXPECT_THROW((void)with_controller(builtin_scenario("paper-steps"), "lqr"), InputError);
}

// A constructor's complaint is reported at the key it is about (was: any EAFSMC error at B0, any
// FCMAC error at layers).
TEST(Registry, ConstructorComplaintsNameTheirKey) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {section_yaml("eafsmc", "projection: {theta_f_max: 1}, theta_f0: 2"), "key 'controller.theta_f0'"},
      {section_yaml("eafsmc", "projection: {theta_h_max: 1}, theta_h0: -2"), "key 'controller.theta_h0'"},
      {section_yaml("eafsmc", "B0: [[100, 0], [0, 100]]"), "key 'controller.B0'"},
      {section_yaml("eafsmc", "projection: {sigma_min: 10, sigma_max: 5}"), "key 'controller.projection.sigma_max'"},
      {section_yaml("fcmac-smc", "w0: 30"), "key 'controller.w0'"},
      {section_yaml("fcmac-smc", "support_widths: 0.5"), "key 'controller.support_widths'"},
      {"plant: {type: serial, links: [{length: 1}, {length: 1}, {length: 1}, {length: 1}]}\n"
       "reference: {levels: [[1], [1], [1], [1]]}\n" +
           section_yaml("fsmc", "input_set: e-de-all"),
       "key 'controller.input_set': 7 membership functions on 8 inputs make more than 2^20 rules"},
  };
  for (const auto& [yaml, expected] : cases) {
    const std::string msg = message_of(yaml);
    EXPECT_NE(msg.find(expected), std::string::npos) << yaml << " -> " << msg;
  }
}

TEST(Registry, ControllersCommandListsEveryTypeAndEveryParameter) {
  auto run = [](const std::string& args) {
    const auto p = pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1");
    return std::make_pair(p.rc, p.out);
  };
  const auto [rc, list] = run("controllers");
  EXPECT_EQ(rc, 0);
  for (const auto& row : controller_registry()) EXPECT_NE(list.find(row.name + " "), std::string::npos) << list;
  for (const auto& type : controller_types()) {
    const auto [rc_t, text] = run("controllers " + type + " --plant pam-rig");
    EXPECT_EQ(rc_t, 0) << type;
    for (const auto& p : controller_parameters(type, "pam-rig"))
      EXPECT_NE(text.find(p.key + " = " + p.value), std::string::npos) << type << ": " << p.key << "\n" << text;
  }
  const auto [rc_bad, bad] = run("controllers lqr");
  EXPECT_EQ(rc_bad, 2);
  EXPECT_NE(bad.find("unknown controller 'lqr' (available: " + controller_type_list() + ")"), std::string::npos) << bad;
}

// The real-time contract for every registered type, on the paper's arm and on the PAM rig
// (where PamDrive wraps it): no allocation and status Ok in every update after a warm-up.
TEST(RegistryLoop, EveryControllerUpdateAllocatesNothing) {
  for (const std::string plant : {"", kRig}) {
    const Scenario base = parse_scenario(plant + "name: probe\n", "t.yaml");
    for (const auto& type : controller_types()) {
      const Scenario s = with_controller(base, type);
      auto p = make_plant(s);
      auto r = make_reference(s);
      auto c = make_controller(s);
      const auto n = pamctl::testing::closed_loop(*p, *r, *c, 3000, s.simulation.period);
      EXPECT_EQ(n.allocations, 0u) << type << " on " << s.plant.type;
      EXPECT_EQ(n.not_ok, 0u) << type << " on " << s.plant.type;
    }
  }
}

TEST(RegistryLoop, EveryControllerIsDeterministic) {
  Scenario base = builtin_scenario("paper-steps");
  base = with_settings(base, {{"simulation.duration", "4"}}, "test");
  for (const auto& type : controller_types()) {
    const Scenario s = with_controller(base, type);
    const RunOutcome a = simulate_scenario(s), b = simulate_scenario(s);
    ASSERT_EQ(a.sim.log.rows(), b.sim.log.rows()) << type;
    ASSERT_EQ(a.sim.log.names(), b.sim.log.names()) << type;
    for (std::size_t r = 0; r < a.sim.log.rows(); ++r)
      for (std::size_t k = 0; k < a.sim.log.cols(); ++k)
        ASSERT_EQ(a.sim.log.at(r, k), b.sim.log.at(r, k)) << type << " row " << r << " column " << k;
  }
}

// A common bound every registered law must meet on the paper's study (each law's own, tighter
// bound is in test_comparators.cpp, which also requires one for every registered type).
TEST(RegistryLoop, EveryControllerTracksPaperSteps) {
  const Scenario base = builtin_scenario("paper-steps");
  for (const auto& type : tracking_controller_types()) {  // not the open-loop excitation source
    const RunOutcome r = simulate_scenario(with_controller(base, type));
    ASSERT_FALSE(r.sim.aborted) << type << ": " << r.sim.abort_reason;
    EXPECT_LT(pamctl::testing::max_error_after(r.sim.log, 2.0), 0.08) << type;
  }
}

// The nominal PAM rig for every registered type: test_rig.cpp (Rig/RigEveryController).

// Logging does not shape the contract: a law without a sliding surface (PID, CTC) declares no λ;
// its log's s columns are the loop's s = ė + λ e with metrics.surface_lambda, computed with the
// same arithmetic as the log's e and velocity columns (exactly equal).
TEST(RegistryLoop, LawsWithoutASurfaceLogTheLoopsSurface) {
  std::size_t without = 0;
  for (const auto& type : controller_types()) {
    const Scenario s = parse_scenario(
        section_yaml(type) + "simulation: {duration: 1}\nmetrics: {from: 0, surface_lambda: [5, 3]}\n", "t.yaml");
    const auto c = make_controller(s);
    std::set<std::string> declared;
    for (const auto& p : controller_parameters(type)) declared.insert(p.key);
    EXPECT_EQ(c->has_surface(), declared.count("lambda") == 1) << type;
    const RunOutcome r = simulate_scenario(s, false);
    ASSERT_FALSE(r.sim.aborted) << type;
    const auto& log = r.sim.log;
    if (c->has_surface()) continue;
    ++without;
    EXPECT_EQ(c->surface().size(), 0) << type;
    const double lambda[2] = {5.0, 3.0};
    for (std::size_t row = 0; row < log.rows(); row += 97)
      for (std::size_t j = 1; j <= 2; ++j) {
        const std::string J = std::to_string(j);
        const double expected = (log.at(row, log.index("dq" + J)) - log.at(row, log.index("dqd" + J))) +
                                lambda[j - 1] * log.at(row, log.index("e" + J));
        ASSERT_EQ(log.at(row, log.index("s" + J)), expected) << type << " row " << row;
      }
  }
  EXPECT_GE(without, 2u);  // pid, ctc
}

// The rig's drive keys (controller.drive and every key PamDriveConfig declares) are refused on a
// torque-driven plant, at the key, for every registered type.
TEST(Registry, DriveKeysNeedThePamRig) {
  for (const auto& type : controller_types()) {
    for (const std::string extra : {"drive: volts", "torque_gain: [1, 1]", "dead_band_torque: 0.1"}) {
      const std::string key = extra.substr(0, extra.find(':'));
      const std::string msg = message_of(section_yaml(type, extra));
      EXPECT_NE(msg.find("key 'controller." + key + "': valve drive settings need plant type pam-rig"),
                std::string::npos)
          << type << " " << extra << " -> " << msg;
    }
    EXPECT_NO_THROW((void)parse_scenario(std::string(kRig) + section_yaml(type, "torque_gain: [1, 1]"), "t.yaml"))
        << type;
  }
}

// The open-loop excitation source is registered but does not track: studies skip it, and on the
// rig it drives volts even where the default drive (auto = inverse) would need pressure sensors.
TEST(Registry, OpenLoopSourcesAreMarkedAndDriveVolts) {
  const auto tracking = tracking_controller_types();
  EXPECT_EQ(tracking.size() + 1, controller_types().size());
  EXPECT_EQ(std::find(tracking.begin(), tracking.end(), "excitation"), tracking.end());
  EXPECT_FALSE(controller_type("excitation").tracks);
  const Scenario s =
      parse_scenario("plant: {type: pam-rig}\nsensors: {pressure: false}\ncontroller: {type: excitation}\n", "<t>");
  const auto c = make_controller(s);
  const auto* d = dynamic_cast<const PamDrive*>(c.get());
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->mode(), DriveMode::Volts);
}
