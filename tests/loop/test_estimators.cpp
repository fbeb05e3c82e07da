// Velocity estimators (issue 16, item 1): the backward difference with a low-pass, Levant's robust
// exact differentiator and the Kalman filter on (q, q̇), each on known signals read through the
// rig's sensing (tests/support/velocity_signals.hpp): a ramp, the rig's sinusoids (0.6 rad at 0.1
// and 0.13 Hz, issue 16's table) and a fast one (0.25 rad at 1 Hz, |q̈| ≤ 9.9 rad/s², the step
// reference's range), exact, quantised to 14400 counts/rev, and with seeded Gaussian angle noise
// σ = 5e-4 rad before the encoder. The bounds are the measured values (Ts = 1 ms, defaults:
// f_c = 20 Hz, L = 10 rad/s², q_a = 1 rad²/s³; docs/rig-loop.md, "Velocity estimators") with a
// margin. Then missing readings, no allocation in update(), and the scenario keys.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "alloc_counter.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/loop/velocity.hpp"
#include "pamctl/sim/simulator.hpp"
#include "support/input_files.hpp"
#include "support/velocity_signals.hpp"

using namespace pamctl;
using pamctl::testing::measure_velocity;
using pamctl::testing::ramp_signal;
using pamctl::testing::rig_sensors;
using pamctl::testing::sine_signal;
using pamctl::testing::VelocityError;

namespace {

constexpr double kTs = 1e-3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kSigma = 5e-4;  // issue 16: ≈ 1.1 counts
const VelocitySource kEstimators[] = {VelocitySource::Difference, VelocitySource::Levant, VelocitySource::Kalman};

std::string name(VelocitySource s) { return velocity_source_name(s); }

// 0 = exact angle, 1 = quantised to 14400 counts, 2 = σ = 5e-4 rad noise, then quantised.
SensorConfig sensing(VelocitySource s, int mode) {
  return rig_sensors(s, mode == 2 ? kSigma : 0.0, mode == 0 ? 0 : 14400);
}

// The rig sinusoid of joint 1 (0.6 rad at 0.1 Hz): 10 s to settle, then 5 periods.
VelocityError rig_sine(VelocitySource s, int mode) {
  return measure_velocity(sensing(s, mode), sine_signal(0.6, 0.1), kTs, 60.0, 10.0);
}
// Joint 2 (0.13 Hz): 10 s, then 6 periods.
VelocityError rig_sine2(VelocitySource s, int mode) {
  return measure_velocity(sensing(s, mode), sine_signal(0.6, 0.13), kTs, 10.0 + 6.0 / 0.13, 10.0);
}
// 0.25 rad at 1 Hz: 10 s, then 10 periods.
VelocityError fast_sine(VelocitySource s, int mode) {
  return measure_velocity(sensing(s, mode), sine_signal(0.25, 1.0), kTs, 20.0, 10.0);
}

std::string error_of(const std::string& yaml) {
  const std::string msg = pamctl::test::scenario_error(yaml);
  return msg.empty() ? "<accepted>" : msg;
}

}  // namespace

TEST(VelocityEstimators, NamesAreTheScenarioKeywords) {
  EXPECT_EQ(name(VelocitySource::True), "true");
  EXPECT_EQ(name(VelocitySource::Difference), "difference");
  EXPECT_EQ(name(VelocitySource::Levant), "levant");
  EXPECT_EQ(name(VelocitySource::Kalman), "kalman");
}

TEST(VelocityEstimators, RampGivesTheExactSlopeAfterSettling) {
  // 0.5 rad/s, the estimators started at rest (0 rad/s), measured over [1, 2) s.
  for (const auto s : kEstimators) {
    const VelocityError e = measure_velocity(sensing(s, 0), ramp_signal(0.5), kTs, 2.0, 1.0, -0.5);
    if (s == VelocitySource::Levant) {
      // finite-time convergence, then the sign term's chatter: λ0 L Ts = 0.011 rad/s a sample
      EXPECT_LT(e.max_abs, 0.025) << name(s);  // measured 0.017
    } else {
      EXPECT_LT(e.max_abs, 1e-9) << name(s);  // measured 1.5e-14 (difference), 3.6e-13 (kalman)
    }
  }
}

