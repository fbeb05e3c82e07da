// Encoders only, volts out (issue 18, item 2): the ChamberObserver and PamDrive's observer
// mode. The observer against the plant's own pressures, the decay of an initial error, closed
// loop against the pressure-sensed inverse and against volts, a wrong valve conductance, and
// the configuration's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "pamctl/control/chamber_observer.hpp"
#include "pamctl/control/momentum_observer.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/sim/simulator.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;

namespace {

const std::filesystem::path kScenarios = PAMCTL_SOURCE_DIR "/scenarios";

Scenario rig(const std::string& extra, double duration, const std::string& plant = "") {
  return parse_scenario("plant: {type: pam-rig" + plant + "}\nsensors: {pressure: false}\nsimulation: {duration: " +
                            std::to_string(duration) + "}\nmetrics: {from: 0}\n" + extra,
                        "<observer test>");
}

double rmse(const RunOutcome& r, std::size_t j) { return r.metrics.joints[j].rmse; }

/// Open-loop excitation: both valves swing ±1.5 V around the centre at 1.3 / 0.7 Hz.
class Swing final : public Controller {
 public:
  Swing() : Controller(2, Eigen::VectorXd()) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "swing"; }
  void reset(const Measurement&, const ReferenceSample&) override {}
  ControlStatus update(double t, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
    u[0] = 5.0 + 1.5 * std::sin(2.0 * 3.141592653589793 * 1.3 * t);
    u[1] = 5.0 + 1.5 * std::sin(2.0 * 3.141592653589793 * 0.7 * t);
    return ControlStatus::Ok;
  }
};

}  // namespace

// With the plant's own model, the estimate follows the plant's chamber pressures within a few
// hundred pascal (of ≈ 3e5) along a closed-loop EAFSMC run on encoders only. The plant is
// integrated about as finely as the observer integrates its copy (3 RK4 steps per period,
// h = 333 µs; the observer's is ≤ 250 µs): at the rig's default (one step per period, issue 35) the plant's own
// integration error adds up to 1.1 kPa (docs/pam-accuracy.md "Integrator"), which is not the observer's.
TEST(ChamberObserver, FollowsThePlantsPressuresWithTheExactModel) {
  Scenario s = load_scenario(kScenarios / "rig-paper-observer.yaml");
  s.simulation.duration = 10.0;
  s.simulation.substeps = 3;
  s.simulation.max_substeps = 0;
  const RunOutcome r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  const auto& log = r.sim.log;
  double worst = 0.0;
  for (const char* m : {"ag1", "an1", "ag2", "an2"}) {
    const std::size_t est = log.index(std::string("ctrl.drive.p_") + m);
    const std::size_t tru = log.index(std::string("plant.P_") + m);
    for (std::size_t k = 0; k < log.rows(); ++k) worst = std::max(worst, std::abs(log.at(k, est) - log.at(k, tru)));
  }
  EXPECT_LT(worst, 1.0e3);
}

// An observer that starts wrong (it believes 0.5 bar where the chambers hold 3 bar) converges:
// the chamber equations contract in P. Open loop, both valves swinging.
TEST(ChamberObserver, AnInitialErrorDecays) {
  Scenario s = rig("", 3.0, ", initial_mode: equal, initial_pressure: 3.0e5");
  s.simulation.integrator = Integrator::Dopri5;
  const auto plant = make_plant(s);
  const auto ref = make_reference(s);
  Swing c;
  const SignalLog log = simulate(*plant, *ref, c, s.simulation).log;
  PamRigConfig believed = s.plant.rig;
  believed.initial_pressure = 0.5e5;
  ChamberObserver obs(believed);
  const std::size_t cq1 = log.index("q1"), cu1 = log.index("u1"), cp = log.index("plant.P_ag1"),
                    cn = log.index("plant.P_an1");
  double q[2] = {log.at(0, cq1), log.at(0, cq1 + 1)};
  obs.reset(q);
  const double e0 = std::abs(obs.p_ag(0) - log.at(0, cp));
  double e_at_1s = 0.0, e_end = 0.0;
  for (std::size_t k = 1; k < log.rows(); ++k) {
    q[0] = log.at(k, cq1);
    q[1] = log.at(k, cq1 + 1);
    const double u[2] = {log.at(k - 1, cu1), log.at(k - 1, cu1 + 1)};  // held over (t_{k-1}, t_k]
    ASSERT_TRUE(obs.advance(q, u, s.simulation.period));
    const double e = std::max(std::abs(obs.p_ag(0) - log.at(k, cp)), std::abs(obs.p_an(0) - log.at(k, cn)));
    if (log.at(k, 0) <= 1.0) e_at_1s = e;
    e_end = e;
  }
  std::printf("[observer] initial error %.0f Pa, after 1 s %.0f Pa, after 3 s %.0f Pa\n", e0, e_at_1s, e_end);
  EXPECT_GT(e0, 2.0e5);
  EXPECT_LT(e_at_1s, 0.05 * e0);
  EXPECT_LT(e_end, 2.0e3);
  // Non-finite input: refused, the estimate kept.
  const double before = obs.p_ag(0);
  const double bad_u[2] = {std::nan(""), 5.0};
  EXPECT_FALSE(obs.advance(q, bad_u, 1e-3));
  EXPECT_EQ(obs.p_ag(0), before);
}

