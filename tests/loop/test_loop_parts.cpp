// The loop's parts (issue 15 item 4), each on its own: the sensing chain (simulated sensors and
// the velocity estimate), the supervisor, the actuation chain and the log row; and that their
// per-sample calls allocate nothing (the loop's real-time rule).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/loop/actuation.hpp"
#include "pamctl/loop/log_row.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/supervisor.hpp"
#include "pamctl/loop/velocity.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Measurement joints(std::initializer_list<double> q, std::initializer_list<double> dq = {}) {
  Measurement m(q.size());
  Eigen::Index i = 0;
  for (double v : q) m.q[i++] = v;
  i = 0;
  for (double v : dq) m.dq[i++] = v;
  return m;
}

ReferenceSample reference(std::initializer_list<double> q) {
  ReferenceSample r(q.size());
  Eigen::Index i = 0;
  for (double v : q) r.q[i++] = v;
  return r;
}

Fault fault(FaultType type, std::size_t joint, double start, double end, double value = kNaN) {
  Fault f;
  f.type = type;
  f.joint = joint;
  f.start = start;
  f.end = end;
  f.value = value;
  return f;
}

}  // namespace

// ---- velocity estimate -------------------------------------------------------------------

TEST(LoopVelocity, TrueSourcePassesTheTachometerAndMissesWithTheAngle) {
  VelocityEstimator v(2, VelocitySource::True, 50.0, 1e-3);
  Eigen::VectorXd q(2), dq(2);
  q << 0.1, kNaN;
  dq << 1.5, 2.5;
  v.update(q, dq);
  EXPECT_EQ(dq[0], 1.5);
  EXPECT_TRUE(std::isnan(dq[1]));
}

TEST(LoopVelocity, DifferenceIsTheLowPassOfTheBackwardDifference) {
  const double Ts = 1e-3, fc = 20.0;
  VelocityEstimator v(1, VelocitySource::Difference, fc, Ts);
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * fc * Ts);
  EXPECT_EQ(v.alpha(), alpha);
  Eigen::VectorXd q(1), dq(1);
  q << 0.0;
  dq << 0.3;  // the first sample starts the filter at the velocity handed in
  v.update(q, dq);
  EXPECT_EQ(dq[0], 0.3);
  double est = 0.3, prev = 0.0;
  for (int k = 1; k < 50; ++k) {
    q[0] = 1e-3 * k * k;
    dq[0] = 99.0;  // ignored after the first sample
    v.update(q, dq);
    est += alpha * ((q[0] - prev) / Ts - est);
    prev = q[0];
    EXPECT_EQ(dq[0], est) << k;
  }
}

TEST(LoopVelocity, MissingReadingHoldsTheFilterAndDiffersAgainstTheLastGoodOne) {
  const double Ts = 1e-3;
  VelocityEstimator v(1, VelocitySource::Difference, 50.0, Ts);
  Eigen::VectorXd q(1), dq(1);
  q << 0.0;
  dq << 0.0;
  v.update(q, dq);
  q << kNaN;
  v.update(q, dq);
  EXPECT_TRUE(std::isnan(dq[0]));
  q << 2e-3;  // two periods after the last good reading of 0: difference 2e-3 / Ts
  v.update(q, dq);
  EXPECT_DOUBLE_EQ(dq[0], v.alpha() * 2.0);
  v.reset();  // the next update starts again
  dq << 0.7;
  v.update(q, dq);
  EXPECT_EQ(dq[0], 0.7);
}

// ---- simulated sensors -------------------------------------------------------------------

TEST(LoopSensing, DelayShiftsByWholeSamplesFromTheInitialState) {
  SensorConfig c;
  c.delay = 2;
  SimulatedSensors s(c, {}, 1, 0);
  Measurement out(1);
  for (int k = 0; k < 6; ++k) {
    s.read(k * 1e-3, joints({0.1 * k}, {1.0 * k}), {}, out);
    const int src = std::max(0, k - 2);
    EXPECT_DOUBLE_EQ(out.q[0], 0.1 * src) << k;
    EXPECT_DOUBLE_EQ(out.dq[0], 1.0 * src) << k;
  }
}

