// The PAM rig in the loop (issue 6) and the loop's fault handling (issue 8): sensing and
// actuation chain, actuator inverse, every controller on the nominal rig, robustness and
// fault-injection scenarios, adaptation freeze, safe state.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "alloc_counter.hpp"
#include "pamctl/control/baselines.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/control/smc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;

namespace {

const std::filesystem::path kScenarios = PAMCTL_SOURCE_DIR "/scenarios";

Scenario rig(const std::string& extra = "", double duration = 20.0) {
  return parse_scenario(
      "plant: {type: pam-rig}\nsimulation: {duration: " + std::to_string(duration) + "}\nmetrics: {from: 0}\n" + extra,
      "<test rig>");
}

std::size_t col(const SignalLog& log, const std::string& name) { return log.index(name); }

/// max |e_j| over t >= t0 of a finished run.
double max_error(const SimulationResult& r, std::size_t j, double t0) {
  const std::size_t ce = col(r.log, "e" + std::to_string(j + 1));
  double m = 0.0;
  for (std::size_t k = 0; k < r.log.rows(); ++k)
    if (r.log.at(k, 0) >= t0) m = std::max(m, std::abs(r.log.at(k, ce)));
  return m;
}

/// A rig measurement at (q1, q2), at rest, every chamber at 3 bar absolute.
Measurement rig_measurement(double q1, double q2) {
  Measurement m(2);
  m.q << q1, q2;
  m.p = Eigen::VectorXd::Constant(4, 3e5);
  return m;
}

/// The reference (1, 0) rad at rest.
ReferenceSample step_target() {
  ReferenceSample r(2);
  r.q << 1.0, 0.0;
  return r;
}

}  // namespace

TEST(RigSensing, EncoderQuantisationStepIs2PiOver14400) {
  // Rigid paper plant, ideal otherwise: every measured angle is an integer number of counts
  // and the smallest non-zero change between samples is exactly one count.
  Scenario s =
      parse_scenario("sensors: {encoder_counts: 14400}\nsimulation: {duration: 2}\nmetrics: {from: 0}\n", "<enc>");
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted);
  const double lsb = 2.0 * std::numbers::pi / 14400.0;
  const std::size_t cq = col(r.sim.log, "meas.q1"), ct = col(r.sim.log, "q1");
  double smallest = 1e9, worst_residual = 0.0, max_quant_err = 0.0;
  for (std::size_t k = 0; k < r.sim.log.rows(); ++k) {
    const double q = r.sim.log.at(k, cq);
    worst_residual = std::max(worst_residual, std::abs(q / lsb - std::nearbyint(q / lsb)));
    max_quant_err = std::max(max_quant_err, std::abs(q - r.sim.log.at(k, ct)));
    if (k > 0) {
      const double d = std::abs(q - r.sim.log.at(k - 1, cq));
      if (d > 0) smallest = std::min(smallest, d);
    }
  }
  EXPECT_LT(worst_residual, 1e-6);
  EXPECT_NEAR(smallest, lsb, 1e-12);
  EXPECT_LE(max_quant_err, 0.5 * lsb + 1e-12);
}

TEST(RigSensing, DelayShiftsTheReadingByWholeSamples) {
  Scenario s = parse_scenario("sensors: {delay: 3}\nsimulation: {duration: 1}\nmetrics: {from: 0}\n", "<delay>");
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted);
  const std::size_t cm = col(r.sim.log, "meas.q1"), ct = col(r.sim.log, "q1");
  for (std::size_t k = 3; k < r.sim.log.rows(); ++k) ASSERT_EQ(r.sim.log.at(k, cm), r.sim.log.at(k - 3, ct)) << k;
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(r.sim.log.at(k, cm), r.sim.log.at(0, ct));
}