// Closed loop on the paper's steps: encoders only through the observer tracks as well as the
// inverse on measured pressures (within 15 % + 1 mrad), and 4 times better than reading the law's
// output as volts (the paper's way, which the model does not support: docs/rig-volts.md).
TEST(ChamberObserver, EncodersOnlyTracksLikeThePressureSensedInverse) {
  for (const char* type : {"eafsmc", "smc"}) {
    const Scenario obs = with_controller(load_scenario(kScenarios / "rig-paper-observer.yaml"), type);
    const Scenario inv = with_controller(load_scenario(kScenarios / "robustness" / "nominal.yaml"), type);
    const Scenario vol = with_controller(load_scenario(kScenarios / "rig-paper-volts.yaml"), type);
    ASSERT_EQ(obs.controller.drive, "observer");
    ASSERT_FALSE(obs.simulation.sensors.pressure);
    const RunOutcome a = simulate_scenario(obs, false), b = simulate_scenario(inv, false),
                     c = simulate_scenario(vol, false);
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_LT(rmse(a, j), 1.15 * rmse(b, j) + 1e-3) << type << " joint " << j + 1;
      EXPECT_LT(4.0 * rmse(a, j), rmse(c, j)) << type << " joint " << j + 1;
    }
  }
}

// The rig's valve conductance is not sourced (docs/rig-components.md: the public MPYE driver's
// is 4.4 times lower). With the plant at 0.23 C and the observer believing the model's C, the
// estimate runs ahead of the chambers and tracking degrades (measured 0.043 / 0.071 rad against
// 0.016 / 0.015 with the right C), but stays far better than volts (0.415 / 0.416).
TEST(ChamberObserver, AFourTimesTooHighConductanceDegradesButTracks) {
  Scenario s = load_scenario(kScenarios / "rig-paper-observer.yaml");
  for (auto& j : s.plant.rig.joints) j.valve.sonic_conductance *= 0.23;
  s.controller.drive_config.observer_conductance_scale = 1.0 / 0.23;
  s.controller.drive_config.observer_momentum_gain = 0.0;  // the chamber observer alone
  const RunOutcome r = simulate_scenario(s, false);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_LT(rmse(r, 0), 0.1);
  EXPECT_LT(rmse(r, 1), 0.1);
  EXPECT_GT(rmse(r, 0) + rmse(r, 1), 0.02 + 0.02);  // the error costs accuracy: the test sees it
}

TEST(ChamberObserver, ConfigurationErrorsNameTheKey) {
  // observer needs no pressure sensors; inverse does, and its message offers observer
  EXPECT_NO_THROW((void)make_controller(rig("controller: {type: smc, drive: observer}\n", 1.0)));
  try {
    (void)make_controller(rig("controller: {type: smc, drive: inverse}\n", 1.0));
    ADD_FAILURE() << "inverse without pressure sensors accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("observer"), std::string::npos) << e.what();
  }
  try {
    (void)rig("controller: {type: smc, drive: observer, observer_conductance_scale: 0}\n", 1.0);
    ADD_FAILURE() << "observer_conductance_scale 0 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("observer_conductance_scale"), std::string::npos) << e.what();
  }
  try {
    (void)rig("controller: {type: smc, drive: observe}\n", 1.0);
    ADD_FAILURE() << "unknown drive accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("observer"), std::string::npos) << e.what();
  }
}