TEST(LoopSensing, EncoderRoundsToWholeCounts) {
  SensorConfig c;
  c.encoder_counts = 14400;
  SimulatedSensors s(c, {}, 1, 0);
  const double lsb = 2.0 * std::numbers::pi / 14400.0;
  EXPECT_EQ(c.resolution(), lsb);
  Measurement out(1);
  for (double q : {0.0, 0.3, -1.234567, 2.0 + 0.49 * lsb}) {
    s.read(0.0, joints({q}), {}, out);
    const double counts = out.q[0] / lsb;
    EXPECT_NEAR(counts, std::round(counts), 1e-9) << q;
    EXPECT_LE(std::abs(out.q[0] - q), 0.5 * lsb + 1e-15) << q;
  }
}

TEST(LoopSensing, NoiseIsSeededAndResetRestartsIt) {
  SensorConfig c;
  c.noise_std = 1e-3;
  c.noise_seed = 42;
  c.pressure_noise_std = 100.0;
  SimulatedSensors a(c, {}, 2, 4), b(c, {}, 2, 4);
  Measurement oa(2), ob(2);
  oa.p = ob.p = Eigen::VectorXd::Zero(4);
  const std::vector<double> p{3e5, 3e5, 3e5, 3e5};
  std::vector<double> first;
  for (int k = 0; k < 20; ++k) {
    a.read(0.0, joints({0.0, 0.0}), p, oa);
    b.read(0.0, joints({0.0, 0.0}), p, ob);
    EXPECT_EQ(oa.q, ob.q);
    EXPECT_EQ(oa.p, ob.p);
    EXPECT_NE(oa.q[0], 0.0);
    EXPECT_NE(oa.p[3], 3e5);
    first.push_back(oa.q[1]);
  }
  a.reset();
  for (int k = 0; k < 20; ++k) {
    a.read(0.0, joints({0.0, 0.0}), p, oa);
    EXPECT_EQ(oa.q[1], first[static_cast<std::size_t>(k)]) << k;
  }
}

TEST(LoopSensing, EncoderFaultsDropAndHold) {
  SensorConfig c;
  const std::vector<Fault> faults{fault(FaultType::EncoderDropout, 0, 0.002, 0.004),
                                  fault(FaultType::EncoderStuck, 1, 0.003, 1.0),
                                  fault(FaultType::EncoderStuck, 1, 0.005, 1.0, -0.25),
                                  fault(FaultType::ActuatorStuck, 0, 0.0, 1.0, 5.0)};  // not a sensor's
  SimulatedSensors s(c, faults, 2, 0);
  Measurement out(2);
  const double expect_q0[] = {0.0, 0.1, kNaN, kNaN, 0.4, 0.5, 0.6};
  const double expect_q1[] = {0.0, -0.1, -0.2, -0.2, -0.2, -0.25, -0.25};
  for (int k = 0; k < 7; ++k) {
    s.read(k * 1e-3, joints({0.1 * k, -0.1 * k}), {}, out);
    if (std::isnan(expect_q0[k]))
      EXPECT_TRUE(std::isnan(out.q[0])) << k;
    else
      EXPECT_DOUBLE_EQ(out.q[0], expect_q0[k]) << k;
    EXPECT_DOUBLE_EQ(out.q[1], expect_q1[k]) << k;
  }
}