TEST(RigSensing, NoiseIsSeededAndHasTheStatedSpread) {
  const std::string yaml =
      "sensors: {noise_std: 1.0e-3, noise_seed: 11}\nsimulation: {duration: 2}\nmetrics: {from: 0}\n";
  const auto a = simulate_scenario(parse_scenario(yaml, "<n>"), false);
  const auto b = simulate_scenario(parse_scenario(yaml, "<n>"), false);
  const auto c = simulate_scenario(parse_scenario("sensors: {noise_std: 1.0e-3, noise_seed: 12}\nsimulation: "
                                                  "{duration: 2}\nmetrics: {from: 0}\n",
                                                  "<n>"),
                                   false);
  const std::size_t cm = col(a.sim.log, "meas.q1"), ct = col(a.sim.log, "q1");
  double sum2 = 0.0;
  bool differs = false;
  for (std::size_t k = 0; k < a.sim.log.rows(); ++k) {
    ASSERT_EQ(a.sim.log.at(k, cm), b.sim.log.at(k, cm));
    differs = differs || a.sim.log.at(k, cm) != c.sim.log.at(k, cm);
    const double n = a.sim.log.at(k, cm) - a.sim.log.at(k, ct);
    sum2 += n * n;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(a.sim.log.rows())), 1e-3, 1e-4);
}

TEST(RigActuation, DacQuantisesTheValveCommandTo12Bits) {
  const auto r = simulate_scenario(rig("controller: {type: pid}\n", 2.0), false);
  ASSERT_FALSE(r.sim.aborted);
  const double lsb = 10.0 / 4095.0;
  const std::size_t cu = col(r.sim.log, "u1"), cc = col(r.sim.log, "cmd.u1");
  for (std::size_t k = 0; k < r.sim.log.rows(); ++k) {
    const double u = r.sim.log.at(k, cu);
    ASSERT_GE(u, 0.0);
    ASSERT_LE(u, 10.0);
    ASSERT_NEAR(u / lsb, std::nearbyint(u / lsb), 1e-6) << k;
    const double want = std::clamp(r.sim.log.at(k, cc), 0.0, 10.0);
    ASSERT_LE(std::abs(u - want), 0.5 * lsb + 1e-12) << k;
  }
}

TEST(RigActuation, ActuatorInverseNeedsPressureSensors) {
  Scenario s = rig("sensors: {pressure: false}\n", 1.0);
  try {
    (void)simulate_scenario(s, false);
    ADD_FAILURE() << "inverse drive without pressure sensors accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'sensors.pressure'"), std::string::npos) << e.what();
  }
  // the library-level guard: PamDrive itself refuses a measurement without pressures
  PamDrive bare(make_controller(s.controller), PamDriveConfig{}, s.plant.rig);
  Measurement m(2);
  ReferenceSample r(2);
  EXPECT_THROW(bare.reset(m, r), std::invalid_argument);
  // volts mode needs none
  Scenario v = rig("sensors: {pressure: false}\ncontroller: {type: pid, drive: volts, volt_gain: [1, 1]}\n", 1.0);
  EXPECT_NO_THROW(simulate_scenario(v, false));
}

TEST(RigActuation, InverseModelTorqueMatchesThePlantWithoutHysteresis) {
  // With hysteresis off and force_scale 1, the drive's τ̂ is the plant's muscle torque.
  const Scenario s = parse_scenario(
      "plant: {type: pam-rig, hysteresis: {enabled: false}}\nsimulation: {duration: 1}\nmetrics: {from: 0}\n", "<h>");
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted);
  const std::size_t ch = col(r.sim.log, "ctrl.drive.tau_hat1"), cm = col(r.sim.log, "plant.tau_m1");
  for (std::size_t k = 0; k < r.sim.log.rows(); k += 50)
    EXPECT_NEAR(r.sim.log.at(k, ch), r.sim.log.at(k, cm), 1e-3 + 1e-3 * std::abs(r.sim.log.at(k, cm))) << k;
}