// The momentum residual recovers a torque the model misses, without accelerations: the
// rig's arm driven by τ̂ + d with a constant unknown d; r → d at the rate K.
TEST(MomentumObserver, ResidualConvergesToTheMissingTorque) {
  const Scenario s = rig("", 1.0);
  const auto arm = make_arm(s.plant.rig.arm);
  const double K = 20.0, dt = 1e-4;
  MomentumObserver obs(*arm, K);
  Eigen::VectorXd q(2), dq(2), tau_hat(2), d(2), ddq(2);
  q << 0.3, -0.2;
  dq << 0.5, -0.4;
  d << 0.4, -0.25;
  obs.reset(q, dq);
  double err_at_5_tau = 0.0;
  for (int k = 1; k <= 20000; ++k) {  // 2 s
    const double t = k * dt;
    tau_hat << 0.2 * std::sin(3.0 * t), 0.1 * std::cos(2.0 * t);  // what the model believes acts
    arm->forward_dynamics(q, dq, tau_hat + d, ddq);               // what acts
    dq += dt * ddq;
    q += dt * dq;
    ASSERT_TRUE(obs.update(q, dq, tau_hat, dt));
    if (std::abs(t - 5.0 / K) < 0.5 * dt) err_at_5_tau = (obs.residual() - d).cwiseAbs().maxCoeff();
  }
  EXPECT_LT(err_at_5_tau, 0.02 * d.cwiseAbs().maxCoeff());      // e^-5 ≈ 0.7 % + the rectangle rule
  EXPECT_LT((obs.residual() - d).cwiseAbs().maxCoeff(), 2e-3);  // at 2 s
  EXPECT_THROW(MomentumObserver(*arm, 0.0), std::invalid_argument);
}

// With the valve conductance 4.4 times off, the residual (the default observer_momentum_gain)
// restores SMC's tracking: at least 3 times better than the chamber observer alone.
TEST(ChamberObserver, MomentumResidualCorrectsAWrongConductance) {
  Scenario s = with_controller(load_scenario(kScenarios / "rig-paper-observer.yaml"), "smc");
  for (auto& j : s.plant.rig.joints) j.valve.sonic_conductance *= 0.23;
  s.controller.drive_config.observer_conductance_scale = 1.0 / 0.23;
  ASSERT_GT(s.controller.drive_config.observer_momentum_gain, 0.0);
  const RunOutcome with = simulate_scenario(s, false);
  s.controller.drive_config.observer_momentum_gain = 0.0;
  const RunOutcome without = simulate_scenario(s, false);
  for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(3.0 * rmse(with, j), rmse(without, j)) << j;
}

// On pressure regulators the inverse is static (pam::regulator_volts of the setpoint difference
// whose nominal torque is the law's output): SMC and EAFSMC track within 0.03 rad, where the flow
// valve's proportional torque loop on the same regulators gave 0.071 / 0.083 (SMC).
TEST(PamDrivePressureValve, StaticInverseTracks) {
  for (const char* type : {"smc", "eafsmc"}) {
    const Scenario s = with_controller(load_scenario(kScenarios / "rig-pressure-valve.yaml"), type);
    ASSERT_EQ(s.plant.rig.joints[0].valve.type, ValveType::Pressure);
    const RunOutcome r = simulate_scenario(s, false);
    ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
    for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(rmse(r, j), 0.03) << type << " joint " << j + 1;
  }
  // the map inverts the nominal torque: at θ = 0 the volts for τ give back τ through the setpoints
  const Scenario s = load_scenario(kScenarios / "rig-pressure-valve.yaml");
  const PamDrive d(make_controller(s.controller), s.controller.drive_config, s.plant.rig);
  const auto& v = s.plant.rig.joints[0].valve;
  const double range = pam::regulator_range(v, s.plant.rig.supply_pressure);
  for (const double tau : {-1.5, -0.3, 0.0, 0.7, 2.0}) {
    const double u = d.pressure_volts(0, 0.0, tau);
    const auto sp = pam::regulator_setpoints(v, range, u);
    const double patm = s.plant.rig.atmospheric_pressure;
    EXPECT_NEAR(d.model_torque(0, 0.0, sp.ag + patm, sp.an + patm), tau, 1e-9 + 1e-9 * std::abs(tau)) << tau;
  }
}