TEST(VelocityEstimators, RampReadThroughTheEncoder) {
  // One count is 0.436 mrad: at 0.5 rad/s a count every 0.87 ms, so every estimate sees the
  // staircase. Measured RMS / max over [1, 5) s: difference 0.0157 / 0.029, levant 0.018 / 0.038,
  // kalman 0.030 / 0.050 rad/s.
  const double rms_bound[] = {0.021, 0.024, 0.039}, max_bound[] = {0.04, 0.05, 0.065};
  for (int i = 0; i < 3; ++i) {
    const auto s = kEstimators[i];
    const VelocityError e = measure_velocity(sensing(s, 1), ramp_signal(0.5), kTs, 5.0, 1.0, -0.5);
    EXPECT_LT(e.rms, rms_bound[i]) << name(s);
    EXPECT_LT(e.max_abs, max_bound[i]) << name(s);
  }
}

TEST(VelocityEstimators, DifferenceLagIsTheLowPassTimeConstantPlusHalfASample) {
  // The fundamental of the difference velocity lags by τ = (1 − α)/α Ts + Ts/2 (the low-pass's
  // delay plus the backward difference's half sample): 7.97 ms at 20 Hz, unit gain.
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * 20.0 * kTs);
  const double tau = (1.0 - alpha) / alpha * kTs + 0.5 * kTs;
  for (int mode = 0; mode < 3; ++mode) {
    const VelocityError e = rig_sine(VelocitySource::Difference, mode);
    EXPECT_NEAR(e.lag_s, tau, 1e-4) << mode;
    EXPECT_NEAR(e.gain, 1.0, 1e-3) << mode;
  }
  const VelocityError f = fast_sine(VelocitySource::Difference, 0);
  EXPECT_NEAR(f.lag_s, tau, 1e-4);
  EXPECT_NEAR(f.gain, 1.0, 2e-3);  // measured 0.9988 (the low-pass's roll-off at 1 Hz)
}

TEST(VelocityEstimators, ExactSinusoidAmplitudeAndLag) {
  // Exact angles. Levant's lag is under a sample (its error is the sign term's chatter, RMS
  // 0.009 rad/s); the Kalman filter with R = 0 is a near-exact differentiator (lag 0.29 ms).
  for (const auto& e : {rig_sine(VelocitySource::Levant, 0), fast_sine(VelocitySource::Levant, 0)}) {
    EXPECT_LT(std::abs(e.lag_s), 1e-3);
    EXPECT_NEAR(e.gain, 1.0, 1e-3);
    EXPECT_LT(e.rms, 0.012);  // measured 0.0086 / 0.0087
  }
  for (const auto& e : {rig_sine(VelocitySource::Kalman, 0), fast_sine(VelocitySource::Kalman, 0)}) {
    EXPECT_LT(std::abs(e.lag_s), 0.5e-3);
    EXPECT_NEAR(e.gain, 1.0, 1e-4);
    EXPECT_LT(e.rms, 0.003);  // measured 4e-5 / 0.0020
  }
}

TEST(VelocityEstimators, LevantNeedsLToBoundTheAcceleration) {
  // The fast sinusoid's |q̈| reaches 9.9 rad/s²: with L = 4 the differentiator loses it (its z1
  // can change by at most λ0 L per second), with the default L = 10 it follows.
  SensorConfig c = sensing(VelocitySource::Levant, 0);
  c.velocity_lipschitz = 4.0;
  const VelocityError slow = measure_velocity(c, sine_signal(0.25, 1.0), kTs, 20.0, 10.0);
  EXPECT_GT(slow.rms, 1.0);  // measured 1.34 rad/s (gain 0.57)
  EXPECT_LT(slow.gain, 0.7);
  EXPECT_LT(fast_sine(VelocitySource::Levant, 0).rms, 0.012);
}