TEST(LoopSensing, ChainIsTheSensorsThenTheVelocityEstimate) {
  SensorConfig c;
  c.delay = 1;
  c.velocity = VelocitySource::Difference;
  SensingChain chain(c, {}, 1, 0, 1e-3);
  SimulatedSensors sensors(c, {}, 1, 0);
  VelocityEstimator velocity(1, c.velocity, c.velocity_cutoff_hz, 1e-3);
  Measurement a(1), b(1);
  for (int k = 0; k < 30; ++k) {
    const Measurement truth = joints({std::sin(0.01 * k)}, {0.01 * std::cos(0.01 * k)});
    chain.measure(k * 1e-3, truth, {}, a);
    sensors.read(k * 1e-3, truth, {}, b);
    velocity.update(b.q, b.dq);
    EXPECT_EQ(a.q[0], b.q[0]);
    EXPECT_EQ(a.dq[0], b.dq[0]);
  }
}

// ---- supervisor --------------------------------------------------------------------------

namespace {
struct SupervisorRun {
  SupervisorConfig c;
  double Ts = 1e-3;
  Supervisor make(std::size_t n = 2) const { return Supervisor(c, Ts, std::vector<double>(n, 5.0)); }
};
const Eigen::VectorXd kNeutral2 = Eigen::VectorXd::Constant(2, 5.0);
}  // namespace

TEST(LoopSupervisor, MissingReadingEntersTheSafeStateAndSaysSo) {
  SupervisorRun run;
  Supervisor s = run.make();
  s.reset(joints({0.0, 0.0}), reference({0.0, 0.0}));
  s.check_measurement(0.0, joints({0.0, 0.0}), reference({0.0, 0.0}), kNeutral2);
  EXPECT_FALSE(s.safe());
  s.check_measurement(0.25, joints({0.0, kNaN}), reference({0.0, 0.0}), kNeutral2);
  EXPECT_TRUE(s.safe());
  EXPECT_TRUE(s.fault_now());
  EXPECT_EQ(s.safe_time(), 0.25);
  ASSERT_TRUE(s.first_fault());
  EXPECT_EQ(s.first_fault()->check, SupervisorCheck::NotFinite);
  EXPECT_EQ(s.describe(*s.first_fault()),
            "implausible measurement: joint 2 reading is not finite (sensor dropout) at t = 0.2500 s");
  EXPECT_TRUE(s.end_sample());  // frozen
}

TEST(LoopSupervisor, JumpBeyondTheVelocityLimitIsAFaultButNotOnTheFirstSample) {
  SupervisorRun run;
  run.c.max_velocity = 10.0;  // 0.01 rad per period, + 2 counts + 6σ
  const double lsb = 1e-3, sigma = 1e-4, limit = 10.0 * 1e-3 + 2.0 * lsb + 6.0 * sigma;
  Supervisor s(run.c, run.Ts, {5.0}, lsb, sigma);
  s.reset(joints({0.0}), reference({0.0}));
  s.check_measurement(0.0, joints({1.0}), reference({0.0}), Eigen::VectorXd::Constant(1, 5.0));
  EXPECT_FALSE(s.first_fault());  // the first sample has no previous reading to jump from
  s.check_measurement(1e-3, joints({1.0 + 0.99 * limit}), reference({0.0}), Eigen::VectorXd::Constant(1, 5.0));
  EXPECT_FALSE(s.first_fault());
  s.check_measurement(2e-3, joints({1.0 + 0.99 * limit + 1.01 * limit}), reference({0.0}),
                      Eigen::VectorXd::Constant(1, 5.0));
  ASSERT_TRUE(s.first_fault());
  EXPECT_EQ(s.first_fault()->check, SupervisorCheck::Jump);
  EXPECT_NEAR(s.first_fault()->value, 1.01 * limit, 1e-12);
  EXPECT_NE(s.describe(*s.first_fault()).find("jumped by 0.012726 rad in one period (limit 10.000000 rad/s)"),
            std::string::npos);
}

