// The rig's default integration against a ×200 reference (issue 19, part 5; issue 35): the rig
// scenarios run RK4 with one step per 1 ms period, retaken in up to 10 where its stages find the
// period stiff (simulation.max_substeps; 3 fixed substeps before issue 35); docs/pam-accuracy.md
// "Simulation speed" states how close that stays to 200 substeps, and these tests hold it to
// that bound (the same bounds since issue 19). The closed loop (encoder and D/A quantisation, adaptation) amplifies
// any difference in the plant's arithmetic, so the trajectories do not converge with h.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include "pamctl/analysis/metrics.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

const std::filesystem::path kScenarios = PAMCTL_SOURCE_DIR "/scenarios";

// The documented bound (docs/pam-accuracy.md "Simulation speed").
constexpr int kReferenceSubsteps = 200;
constexpr double kRmseTolerance = 0.01;      // per-joint RMSE, relative to the reference's
constexpr double kMaxErrorTolerance = 0.02;  // per-joint max|e|, relative to the reference's
constexpr double kAngleTolerance = 1e-2;     // max |q − q_ref| over the run [rad]
constexpr double kPressureTolerance = 1e4;   // max |P − P_ref| over the run [Pa]

SimulationResult run(const Scenario& s0, int substeps) {
  Scenario s = s0;
  if (substeps > 0) s.simulation.substeps = substeps;
  const auto plant = make_plant(s);
  const auto ref = make_reference(s);
  const auto ctrl = make_controller(s);
  return simulate(*plant, *ref, *ctrl, s.simulation);
}

double max_difference(const SignalLog& a, const SignalLog& b, const std::string& signal) {
  const std::size_t ca = a.index(signal), cb = b.index(signal);
  double m = 0.0;
  for (std::size_t k = 0; k < std::min(a.rows(), b.rows()); ++k) m = std::max(m, std::abs(a.at(k, ca) - b.at(k, cb)));
  return m;
}

void expect_within_bound(const std::string& file) {
  SCOPED_TRACE(file);
  const Scenario s = load_scenario(kScenarios / file);
  ASSERT_EQ(s.simulation.substeps, 1) << "the rig default the bound was measured for";
  ASSERT_EQ(s.simulation.max_substeps, 10) << "the rig default the bound was measured for";
  const SimulationResult fast = run(s, 0), ref = run(s, kReferenceSubsteps);
  ASSERT_FALSE(fast.aborted) << fast.abort_reason;
  ASSERT_FALSE(ref.aborted) << ref.abort_reason;
  ASSERT_EQ(fast.log.rows(), ref.log.rows());
  const Metrics mf = compute_metrics(fast.log, s.metrics, "u"), mr = compute_metrics(ref.log, s.metrics, "u");
  // The measured differences, one line per joint (docs/pam-accuracy.md "Simulation speed" quotes them).
  for (std::size_t j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const std::string J = std::to_string(j + 1);
    const double dq = max_difference(fast.log, ref.log, "q" + J);
    const double dp = std::max(max_difference(fast.log, ref.log, "plant.P_ag" + J),
                               max_difference(fast.log, ref.log, "plant.P_an" + J));
    std::printf("rig-accuracy %s joint %s: RMSE %+.2f %%, max|e| %+.2f %%, max|dq| %.1e rad, max|dP| %.1f kPa\n",
                file.c_str(), J.c_str(), 100.0 * (mf.joints[j].rmse / mr.joints[j].rmse - 1.0),
                100.0 * (mf.joints[j].max_abs_e / mr.joints[j].max_abs_e - 1.0), dq, dp / 1e3);
    EXPECT_NEAR(mf.joints[j].rmse, mr.joints[j].rmse, kRmseTolerance * mr.joints[j].rmse);
    EXPECT_NEAR(mf.joints[j].max_abs_e, mr.joints[j].max_abs_e, kMaxErrorTolerance * mr.joints[j].max_abs_e);
    EXPECT_LE(dq, kAngleTolerance);
    EXPECT_LE(dp, kPressureTolerance);
  }
}

}  // namespace

TEST(RigAccuracy, NominalFlowValveDefaultSubstepsWithinBoundOfX40Reference) {
  expect_within_bound("robustness/nominal.yaml");
}

TEST(RigAccuracy, PressureRegulatorsDefaultSubstepsWithinBoundOfX40Reference) {
  expect_within_bound("rig-pressure-valve.yaml");
}

TEST(RigAccuracy, ObserverDriveDefaultSubstepsWithinBoundOfX40Reference) {
  expect_within_bound("rig-paper-observer.yaml");
}

// The friction's tanh(v) is evaluated as sign(v) (1 − e)/(1 + e), e = exp(−2|v|) (src/model/pam/local.hpp): it
// stays within a few ulp of 1 of std::tanh (absolute), i.e. the friction torque within
// 4 ε (|τ_s| + |τ_c|) of the std::tanh formula over stiction, Stribeck and sliding velocities.
TEST(RigAccuracy, FrictionWithTwoExponentialsIsTheTanhFormula) {
  const FrictionParams f;
  const double eps = std::numeric_limits<double>::epsilon();
  const double bound = 4.0 * eps * (std::abs(f.stiction) + std::abs(f.coulomb));
  double worst = 0.0;
  int checked = 0;
  for (double mag = 1e-9; mag < 50.0; mag *= 1.01)
    for (const double dq : {mag, -mag}) {
      const double w = dq / f.stribeck_velocity;
      const double ref =
          (f.coulomb + (f.stiction - f.coulomb) * std::exp(-w * w)) * std::tanh(dq / f.smoothing_velocity) +
          f.viscous * dq;
      const double got = pam::joint_friction(f, dq);
      worst = std::max(worst, std::abs(got - ref));
      EXPECT_NEAR(got, ref, bound) << "dq = " << dq;
      ++checked;
    }
  EXPECT_GT(checked, 3000);
  EXPECT_EQ(pam::joint_friction(f, 0.0), 0.0);
  EXPECT_EQ(pam::joint_friction(f, 1.0), -pam::joint_friction(f, -1.0));  // odd
  RecordProperty("worst_abs_difference", std::to_string(worst));
}