TEST(VelocityEstimators, QuantisedSinusoidErrorAndLag) {
  // Measured (RMS [rad/s], lag [ms]) on 0.6 rad at 0.1 Hz and 0.25 rad at 1 Hz:
  //   difference 0.0156, 7.97 | 0.0575, 7.96;  levant 0.0153, 8.36 | 0.0380, 5.12;
  //   kalman 0.0256, 2.38 | 0.0290, 2.38.
  // Quantisation error is not white on a slow signal, so the Kalman filter's R = lsb²/12 makes it
  // noisier than the difference there; it has a third of the lag.
  const double rms_rig[] = {0.020, 0.020, 0.033}, rms_fast[] = {0.07, 0.05, 0.038};
  const double lag_rig[][2] = {{7.8, 8.1}, {7.0, 10.0}, {2.0, 2.8}},
               lag_fast[][2] = {{7.8, 8.1}, {4.0, 6.5}, {2.0, 2.8}};
  for (int i = 0; i < 3; ++i) {
    const auto s = kEstimators[i];
    const VelocityError r = rig_sine(s, 1), f = fast_sine(s, 1);
    EXPECT_LT(r.rms, rms_rig[i]) << name(s);
    EXPECT_LT(f.rms, rms_fast[i]) << name(s);
    EXPECT_GT(r.lag_s * 1e3, lag_rig[i][0]) << name(s);
    EXPECT_LT(r.lag_s * 1e3, lag_rig[i][1]) << name(s);
    EXPECT_GT(f.lag_s * 1e3, lag_fast[i][0]) << name(s);
    EXPECT_LT(f.lag_s * 1e3, lag_fast[i][1]) << name(s);
    EXPECT_NEAR(r.gain, 1.0, 0.025) << name(s);  // levant: 1.016
    EXPECT_NEAR(f.gain, 1.0, 0.005) << name(s);
  }
}

TEST(VelocityEstimators, NoisySinusoidErrorAndLag) {
  // σ = 5e-4 rad, then the encoder. Measured (RMS [rad/s], lag [ms]):
  //   0.6 rad at 0.1 Hz:  difference 0.0627, 7.97;  levant 0.0218, 9.57;  kalman 0.0377, 5.24
  //   0.6 rad at 0.13 Hz: difference 0.0626, 7.99;  levant 0.0223, 9.43;  kalman 0.0376, 5.26
  //   0.25 rad at 1 Hz:   difference 0.0831, 7.95;  levant 0.0777, 10.7;  kalman 0.0523, 5.23
  const double rms_rig[] = {0.075, 0.028, 0.046}, rms_fast[] = {0.10, 0.095, 0.065};
  const double lag_rig[][2] = {{7.6, 8.4}, {8.0, 11.5}, {4.5, 6.0}},
               lag_fast[][2] = {{7.6, 8.4}, {9.0, 12.5}, {4.5, 6.0}};
  for (int i = 0; i < 3; ++i) {
    const auto s = kEstimators[i];
    const VelocityError r = rig_sine(s, 2), r2 = rig_sine2(s, 2), f = fast_sine(s, 2);
    EXPECT_LT(r.rms, rms_rig[i]) << name(s);
    EXPECT_LT(r2.rms, rms_rig[i]) << name(s);
    EXPECT_LT(f.rms, rms_fast[i]) << name(s);
    EXPECT_GT(r.lag_s * 1e3, lag_rig[i][0]) << name(s);
    EXPECT_LT(r.lag_s * 1e3, lag_rig[i][1]) << name(s);
    EXPECT_GT(f.lag_s * 1e3, lag_fast[i][0]) << name(s);
    EXPECT_LT(f.lag_s * 1e3, lag_fast[i][1]) << name(s);
  }
}

TEST(VelocityEstimators, LevantAndKalmanBeatTheTwentyHertzDifferenceOnTheNoisyRigSinusoid) {
  // Measured ratios to the difference's RMS: levant 0.35 / 0.36, kalman 0.60 / 0.60 (0.1 / 0.13 Hz);
  // on the fast sinusoid kalman 0.63, levant 0.94 (L = 10 is close to its |q̈| = 9.9 rad/s²).
  const double d1 = rig_sine(VelocitySource::Difference, 2).rms, d2 = rig_sine2(VelocitySource::Difference, 2).rms;
  EXPECT_LT(rig_sine(VelocitySource::Levant, 2).rms, 0.5 * d1);
  EXPECT_LT(rig_sine2(VelocitySource::Levant, 2).rms, 0.5 * d2);
  EXPECT_LT(rig_sine(VelocitySource::Kalman, 2).rms, 0.75 * d1);
  EXPECT_LT(rig_sine2(VelocitySource::Kalman, 2).rms, 0.75 * d2);
  const double df = fast_sine(VelocitySource::Difference, 2).rms;
  EXPECT_LT(fast_sine(VelocitySource::Kalman, 2).rms, 0.8 * df);
  EXPECT_LT(fast_sine(VelocitySource::Levant, 2).rms, df);
}