TEST(LoopSupervisor, StaleReadingWhileReferenceAndCommandMove) {
  SupervisorRun run;
  run.c.stale_time = 0.01;  // 10 samples
  Supervisor s = run.make(1);
  s.reset(joints({0.0}), reference({0.0}));
  Eigen::VectorXd u(1);
  std::size_t k = 0;
  for (; k < 100 && !s.safe(); ++k) {
    const double t = static_cast<double>(k) * run.Ts;
    u << 5.0 + 0.1 * static_cast<double>(k);  // the command keeps changing …
    s.check_measurement(t, joints({0.0}), reference({0.02 * static_cast<double>(k)}), u);  // … the reading does not
    s.check_saturation(t, std::vector<std::uint8_t>{0});
    s.end_sample();
  }
  // Unchanged for 10 samples, and the reference has moved by more than 0.1 and the command by 0.5.
  EXPECT_TRUE(s.safe());
  ASSERT_TRUE(s.first_fault());
  EXPECT_EQ(s.first_fault()->check, SupervisorCheck::Stale);
  EXPECT_EQ(k, 10u);  // stale_samples = ceil(0.01 / 1e-3) = 10
}

TEST(LoopSupervisor, TrackingWatchdogNeedsAnUnbrokenRun) {
  SupervisorRun run;
  run.c.tracking_limit = 0.5;
  run.c.tracking_time = 0.005;  // 5 samples
  run.c.max_velocity = 1e6;     // the readings below jump
  Supervisor s = run.make(1);
  s.reset(joints({0.0}), reference({0.0}));
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 5.0);
  for (int k = 0; k < 4; ++k) s.check_measurement(k * 1e-3, joints({0.6 + 1e-3 * k}), reference({0.0}), u);
  s.check_measurement(4e-3, joints({0.1}), reference({0.0}), u);  // the run breaks
  for (int k = 5; k < 9; ++k) s.check_measurement(k * 1e-3, joints({0.6 + 1e-3 * k}), reference({0.0}), u);
  EXPECT_FALSE(s.first_fault());
  s.check_measurement(9e-3, joints({0.61}), reference({0.0}), u);
  ASSERT_TRUE(s.first_fault());
  EXPECT_EQ(s.describe(*s.first_fault()),
            "tracking watchdog: joint 1 |e| > 0.500000 rad for 0.005000 s at t = 0.0090 s");
}

TEST(LoopSupervisor, PersistentSaturationEntersTheSafeStateInThatSample) {
  SupervisorRun run;
  run.c.saturation_time = 0.003;  // 3 samples
  Supervisor s = run.make(3);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 5.0);
  s.reset(joints({0.0, 0.0, 0.0}), reference({0.0, 0.0, 0.0}));
  const std::vector<std::uint8_t> flags{0, 1, 1};
  for (int k = 0; k < 2; ++k) {
    s.check_measurement(k * 1e-3, joints({0.0, 0.0, 0.0}), reference({0.0, 0.0, 0.0}), u);
    EXPECT_FALSE(s.check_saturation(k * 1e-3, flags));
    EXPECT_TRUE(s.saturated());
    EXPECT_TRUE(s.end_sample());  // freeze_on_saturation
  }
  s.check_measurement(2e-3, joints({0.0, 0.0, 0.0}), reference({0.0, 0.0, 0.0}), u);
  EXPECT_TRUE(s.check_saturation(2e-3, flags));  // joint 2 reaches 3 samples first
  EXPECT_TRUE(s.safe());
  EXPECT_EQ(s.first_fault()->joint, 1u);
  EXPECT_EQ(s.describe(*s.first_fault()),
            "persistent saturation: joint 2 command saturated for 0.003000 s at t = 0.0020 s");
  s.end_sample();
  EXPECT_EQ(s.saturated_samples(), 3u);
  EXPECT_EQ(s.frozen_samples(), 3u);
  // Once safe, nothing is checked or counted.
  s.check_measurement(3e-3, joints({kNaN, 0.0, 0.0}), reference({0.0, 0.0, 0.0}), u);
  EXPECT_FALSE(s.check_saturation(3e-3, flags));
  EXPECT_FALSE(s.saturated());
  EXPECT_EQ(s.first_fault()->check, SupervisorCheck::Saturation);
}