TEST(RigScenario, DefaultsAreTheRigsAndAreRecorded) {
  const Scenario s = rig();
  EXPECT_EQ(s.plant.type, "pam-rig");
  EXPECT_EQ(s.simulation.sensors.encoder_counts, 14400);
  EXPECT_EQ(s.simulation.actuator.dac_bits, 12);
  EXPECT_TRUE(s.simulation.sensors.pressure);
  EXPECT_DOUBLE_EQ(s.plant.rig.arm.P1, 0.05);
  EXPECT_DOUBLE_EQ(s.plant.rig.arm.P2, 0.1);
  EXPECT_NE(s.effective_yaml.find("encoder_counts: 14400"), std::string::npos);
  EXPECT_NE(s.effective_yaml.find("dac_bits: 12"), std::string::npos);
  // switching the controller keeps the rig's gains (the "pam-rig" defaults next to each law, e.g. smc_defaults), not
  // the paper's: SMC's and PID's from `pamctl tune scenarios/tuning/rig-smc.yaml` / `rig-pid.yaml` (docs/tuning.md)
  const Scenario p = with_controller(s, "smc");
  EXPECT_DOUBLE_EQ(p.controller.get<SmcConfig>().K[0], 0.8389);
  EXPECT_DOUBLE_EQ(p.controller.get<SmcConfig>().lambda[1], 20.79);
  EXPECT_DOUBLE_EQ(p.controller.get<SmcConfig>().phi[0], 0.8521);
  EXPECT_DOUBLE_EQ(with_controller(s, "pid").controller.get<PidConfig>().Kp[0], 34.69);
  EXPECT_NE(PidConfig{}.Kp[0], 34.69);  // the torque plant keeps its own
}