TEST(VelocityEstimators, MissingReadingsGiveNaNAndHoldTheVelocity) {
  for (const auto s : {VelocitySource::Levant, VelocitySource::Kalman}) {
    VelocityEstimator v(1, s, 20.0, kTs);
    Eigen::VectorXd q(1), dq(1);
    q << kNaN;  // no reading yet: no start
    dq << 0.5;
    v.update(q, dq);
    EXPECT_TRUE(std::isnan(dq[0])) << name(s);
    int k = 0;
    for (; k < 2000; ++k) {  // the first finite reading starts the filter at the velocity handed in
      q[0] = 0.5 * kTs * k;
      dq[0] = 0.5;
      v.update(q, dq);
      if (k == 0) {
        EXPECT_EQ(dq[0], 0.5) << name(s);
      }
    }
    const double before = dq[0];
    for (int gap = 0; gap < 20; ++gap, ++k) {
      q[0] = kNaN;
      v.update(q, dq);
      EXPECT_TRUE(std::isnan(dq[0])) << name(s);
    }
    q[0] = 0.5 * kTs * k;  // the angle estimate moved on at the held velocity: no jump
    v.update(q, dq);
    EXPECT_NEAR(dq[0], before, s == VelocitySource::Levant ? 0.025 : 1e-6) << name(s);
    EXPECT_NEAR(dq[0], 0.5, s == VelocitySource::Levant ? 0.025 : 1e-6) << name(s);
  }
}

TEST(VelocityEstimators, ResetStartsAgainAtTheVelocityHandedIn) {
  for (const auto s : kEstimators) {
    VelocityEstimator v(2, s, 20.0, kTs);
    Eigen::VectorXd q(2), dq(2);
    for (int k = 0; k < 100; ++k) {
      q << 0.01 * k, -0.02 * k;
      v.update(q, dq);
    }
    v.reset();
    dq << 0.25, -0.75;
    v.update(q, dq);
    EXPECT_EQ(dq[0], 0.25) << name(s);
    EXPECT_EQ(dq[1], -0.75) << name(s);
  }
}

TEST(VelocityEstimators, UpdateDoesNotAllocate) {
  const VelocityOptions opt{10.0, 1.0, 1e-7};
  for (const auto s :
       {VelocitySource::True, VelocitySource::Difference, VelocitySource::Levant, VelocitySource::Kalman}) {
    VelocityEstimator v(3, s, 20.0, kTs, opt);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(3), dq = Eigen::VectorXd::Zero(3);
    std::size_t allocations = 0;
    for (int k = 0; k < 1000; ++k) {
      q << std::sin(1e-3 * k), k % 7 == 0 ? kNaN : 0.1 * k * kTs, -0.3;
      pamctl::testing::AllocationCounter c;
      v.update(q, dq);
      allocations += c.count();
    }
    EXPECT_EQ(allocations, 0u) << name(s);
  }
}