TEST(LoopSupervisor, ReportOnlyKeepsTheFirstFaultAndNeverStops) {
  SupervisorRun run;
  run.c.safe_state = false;
  Supervisor s = run.make();
  s.reset(joints({0.0, 0.0}), reference({0.0, 0.0}));
  for (int k = 0; k < 5; ++k) {
    s.check_measurement(k * 1e-3, joints({kNaN, kNaN}), reference({0.0, 0.0}), kNeutral2);
    EXPECT_TRUE(s.fault_now());
    EXPECT_FALSE(s.safe());
    EXPECT_TRUE(s.end_sample());
  }
  EXPECT_EQ(s.first_fault()->joint, 0u);
  EXPECT_EQ(s.first_fault()->t, 0.0);
}

TEST(LoopSupervisor, DisabledChecksNothingButStillFreezesOnSaturation) {
  SupervisorRun run;
  run.c.enabled = false;
  run.c.saturation_time = 1e-3;
  Supervisor s = run.make();
  s.reset(joints({0.0, 0.0}), reference({0.0, 0.0}));
  for (int k = 0; k < 5; ++k) {
    s.check_measurement(k * 1e-3, joints({kNaN, 0.0}), reference({0.0, 0.0}), kNeutral2);
    s.check_saturation(k * 1e-3, std::vector<std::uint8_t>{1, 0});
    EXPECT_TRUE(s.end_sample());
  }
  EXPECT_FALSE(s.first_fault());
  EXPECT_FALSE(s.safe());
  EXPECT_EQ(s.saturated_samples(), 5u);
}

// ---- actuation ---------------------------------------------------------------------------

TEST(LoopActuation, ClampsToTheRangeAndFlagsSaturation) {
  ActuationChain a({0.0, 0.0}, {10.0, 10.0}, {5.0, 5.0}, ActuatorConfig{});
  Eigen::VectorXd u(2), out(2);
  u << 12.0, 3.0;
  a.apply(0.0, u, out);
  EXPECT_EQ(out[0], 10.0);
  EXPECT_EQ(out[1], 3.0);
  EXPECT_EQ(a.saturated()[0], 1);
  EXPECT_EQ(a.saturated()[1], 0);
  a.apply_safe(0.0, out);
  EXPECT_EQ(out, Eigen::VectorXd::Constant(2, 5.0));
  EXPECT_EQ(a.saturated()[0], 0);
}

TEST(LoopActuation, TorqueLimitNarrowsAnInfiniteRangeAroundNeutral) {
  ActuatorConfig c;
  c.torque_limit = 20.0;
  ActuationChain a({-1e300}, {1e300}, {0.0}, c);
  EXPECT_EQ(a.input_min(0), -20.0);
  EXPECT_EQ(a.input_max(0), 20.0);
  Eigen::VectorXd u(1), out(1);
  u << -35.0;
  a.apply(0.0, u, out);
  EXPECT_EQ(out[0], -20.0);
  EXPECT_EQ(a.saturated()[0], 1);
}

TEST(LoopActuation, DacRoundsTo2PowBitsMinusOneSteps) {
  ActuatorConfig c;
  c.dac_bits = 12;
  ActuationChain a({0.0}, {10.0}, {5.0}, c);
  const double step = 10.0 / 4095.0;
  Eigen::VectorXd u(1), out(1);
  for (double v : {0.0, 1.2345, 5.0, 9.9999, 10.0}) {
    u << v;
    a.apply(0.0, u, out);
    EXPECT_NEAR(out[0] / step, std::round(out[0] / step), 1e-9) << v;
    EXPECT_LE(std::abs(out[0] - v), 0.5 * step + 1e-12) << v;
  }
  c.torque_limit = 0.0;
  EXPECT_THROW(ActuationChain({-1e300}, {1e300}, {0.0}, c), std::invalid_argument);  // D/A over ±∞
}