TEST(RigScenario, BadRigInputNamesTheKey) {
  auto msg = [](const std::string& y) {
    try {
      (void)parse_scenario(y, "rig.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg("plant: {type: pam-rig, muscle: {force_scale: -1}}\n").find("plant.muscle.force_scale"),
            std::string::npos);
  EXPECT_NE(msg("plant: {type: pam-rig, supply_schedule: {t: [2, 1], p: [1, 2]}}\n").find("strictly increasing"),
            std::string::npos);
  EXPECT_NE(msg("sensors: {pressure: true}\n").find("pam-rig"), std::string::npos);
  EXPECT_NE(msg("controller: {type: smc, drive: volts}\n").find("pam-rig"), std::string::npos);
  EXPECT_NE(msg("faults: [{type: valve-stuck, joint: 1, value: 7}]\n").find("pam-rig"), std::string::npos);
  EXPECT_NE(msg("plant: {type: pam-rig}\nfaults: [{type: valve-stuck, joint: 1}]\n").find("faults[0].value"),
            std::string::npos);
  EXPECT_NE(msg("plant: {type: pam-rig}\nfaults: [{type: melt-down}]\n").find("encoder-dropout"), std::string::npos);
  EXPECT_NE(msg("plant: {type: pam-rig}\nfaults: [{type: encoder-stuck, joint: 3}]\n").find("faults[0].joint"),
            std::string::npos);
  EXPECT_NE(msg("plant: {type: pam-rig, initial_q: [1.5, 0]}\n").find("plant.type"), std::string::npos);
}

TEST(RigScenario, BadFaultModelInputNamesTheKeyAndTheAllowedValues) {
  auto msg = [](const std::string& faults) {
    try {
      (void)parse_scenario("plant: {type: pam-rig}\nfaults: [" + faults + "]\n", "rig.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto has = [](const std::string& m, const std::string& part) {
    return m.find(part) != std::string::npos && m.find("rig.yaml") != std::string::npos;
  };
  EXPECT_TRUE(has(msg("{type: muscle-leak}"), "faults[0].value")) << msg("{type: muscle-leak}");
  EXPECT_TRUE(has(msg("{type: muscle-leak}"), "required for muscle-leak: the leak's sonic conductance in m^3/(s Pa)"));
  EXPECT_TRUE(has(msg("{type: muscle-leak, value: 1.0e-3}"), "in (0, 1e-06]"));
  EXPECT_TRUE(has(msg("{type: muscle-burst, value: -1}"), "muscle-burst needs the burst's sonic conductance"));
  EXPECT_TRUE(has(msg("{type: muscle-leak, value: 1.0e-9, muscle: biceps}"), "faults[0].muscle"));
  EXPECT_TRUE(has(msg("{type: muscle-leak, value: 1.0e-9, muscle: biceps}"), "agonist, antagonist"));
  EXPECT_TRUE(has(msg("{type: encoder-slip, value: 0.01, muscle: agonist}"), "faults[0].muscle"));
  EXPECT_TRUE(has(msg("{type: encoder-slip, value: 0.01, muscle: agonist}"), "muscle-leak or muscle-burst"));
  EXPECT_TRUE(has(msg("{type: muscle-burst, ramp: 1}"), "faults[0].ramp"));
  EXPECT_TRUE(has(msg("{type: muscle-burst, ramp: 1}"), "applies only to type muscle-leak"));
  EXPECT_TRUE(has(msg("{type: muscle-leak, value: 1.0e-9, ramp: -1}"), "faults[0].ramp"));
  EXPECT_TRUE(
      has(msg("{type: valve-blockage, value: 1.5}"), "the fraction of the valve's conductance left, in (0, 1]"));
  EXPECT_TRUE(has(msg("{type: valve-blockage, value: 0}"), "faults[0].value"));
  EXPECT_TRUE(has(msg("{type: valve-blockage}"), "required for valve-blockage"));
  EXPECT_TRUE(has(msg("{type: encoder-slip, value: 7}"), "the angle the reading loses in rad"));
  EXPECT_TRUE(has(msg("{type: encoder-gain, value: 2}"), "the gain's drift rate in 1/s, in [-1, 1]"));
  EXPECT_TRUE(has(msg("{type: coupling-backlash, value: 0}"), "the dead band's width in rad, in (0, 0.5]"));
  EXPECT_TRUE(has(msg("{type: coupling-backlash, value: 0.01, joint: 3}"), "faults[0].joint"));
  EXPECT_EQ(msg("{type: muscle-leak, value: 1.0e-9, muscle: antagonist, ramp: 2}, {type: encoder-gain, value: 0.1}"),
            "no error");
  // The plant faults need the PAM rig; the encoder faults do not.
  auto torque = [](const std::string& faults) {
    try {
      (void)parse_scenario("faults: [" + faults + "]\n", "arm.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  for (const char* t : {"muscle-leak", "muscle-burst", "valve-blockage", "coupling-backlash"})
    EXPECT_NE(torque(std::string("{type: ") + t + ", value: 0.01}").find(std::string(t) + " needs plant type pam-rig"),
              std::string::npos)
        << t;
  EXPECT_EQ(torque("{type: encoder-slip, value: 0.01}, {type: encoder-gain, value: 0.01}"), "no error");
}

// Every controller keeps the nominal rig stable on the paper's step sequence (10 s: the first
// step and back). Bound stated in docs/rig-robustness.md: no abort, no safe state, max|e| < 0.5 rad
// for t >= 2 s (the rig's fuzzy and switching laws are far from the rigid-arm precision).
class RigEveryController : public ::testing::TestWithParam<std::string> {};

TEST_P(RigEveryController, NominalRigStaysStableWithinTheStatedBound) {
  const Scenario s = with_controller(rig("", 10.0), GetParam());
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_FALSE(r.sim.safe_state) << r.sim.fault_reason;
  for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(max_error(r.sim, j, 2.0), 0.5) << GetParam() << " joint " << j + 1;
}

INSTANTIATE_TEST_SUITE_P(Rig, RigEveryController,
                         ::testing::ValuesIn(tracking_controller_types()),  // every tracking type
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(RigRobustness, EveryRobustnessScenarioLoadsAndEafsmcStaysBounded) {
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(kScenarios / "robustness")) {
    Scenario s = load_scenario(e.path());
    s.simulation.duration = 12.0;
    s.metrics.t_to = 12.0;
    const auto r = simulate_scenario(s, false);
    ASSERT_FALSE(r.sim.aborted) << e.path() << ": " << r.sim.abort_reason;
    EXPECT_FALSE(r.sim.safe_state) << e.path() << ": " << r.sim.fault_reason;
    for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(max_error(r.sim, j, 2.0), 0.5) << e.path();
    ++files;
  }
  EXPECT_GE(files, 7u);
}

// ---- faults (issue 8) ------------------------------------------------------------------

struct FaultCase {
  std::string file;
  std::string reason;  ///< part of the fault report
  double earliest, latest;
};

class RigFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(RigFault, IsDetectedAndTheLoopGoesToTheSafeState) {
  const auto& fc = GetParam();
  Scenario s = load_scenario(kScenarios / "faults" / fc.file);
  s.simulation.fdi.enabled = false;  // the limit checks, the last line (the diagnosis: tests/fdi/)
  s.simulation.duration = 15.0;
  s.metrics.t_to = 15.0;
  const auto r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  ASSERT_TRUE(r.sim.safe_state) << fc.file << ": no safe state";
  EXPECT_NE(r.sim.fault_reason.find(fc.reason), std::string::npos) << r.sim.fault_reason;
  EXPECT_GE(r.sim.safe_state_time, fc.earliest);
  EXPECT_LE(r.sim.safe_state_time, fc.latest);
  // The whole run is logged; after the safe state every valve is at 5 V and the adapted
  // parameters no longer move.
  EXPECT_EQ(r.sim.log.rows(), 15001u);
  const std::size_t cu1 = col(r.sim.log, "u1"), cu2 = col(r.sim.log, "u2"), cs = col(r.sim.log, "loop.safe");
  const std::size_t cf = col(r.sim.log, "ctrl.F1"), cb = col(r.sim.log, "ctrl.B11");
  const auto k0 = static_cast<std::size_t>(std::llround(r.sim.safe_state_time / s.simulation.period));
  for (std::size_t k = k0; k < r.sim.log.rows(); ++k) {
    ASSERT_EQ(r.sim.log.at(k, cs), 1.0);
    // a stuck valve stays where it stuck (7 V); every other valve is centred
    ASSERT_NEAR(r.sim.log.at(k, cu1), fc.file == "valve-stuck.yaml" ? 7.0 : 5.0, 10.0 / 4095.0);
    ASSERT_NEAR(r.sim.log.at(k, cu2), 5.0, 10.0 / 4095.0);
    ASSERT_EQ(r.sim.log.at(k, cf), r.sim.log.at(k0, cf));
    ASSERT_EQ(r.sim.log.at(k, cb), r.sim.log.at(k0, cb));
  }
  for (std::size_t k = 0; k + 1 < k0; ++k) ASSERT_EQ(r.sim.log.at(k, cs), 0.0);
}

INSTANTIATE_TEST_SUITE_P(
    Faults, RigFault,
    ::testing::Values(FaultCase{"encoder-dropout.yaml", "joint 1 reading is not finite", 6.0, 6.0 + 1e-9},
                      FaultCase{"encoder-stuck.yaml", "stale measurement: joint 2", 6.4, 7.5},
                      FaultCase{"valve-stuck.yaml", "joint 1", 6.5, 9.0}, FaultCase{"supply-loss.yaml", "", 6.5, 15.0},
                      FaultCase{"command-limit.yaml", "persistent saturation: joint 1", 5.0, 15.0}),
    [](const auto& info) {
      std::string n = info.param.file.substr(0, info.param.file.find('.'));
      for (auto& c : n)
        if (c == '-') c = '_';
      return n;
    });

/// The first 8 s of a fault scenario with the supervisor reporting only (no safe state).
RunOutcome report_only(const std::string& file) {
  Scenario s = load_scenario(kScenarios / "faults" / file);
  s.simulation.fdi.enabled = false;  // the limit checks, the last line (the diagnosis: tests/fdi/)
  s.simulation.supervisor.safe_state = false;
  s.simulation.duration = 8.0;
  s.metrics.t_to = 8.0;
  return simulate_scenario(s, false);
}

TEST(RigFault, AdaptationIsFrozenWhileTheCommandSaturates) {
  // command-limit without the safe state: every sample whose command saturates freezes the
  // adaptation of the next update (conditional integration); FrozenEafsmcKeepsItsParameters-
  // Exactly shows that a frozen update leaves θ unchanged.
  const auto r = report_only("command-limit.yaml");
  ASSERT_FALSE(r.sim.aborted);
  EXPECT_FALSE(r.sim.safe_state);
  const std::size_t cz = col(r.sim.log, "loop.frozen"), cc = col(r.sim.log, "cmd.u1");
  std::size_t frozen = 0, saturated = 0;
  for (std::size_t k = 0; k < r.sim.log.rows(); ++k) {
    const bool sat = std::abs(r.sim.log.at(k, cc) - 5.0) > 0.15 && r.sim.log.at(k, 0) >= 4.0;
    if (sat) {
      ++saturated;
      ASSERT_EQ(r.sim.log.at(k, cz), 1.0) << "sample " << k << " saturated but adaptation not frozen";
    }
    if (r.sim.log.at(k, cz) == 1.0) ++frozen;
  }
  EXPECT_GT(saturated, 1000u);
  EXPECT_EQ(r.sim.frozen_samples, frozen);
  EXPECT_LT(frozen, r.sim.log.rows());  // free samples remain: the freeze is per sample
}

TEST(StudyHooks, DriveForwardsThemToItsInnerLaw) {
  // The generic layers (run, reproduce, the CLI) reach EAFSMC's extras through the Controller
  // hooks; through a PamDrive they get the inner law's answers without unwrapping it.
  Scenario s = rig("controller: {type: eafsmc}\n", 1.0);
  auto ctrl = make_controller(s);
  const auto& ea = dynamic_cast<const Eafsmc&>(dynamic_cast<const PamDrive&>(*ctrl).inner());
  Measurement m = rig_measurement(0.5, 0.5);
  const ReferenceSample r = step_target();
  Eigen::VectorXd u(2);
  ctrl->reset(m, r);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(ctrl->update(0.001 * k, 0.001, m, r, u), ControlStatus::Ok);
  EXPECT_EQ(ctrl->introspection(), ea.introspection());  // the drive forwards one pointer, the law's
  EXPECT_EQ(introspect(*ctrl).rule_count(), 3 * ea.grid_rules() + ea.single_rules());
  EXPECT_EQ(introspect(*ctrl).rule_breakdown(), "(m+1) x " + std::to_string(ea.grid_rules()) +
                                                    " (grid over s: F^_j, b^_j1..b^_jm) + " +
                                                    std::to_string(ea.single_rules()) + " (single-input h^_j)");
  const auto summary = introspect(*ctrl).adapted_state_summary();
  EXPECT_EQ(summary.what, "final consequents");
  ASSERT_EQ(summary.values.size(), 2u);
  EXPECT_EQ(summary.values[0].first, "max |theta_grid|");
  EXPECT_EQ(summary.values[0].second, ea.state().grid.cwiseAbs().maxCoeff());
  EXPECT_EQ(summary.values[1].second, ea.state().theta_h.cwiseAbs().maxCoeff());
  const auto mfs = introspect(*ctrl).membership_figures();
  ASSERT_EQ(mfs.size(), 2u);
  EXPECT_EQ(mfs[0].stem, "membership_grid");
  EXPECT_EQ(mfs[0].partition, &ea.config().mf_grid);
  EXPECT_EQ(mfs[1].partition, &ea.config().mf_single);
  const std::vector<std::string> outs{"F1", "F2", "B11", "B12", "B21", "B22"};
  EXPECT_EQ(introspect(*ctrl).adapted_surface_names(), outs);
  Eigen::VectorXd sv(2), F, H;
  Eigen::MatrixXd B;
  sv << 0.3, -0.2;
  ea.evaluate(sv, F, B, H);
  double v[6] = {};
  introspect(*ctrl).adapted_surface(sv, v);
  EXPECT_EQ(v[0], F[0]);
  EXPECT_EQ(v[1], F[1]);
  EXPECT_EQ(v[2], B(0, 0));
  EXPECT_EQ(v[3], B(0, 1));
  EXPECT_EQ(v[4], B(1, 0));
  EXPECT_EQ(v[5], B(1, 1));
  // The Lyapunov re-run: the inner law's repeat inside a drive like this one (volts, same
  // gains), so the repeat drives the rig like the first run and the check runs on the rig.
  const auto wrapped = lyapunov_rerun_of(*ctrl);
  ASSERT_NE(wrapped.controller.get(), nullptr);
  ASSERT_NE(dynamic_cast<const PamDrive*>(wrapped.controller.get()), nullptr);
  EXPECT_EQ(wrapped.controller->name(), "eafsmc");
  EXPECT_EQ(wrapped.s_bound, ea.config().lyapunov_s_bound);
  const auto again = ea.lyapunov_rerun();
  ASSERT_NE(again.controller.get(), nullptr);
  EXPECT_EQ(again.controller->name(), "eafsmc");
  EXPECT_EQ(again.s_bound, ea.config().lyapunov_s_bound);
  EXPECT_FALSE(introspect(*again.controller).ended_at_lyapunov_reference());  // θ(0) ≠ θ* before its run
  const auto run = simulate_scenario(s, true);
  ASSERT_FALSE(run.sim.aborted) << run.sim.abort_reason;
  EXPECT_TRUE(run.lyapunov.available);  // the repeat reproduced the first run exactly (else it throws)
  ASSERT_EQ(run.lyapunov.violation_fraction.size(), 2u);
  EXPECT_NO_THROW((void)run.sim.log.index("ctrl.V1"));
}

TEST(StudyHooks, FixedGainLawHasNothingToReport) {
  auto ctrl = make_controller(parse_scenario("controller: {type: smc}\n", "<smc>"));
  EXPECT_TRUE(introspect(*ctrl).rule_breakdown().empty());
  EXPECT_TRUE(introspect(*ctrl).adapted_state_summary().values.empty());
  EXPECT_EQ(lyapunov_rerun_of(*ctrl).controller.get(), nullptr);
  EXPECT_TRUE(introspect(*ctrl).membership_figures().empty());
  EXPECT_TRUE(introspect(*ctrl).adapted_surface_names().empty());
  const auto dir = std::filesystem::temp_directory_path() / "pamctl_hooks_smc_figures";
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(write_controller_figures(*ctrl, dir, "SMC", false).empty());
  EXPECT_FALSE(std::filesystem::exists(dir / "plots"));
}

TEST(RigFault, FrozenEafsmcKeepsItsParametersExactly) {
  // Direct check of the contract: with freeze_adaptation(true) an update leaves θ unchanged.
  Scenario s = rig("controller: {type: eafsmc}\n", 1.0);
  auto ctrl = make_controller(s);
  auto& drive = dynamic_cast<PamDrive&>(*ctrl);
  auto& ea = dynamic_cast<Eafsmc&>(drive.inner());
  Measurement m = rig_measurement(0.5, 0.5);
  const ReferenceSample r = step_target();
  Eigen::VectorXd u(2);
  ctrl->reset(m, r);
  ASSERT_EQ(ctrl->update(0.0, 1e-3, m, r, u), ControlStatus::Ok);
  const EafsmcState before = ea.state();
  ctrl->freeze_adaptation(true);
  for (int k = 1; k <= 50; ++k) {
    m.q[0] += 1e-3;
    ASSERT_EQ(ctrl->update(1e-3 * k, 1e-3, m, r, u), ControlStatus::Ok);
  }
  EXPECT_EQ((ea.state().grid - before.grid).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((ea.state().theta_h - before.theta_h).cwiseAbs().maxCoeff(), 0.0);
  ctrl->freeze_adaptation(false);
  m.q[0] += 1e-3;
  ASSERT_EQ(ctrl->update(0.051, 1e-3, m, r, u), ControlStatus::Ok);
  ASSERT_EQ(ctrl->update(0.052, 1e-3, m, r, u), ControlStatus::Ok);
  EXPECT_GT((ea.state().grid - before.grid).cwiseAbs().maxCoeff(), 0.0);
}

TEST(RigFault, SupervisorCanReportWithoutStopping) {
  const auto r = report_only("encoder-stuck.yaml");
  EXPECT_FALSE(r.sim.safe_state);
  EXPECT_NE(r.sim.fault_reason.find("stale"), std::string::npos);
}

TEST(RigRealtime, PamDriveUpdateAllocatesNothingInEveryMode) {
  for (const char* drive : {"inverse", "volts", "observer"}) {
    for (const char* type : {"eafsmc", "smc", "pid"}) {
      const Scenario s = rig(std::string("controller: {type: ") + type + ", drive: " + drive + "}\n", 1.0);
      auto ctrl = make_controller(s);
      Measurement m = rig_measurement(0.5, 0.4);
      const ReferenceSample r = step_target();
      Eigen::VectorXd u(2);
      ctrl->reset(m, r);
      std::size_t allocations = 0;
      {
        pamctl::testing::AllocationCounter counter;
        for (int k = 0; k < 200; ++k) {
          m.q[0] += 1e-4;
          ctrl->freeze_adaptation(k % 7 == 0);
          (void)ctrl->update(1e-3 * k, 1e-3, m, r, u);
        }
        allocations = counter.count();
      }
      EXPECT_EQ(allocations, 0u) << type << " drive " << drive;
      EXPECT_TRUE(u.allFinite());
    }
  }
}

// Box projection of θ_f, θ_h (the soak's remedy for parameter drift under noise): every path
// (fixed two-joint dense on the rig, sparse on the 3-link arm) keeps the consequents inside.
TEST(EafsmcBox, ConsequentsStayInsideTheBoxOnEveryPath) {
  auto check = [](const Eafsmc& ea, double fmax, double hmax) {
    const Eigen::Index m = ea.dof();
    double worst = 0.0;
    for (Eigen::Index l = 0; l < ea.state().grid.rows(); ++l)
      for (Eigen::Index j = 0; j < m; ++j) worst = std::max(worst, std::abs(ea.state().grid(l, j)));
    EXPECT_LE(worst, fmax);
    EXPECT_GT(worst, 0.5 * fmax);  // the box was reached: the test exercises the clamp
    EXPECT_LE(ea.state().theta_h.cwiseAbs().maxCoeff(), hmax);
  };
  {
    Scenario s = load_scenario(kScenarios / "soak" / "eafsmc-rig-1h.yaml");
    s.simulation.duration = 30.0;
    s.metrics.t_to = 30.0;
    s.controller.get<EafsmcConfig>().theta_f_max = 100.0;
    s.controller.get<EafsmcConfig>().theta_h_max = 0.01;
    const auto r = simulate_scenario(s, false);
    ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
    const auto& d = dynamic_cast<const PamDrive&>(*r.final_controller);
    check(dynamic_cast<const Eafsmc&>(d.inner()), 100.0, 0.01);
  }
  {
    Scenario s = load_scenario(kScenarios / "arm3-eafsmc.yaml");
    s.simulation.duration = 3.0;
    s.metrics.t_from = 0.0;
    s.metrics.t_to = 3.0;
    s.controller.get<EafsmcConfig>().theta_f_max = 2.0;
    s.controller.get<EafsmcConfig>().theta_h_max = 1e-3;
    const auto r = simulate_scenario(s, false);
    ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
    check(dynamic_cast<const Eafsmc&>(*r.final_controller), 2.0, 1e-3);
  }
}

TEST(EafsmcLogging, LyapunovColumnsCanBeSwitchedOff) {
  Scenario on = parse_scenario("controller: {type: eafsmc}\nsimulation: {duration: 3}\n", "<v>");
  Scenario off = parse_scenario("controller: {type: eafsmc, log_lyapunov: false}\nsimulation: {duration: 3}\n", "<v>");
  const auto a = simulate_scenario(on, true), b = simulate_scenario(off, true);
  ASSERT_FALSE(a.sim.aborted);
  ASSERT_FALSE(b.sim.aborted);
  EXPECT_NO_THROW((void)a.sim.log.index("ctrl.V1"));
  EXPECT_THROW((void)b.sim.log.index("ctrl.V1"), std::exception);
  EXPECT_TRUE(a.lyapunov.available);
  EXPECT_FALSE(b.lyapunov.available);
  // the control itself is the same
  const std::size_t ca = a.sim.log.index("tau1"), cb = b.sim.log.index("tau1");
  for (std::size_t k = 0; k < a.sim.log.rows(); ++k) ASSERT_EQ(a.sim.log.at(k, ca), b.sim.log.at(k, cb));
}