TEST(VelocityEstimators, ConstructorRefusesSettingsOutOfRange) {
  EXPECT_THROW(VelocityEstimator(1, VelocitySource::Levant, 20.0, kTs, {0.0, 1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(VelocityEstimator(1, VelocitySource::Levant, 20.0, kTs, {kNaN, 1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(VelocityEstimator(1, VelocitySource::Kalman, 20.0, kTs, {10.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(VelocityEstimator(1, VelocitySource::Kalman, 20.0, kTs, {10.0, 1.0, -1.0}), std::invalid_argument);
  EXPECT_NO_THROW(VelocityEstimator(1, VelocitySource::Difference, 20.0, kTs, {0.0, 0.0, -1.0}));  // unused
}

TEST(VelocityEstimators, SensorConfigGivesTheKalmanFilterTheEncoderAndNoiseVariance) {
  SensorConfig c = rig_sensors(VelocitySource::Kalman, kSigma);
  const double lsb = 2.0 * std::numbers::pi / 14400.0;
  EXPECT_DOUBLE_EQ(c.velocity_options().measurement_variance, lsb * lsb / 12.0 + kSigma * kSigma);
  EXPECT_EQ(c.velocity_options().lipschitz, 10.0);
  EXPECT_EQ(c.velocity_options().process_noise, 1.0);
}

TEST(VelocityEstimators, ScenarioKeysAppearOnlyWithTheirEstimator) {
  const Scenario rig = parse_scenario("plant: {type: pam-rig}\n", "rig.yaml");
  EXPECT_EQ(rig.simulation.sensors.velocity, VelocitySource::Difference);
  EXPECT_EQ(rig.effective_yaml.find("velocity_lipschitz"), std::string::npos) << rig.effective_yaml;
  EXPECT_EQ(rig.effective_yaml.find("velocity_process_noise"), std::string::npos) << rig.effective_yaml;

  const Scenario lev = parse_scenario("plant: {type: pam-rig}\nsensors: {velocity: levant}\n", "lev.yaml");
  EXPECT_EQ(lev.simulation.sensors.velocity, VelocitySource::Levant);
  EXPECT_EQ(lev.simulation.sensors.velocity_lipschitz, 10.0);
  EXPECT_NE(lev.effective_yaml.find("velocity_lipschitz: 10"), std::string::npos) << lev.effective_yaml;
  EXPECT_EQ(lev.effective_yaml.find("velocity_process_noise"), std::string::npos) << lev.effective_yaml;

  const Scenario kal =
      parse_scenario("plant: {type: pam-rig}\nsensors: {velocity: kalman, velocity_process_noise: 0.5}\n", "kal.yaml");
  EXPECT_EQ(kal.simulation.sensors.velocity, VelocitySource::Kalman);
  EXPECT_EQ(kal.simulation.sensors.velocity_process_noise, 0.5);
  EXPECT_NE(kal.effective_yaml.find("velocity_process_noise: 0.5"), std::string::npos) << kal.effective_yaml;
  EXPECT_EQ(kal.effective_yaml.find("velocity_lipschitz"), std::string::npos) << kal.effective_yaml;
  // the effective config reads back as the same run
  const Scenario again = parse_scenario(kal.effective_yaml, "config.yaml");
  EXPECT_EQ(again.simulation.sensors.velocity, VelocitySource::Kalman);
  EXPECT_EQ(again.simulation.sensors.velocity_process_noise, 0.5);
}

TEST(VelocityEstimators, BadScenarioValuesAreNamed) {
  const std::string unknown = error_of("sensors: {velocity: kalmann}\n");
  EXPECT_NE(unknown.find("key 'sensors.velocity': expected one of true, difference, levant, kalman (got 'kalmann')"),
            std::string::npos)
      << unknown;
  const std::string zero = error_of("sensors: {velocity: levant, velocity_lipschitz: 0}\n");
  EXPECT_NE(zero.find("key 'sensors.velocity_lipschitz': expected a number in (0, 1e+06] (got 0)"), std::string::npos)
      << zero;
  const std::string neg = error_of("sensors: {velocity: kalman, velocity_process_noise: -1}\n");
  EXPECT_NE(neg.find("key 'sensors.velocity_process_noise': expected a number in (0, 1e+12]"), std::string::npos)
      << neg;
  const std::string wrong = error_of("sensors: {velocity_lipschitz: 5}\n");  // velocity is true
  EXPECT_NE(wrong.find("key 'sensors.velocity_lipschitz': applies only with velocity: levant (velocity is true)"),
            std::string::npos)
      << wrong;
  const std::string wrong2 =
      error_of("plant: {type: pam-rig}\nsensors: {velocity: levant, velocity_process_noise: 1}\n");
  EXPECT_NE(wrong2.find("applies only with velocity: kalman (velocity is levant)"), std::string::npos) << wrong2;
}

TEST(VelocityEstimators, RigRunsWithEachEstimator) {
  for (const char* v : {"levant", "kalman"}) {
    const Scenario s = parse_scenario("plant: {type: pam-rig}\nsensors: {velocity: " + std::string(v) +
                                          ", noise_std: 5.0e-4}\nsimulation: {duration: 3}\nmetrics: {from: 1}\n",
                                      "est.yaml");
    const auto plant = make_plant(s);
    const auto ref = make_reference(s);
    auto ctrl = make_controller(s);
    const SimulationResult r = simulate(*plant, *ref, *ctrl, s.simulation);
    EXPECT_FALSE(r.aborted) << v << ": " << r.abort_reason;
  }
}