TEST(LoopActuation, CommandLimitAndStuckFaultsApplyInTheirWindows) {
  const std::vector<Fault> faults{fault(FaultType::CommandLimit, 0, 1.0, 2.0, 0.5),
                                  fault(FaultType::ActuatorStuck, 1, 1.5, 2.0, 7.0),
                                  fault(FaultType::EncoderDropout, 1, 0.0, 9.0)};  // not an actuator's
  ActuationChain a({0.0, 0.0}, {10.0, 10.0}, {5.0, 5.0}, ActuatorConfig{}, faults);
  Eigen::VectorXd u(2), out(2);
  u << 8.0, 2.0;
  a.apply(0.5, u, out);
  EXPECT_EQ(out, u);
  a.apply(1.2, u, out);
  EXPECT_EQ(out[0], 5.5);  // limited to neutral ± 0.5: saturated
  EXPECT_EQ(a.saturated()[0], 1);
  EXPECT_EQ(out[1], 2.0);
  a.apply(1.6, u, out);
  EXPECT_EQ(out[1], 7.0);  // held, whatever the command
  a.apply_safe(1.6, out);
  EXPECT_EQ(out[0], 5.0);
  EXPECT_EQ(out[1], 7.0);  // a stuck spool stays stuck in the safe state
  a.apply(2.0, u, out);
  EXPECT_EQ(out, u);
}

TEST(LoopActuation, ForPlantTakesThePlantsRangeAndNeutral) {
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n", "<test>");
  const auto plant = make_plant(s);
  const ActuationChain a = ActuationChain::for_plant(*plant, ActuatorConfig{});
  ASSERT_EQ(a.size(), plant->input_size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.input_min(i), plant->input_min(i));
    EXPECT_EQ(a.input_max(i), plant->input_max(i));
    EXPECT_EQ(a.neutral()[i], plant->neutral_input(i));
  }
}

// ---- log row -----------------------------------------------------------------------------

TEST(LoopLogRow, RowFollowsTheHeaderAndMeasurementsMayBeMissing) {
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n", "<test>");
  const auto plant = make_plant(s);
  const auto ctrl = make_controller(s);
  const LogColumns cols{true, true, true};
  const auto names = log_signal_names(*plant, *ctrl, cols);
  LogRow row(*plant, *ctrl, cols);
  ASSERT_EQ(row.values().size(), names.size());
  Measurement truth = joints({0.1, 0.2}, {0.3, 0.4}), meas = joints({kNaN, 0.25}, {0.0, 0.0});
  ReferenceSample r = reference({0.5, 0.6});
  Eigen::VectorXd s_(2), u_act(2), u(2);
  s_ << 7.0, 8.0;
  u_act << 5.5, 4.5;
  u << 11.0, 4.5;
  row.fill(1.5, truth, r, s_, u_act, meas, u, true, false);
  std::fill(row.plant_internals(), row.plant_internals() + plant->internal_names().size(), 0.0);
  std::fill(row.controller_internals(), row.controller_internals() + ctrl->internal_names().size(), 0.0);
  const auto at = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return row.values()[static_cast<std::size_t>(it - names.begin())];
  };
  EXPECT_EQ(at("t"), 1.5);
  EXPECT_EQ(at("q2"), 0.2);
  EXPECT_EQ(at("e1"), 0.1 - 0.5);
  EXPECT_EQ(at("s2"), 8.0);
  EXPECT_EQ(at("u1"), 5.5);
  EXPECT_EQ(at("meas.q2"), 0.25);
  EXPECT_EQ(at("cmd.u1"), 11.0);
  EXPECT_EQ(at("loop.frozen"), 1.0);
  EXPECT_EQ(at("loop.safe"), 0.0);
  EXPECT_TRUE(row.finite());  // meas.q1 is NaN: a missing reading is data
  ASSERT_GT(plant->internal_names().size(), 0u);
  row.plant_internals()[0] = kNaN;
  EXPECT_FALSE(row.finite());
  row.fill(1.5, truth, r, s_, u_act, meas, u, true, true);
  EXPECT_EQ(at("cmd.u1"), 5.5);  // in the safe state the command is what was delivered
}

