// The safe action per fault (loop/safe_action.hpp, docs/fault-diagnosis.md "Safe actions"): the
// action configured for the isolated component is the one the plant's safety valves get, on the
// faulty joint (every joint for the supply and the limit checks); the limit checks hold unless
// told otherwise; the scenario keys and their bad values.
#include <gtest/gtest.h>

#include <string>

#include "alloc_counter.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/loop/safe_action.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl {
namespace {

using fdi::Component;

// Every component but `c` gets equalise, `c` gets vent: the action the run reports tells which applied.
std::string actions_venting(const std::string& c) {
  std::string m;
  for (const char* k : {"encoder", "valve", "muscle", "supply", "coupling"})
    m += std::string(m.empty() ? "" : ", ") + k + ": " + (c == k ? "vent" : "equalise");
  return "{" + m + "}";
}

struct SafeRun {
  SimulationResult sim;
  SafeAction joint[2];
};

// A rig run with the diagnosis on, `fault` at 6 s, `extra` keys, to 6.5 s; the plant's safety
// valves at the end.
SafeRun fault_run(const std::string& fault, const std::string& fdi_extra, const std::string& extra = "") {
  const std::string yaml =
      "plant: {type: pam-rig}\nsensors: {noise_std: 2.0e-4, noise_seed: 3}\ncontroller: {type: eafsmc}\n"
      "simulation: {duration: 6.5}\nfdi: {enabled: true" +
      fdi_extra + "}\n" + extra + "faults:\n  - " + fault + "\n";
  const Scenario s = parse_scenario(yaml, "safe.yaml");
  const auto plant = make_plant(s);
  const auto ref = make_reference(s);
  const auto ctrl = make_controller(s);
  SafeRun r{simulate(*plant, *ref, *ctrl, s.simulation), {plant->safety(0), plant->safety(1)}};
  return r;
}

TEST(SafeAction, ComponentsMapToTheirKeys) {
  SafeActionConfig c;
  c.checks = SafeAction::Hold;
  c.encoder = SafeAction::Vent;
  c.valve = SafeAction::Equalise;
  c.muscle = SafeAction::Vent;
  c.supply = SafeAction::Equalise;
  c.coupling = SafeAction::Vent;
  EXPECT_EQ(c.for_component(Component::Encoder), SafeAction::Vent);
  EXPECT_EQ(c.for_component(Component::Valve), SafeAction::Equalise);
  EXPECT_EQ(c.for_component(Component::MuscleAgonist), SafeAction::Vent);
  EXPECT_EQ(c.for_component(Component::MuscleAntagonist), SafeAction::Vent);
  EXPECT_EQ(c.for_component(Component::Supply), SafeAction::Equalise);
  EXPECT_EQ(c.for_component(Component::Coupling), SafeAction::Vent);
  EXPECT_EQ(c.for_component(Component::None), SafeAction::Hold);
  EXPECT_EQ(to_string(SafeAction::Equalise), "equalise");
}

TEST(SafeAction, TheConfiguredActionIsAppliedForEachIsolatedComponent) {
  struct Case {
    const char* fault;
    const char* key;        // the component's key
    const char* component;  // what the diagnosis names
    int joint;              // 0-based, -1: every joint
  };
  const Case cases[] = {
      {"{type: valve-stuck, joint: 1, start: 6.0, value: 7.0}", "valve", "valve", 0},
      {"{type: valve-blockage, joint: 2, start: 6.0, value: 0.2}", "valve", "valve", 1},
      {"{type: supply-loss, joint: 1, start: 6.0, value: 0.0}", "supply", "supply", -1},
      {"{type: muscle-burst, joint: 1, muscle: agonist, start: 6.0}", "muscle", "muscle-agonist", 0},
      {"{type: encoder-slip, joint: 1, start: 6.0, value: 0.02}", "encoder", "encoder", 0},
  };
  for (const Case& c : cases) {
    const SafeRun r = fault_run(c.fault, ", safe_action: " + actions_venting(c.key));
    ASSERT_FALSE(r.sim.aborted) << c.fault << ": " << r.sim.abort_reason;
    ASSERT_TRUE(r.sim.safe_state) << c.fault;
    EXPECT_EQ(r.sim.fdi.component, c.component) << c.fault << ": " << r.sim.fdi.detail;
    for (int j = 0; j < 2; ++j)
      EXPECT_EQ(r.joint[j], c.joint < 0 || c.joint == j ? SafeAction::Vent : SafeAction::Hold)
          << c.fault << " joint " << j + 1;
    const std::string words = c.joint < 0 ? "; safe action: vent on every joint"
                                          : "; safe action: vent on joint " + std::to_string(c.joint + 1);
    EXPECT_NE(r.sim.fault_reason.find(words), std::string::npos) << r.sim.fault_reason;
  }
}

TEST(SafeAction, TheLimitChecksHoldUnlessToldOtherwise) {
  // An encoder dropout is the supervisor's (a reading not finite), not the diagnosis's.
  const char* dropout = "{type: encoder-dropout, joint: 1, start: 6.0}";
  const SafeRun hold = fault_run(dropout, ", safe_action: " + actions_venting("encoder"));
  ASSERT_TRUE(hold.sim.safe_state);
  EXPECT_NE(hold.sim.fault_reason.find("not finite"), std::string::npos) << hold.sim.fault_reason;
  EXPECT_EQ(hold.joint[0], SafeAction::Hold);
  EXPECT_EQ(hold.joint[1], SafeAction::Hold);
  EXPECT_EQ(hold.sim.fault_reason.find("safe action"), std::string::npos) << hold.sim.fault_reason;
  const SafeRun eq = fault_run(dropout, "", "supervisor: {safe_action: equalise}\n");
  EXPECT_EQ(eq.joint[0], SafeAction::Equalise);
  EXPECT_EQ(eq.joint[1], SafeAction::Equalise);
  EXPECT_NE(eq.sim.fault_reason.find("; safe action: equalise on every joint"), std::string::npos)
      << eq.sim.fault_reason;
}

TEST(SafeAction, TheSafetyOutputsAreSetOnceAndAllocateNothing) {
  SupervisorConfig sc;
  Supervisor sup(sc, 1e-3, {5.0, 5.0});
  Measurement m(2);
  ReferenceSample r(2);
  sup.reset(m, r);
  SafetyOutputs out(2);
  SafeActionConfig c;
  c.checks = SafeAction::Vent;
  {
    testing::AllocationCounter count;
    EXPECT_FALSE(out.update(sup, nullptr, c));  // not safe yet
    sup.enter_diagnosis(0.1, 1, "test");        // a diagnosis without a diagnoser: the checks' action
    EXPECT_TRUE(out.update(sup, nullptr, c));
    EXPECT_FALSE(out.update(sup, nullptr, c));  // once
    out.refused(1);
    EXPECT_EQ(count.count(), 0u);
  }
  EXPECT_EQ(out.positions()[0], SafeAction::Vent);
  EXPECT_EQ(out.positions()[1], SafeAction::Hold);
  EXPECT_EQ(out.words(), "; safe action: vent on every joint (not available here: held instead)");
  out.reset();
  EXPECT_EQ(out.action(), SafeAction::Hold);
  EXPECT_EQ(out.words(), "");
}

std::string rejection(const std::string& yaml) {
  try {
    (void)parse_scenario(yaml, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<accepted>";
}

TEST(SafeAction, BadKeysNameTheKeyAndTheAllowedValues) {
  EXPECT_NE(rejection("plant: {type: pam-rig}\nfdi: {safe_action: {valve: dump}}\n")
                .find("key 'fdi.safe_action.valve': expected one of hold, vent, equalise (got 'dump')"),
            std::string::npos);
  EXPECT_NE(rejection("plant: {type: pam-rig}\nfdi: {safe_action: {valves: vent}}\n")
                .find("unknown key 'fdi.safe_action.valves'"),
            std::string::npos);
  EXPECT_NE(rejection("supervisor: {safe_action: vent}\n")
                .find("key 'supervisor.safe_action': 'vent' needs plant type pam-rig"),
            std::string::npos);
  EXPECT_NE(rejection("plant: {type: pam-rig}\nsupervisor: {safe_action: stop}\n")
                .find("key 'supervisor.safe_action': expected one of hold, vent, equalise (got 'stop')"),
            std::string::npos);
  EXPECT_NE(rejection("plant: {type: pam-rig, safety_valve: {sonic_conductance: 0}}\n")
                .find("key 'plant.safety_valve.sonic_conductance'"),
            std::string::npos);
  EXPECT_NE(rejection("plant: {type: pam-rig, safety_valve: {equalise_pressure: 5.0e5}}\n")
                .find("key 'plant.safety_valve.equalise_pressure': must not exceed the supply pressure"),
            std::string::npos);
  // Good values are read (and a torque-driven arm's diagnosis holds).
  const Scenario s = parse_scenario(
      "plant: {type: pam-rig, safety_valve: {sonic_conductance: 2.0e-8, critical_ratio: 0.4, equalise_pressure: "
      "1.5e5}}\nsupervisor: {safe_action: equalise}\nfdi: {safe_action: {valve: vent}}\n",
      "good.yaml");
  EXPECT_EQ(s.plant.rig.safety_valve.sonic_conductance, 2.0e-8);
  EXPECT_EQ(s.plant.rig.safety_valve.critical_ratio, 0.4);
  EXPECT_EQ(s.plant.rig.safety_valve.equalise_pressure, 1.5e5);
  EXPECT_EQ(s.simulation.safe_action.checks, SafeAction::Equalise);
  EXPECT_EQ(s.simulation.safe_action.valve, SafeAction::Vent);
  const Scenario arm = parse_scenario("fdi: {enabled: true}\n", "arm.yaml");
  EXPECT_EQ(arm.simulation.safe_action.valve, SafeAction::Hold);
  EXPECT_EQ(arm.simulation.safe_action.supply, SafeAction::Hold);
}

}  // namespace
}  // namespace pamctl