TEST(LoopLogRow, SimulatorHeaderIsTheRowsHeader) {
  Scenario s = parse_scenario("plant: {type: pam-rig}\nsensors: {delay: 1}\n", "<test>");
  const auto plant = make_plant(s);
  const auto ctrl = make_controller(s);
  EXPECT_EQ(signal_names(*plant, *ctrl, s.simulation), log_signal_names(*plant, *ctrl, LogColumns{true, true, true}));
}

// ---- real-time rule ----------------------------------------------------------------------

TEST(LoopRealTime, PerSampleCallsOfThePartsAllocateNothing) {
  // The rig with every sensor and actuator stage on and faults that fire inside the window, so
  // the fault paths (missing reading, stuck spool, command limit, safe state) are counted too.
  const Scenario s = parse_scenario(
      "plant: {type: pam-rig}\n"
      "sensors: {noise_std: 1.0e-4, delay: 3, velocity: difference, pressure: true, pressure_noise_std: 500}\n"
      "actuator: {dac_bits: 12}\n"
      "faults:\n"
      "  - {type: command-limit, joint: 1, start: 0.1, value: 0.2}\n"
      "  - {type: valve-stuck, joint: 2, start: 0.2, value: 6}\n"
      "  - {type: encoder-dropout, joint: 2, start: 0.4}\n",
      "<test>");
  const SimulationConfig& cfg = s.simulation;
  const auto plant = make_plant(s);
  const std::size_t n = plant->dof(), np = plant->pressure_count();
  auto ctrl = make_controller(s);
  ActuationChain actuation = ActuationChain::for_plant(*plant, cfg.actuator, cfg.faults);
  SensingChain sensing(cfg.sensors, cfg.faults, n, np, cfg.period);
  Supervisor supervisor(cfg.supervisor, cfg.period, actuation.neutral(), cfg.sensors.resolution(),
                        cfg.sensors.noise_std);
  LogRow row(*plant, *ctrl, LogColumns{true, true, true});
  VelocityEstimator velocity(n, VelocitySource::Difference, 50.0, cfg.period);  // a hardware loop's
  std::vector<double> x(plant->state_size()), p(np);
  plant->initial_state(x);
  Measurement truth(n), meas(n), encoder(n);
  meas.p = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(np));
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), 7.0), u_act(u);
  plant->joints(x, truth);
  plant->sense_pressures(x, p.data());
  sensing.measure(0.0, truth, p, meas);
  supervisor.reset(meas, r);
  std::size_t allocations = 0;
  bool saw_safe = false;
  {
    pamctl::testing::AllocationCounter count;
    for (int k = 1; k < 1000; ++k) {
      const double t = k * cfg.period;
      truth.q[0] = 0.001 * k;
      sensing.measure(t, truth, p, meas);
      encoder.q = truth.q;
      velocity.update(encoder.q, encoder.dq);
      supervisor.check_measurement(t, meas, r, u_act);
      if (supervisor.safe())
        actuation.apply_safe(t, u_act);
      else
        actuation.apply(t, u, u_act);
      if (supervisor.check_saturation(t, actuation.saturated())) actuation.apply_safe(t, u_act);
      row.fill(t, truth, r, ctrl->surface(), u_act, meas, u, supervisor.end_sample(), supervisor.safe());
      saw_safe = saw_safe || (supervisor.safe() && row.finite());
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(saw_safe);  // the fault paths ran
  EXPECT_TRUE(supervisor.first_fault());
}
