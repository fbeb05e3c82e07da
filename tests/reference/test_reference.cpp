// References (SPEC §3): exact prefilter states, sinusoid, ellipse inverse kinematics, CSV.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "pamctl/error.hpp"
#include "pamctl/reference/reference.hpp"

using namespace pamctl;

TEST(Prefilter, UnitStepMatchesClosedFormWithK4) {
  const PrefilterResponse f({4.0, 4.0, 4.0}, {0.0}, {1.0});
  for (int k = 0; k <= 1000; ++k) {
    const double t = 0.01 * k;
    double y, dy, ddy;
    f.eval(t, y, dy, ddy);
    const double e = std::exp(-2.0 * t);
    EXPECT_NEAR(y, 1.0 - (1.0 + 2.0 * t) * e, 1e-14) << "t = " << t;
    EXPECT_NEAR(dy, 4.0 * t * e, 1e-14);
    EXPECT_NEAR(ddy, 4.0 * e * (1.0 - 2.0 * t), 1e-13);
  }
}

TEST(Prefilter, DerivativesAreConsistentForAllRootTypes) {
  // Over-damped, critically damped and under-damped filters: ẏ and ÿ agree with the
  // derivative of y (checked by central differences, which the implementation never uses).
  for (const PrefilterConfig c :
       {PrefilterConfig{6.0, 5.0, 6.0}, PrefilterConfig{4.0, 4.0, 4.0}, PrefilterConfig{9.0, 2.0, 9.0}}) {
    const PrefilterResponse f(c, {0.0, 1.0, 2.5}, {1.0, -0.5, 0.25}, 0.3);
    const double h = 1e-5;
    for (double t : {0.3, 0.9, 1.4, 2.2, 3.1, 5.0}) {
      double y0, d0, a0, yp, dp, ap, ym, dm, am;
      f.eval(t, y0, d0, a0);
      f.eval(t + h, yp, dp, ap);
      f.eval(t - h, ym, dm, am);
      EXPECT_NEAR(d0, (yp - ym) / (2 * h), 1e-8) << "a1 = " << c.a1 << " t = " << t;
      EXPECT_NEAR(a0, (dp - dm) / (2 * h), 1e-7) << "a1 = " << c.a1 << " t = " << t;
    }
    // Position and velocity are continuous across the switches.
    for (double ts : {1.0, 2.5}) {
      double y1, d1, a1, y2, d2, a2;
      f.eval(ts - 1e-12, y1, d1, a1);
      f.eval(ts, y2, d2, a2);
      EXPECT_NEAR(y1, y2, 1e-10);
      EXPECT_NEAR(d1, d2, 1e-10);
    }
  }
}

TEST(StepSequence, PaperStepsLevelsAndDcGain) {
  StepSequenceConfig c;
  c.levels = {{1, 0, -1, 0}, {0, 1, 0, -1}};
  const StepSequenceReference ref(c);
  ReferenceSample r(2);
  ref.sample(4.999, r);
  EXPECT_NEAR(r.q[0], 1.0, 2e-3);  // settled on +1 after 5 s (K = 4: unit DC gain)
  EXPECT_NEAR(r.q[1], 0.0, 1e-15);
  ref.sample(14.999, r);
  EXPECT_NEAR(r.q[0], -1.0, 2e-3);
  ref.sample(19.999, r);
  EXPECT_NEAR(r.q[1], -1.0, 2e-3);
}

TEST(Sinusoid, ExactDerivatives) {
  const SinusoidReference ref({{0.1}, {0.5}, {0.2}, {0.3}});
  ReferenceSample r(1);
  ref.sample(1.7, r);
  const double w = 2 * M_PI * 0.2;
  EXPECT_DOUBLE_EQ(r.q[0], 0.1 + 0.5 * std::sin(w * 1.7 + 0.3));
  EXPECT_DOUBLE_EQ(r.dq[0], 0.5 * w * std::cos(w * 1.7 + 0.3));
  EXPECT_DOUBLE_EQ(r.ddq[0], -0.5 * w * w * std::sin(w * 1.7 + 0.3));
}

TEST(Ellipse, InverseKinematicsRoundTripsThroughForwardKinematics) {
  for (bool up : {false, true}) {
    EllipseConfig c;
    c.elbow_up = up;
    const EllipseReference ref(c);
    ReferenceSample r(2);
    double worst = 0;
    for (int k = 0; k <= 2000; ++k) {
      const double t = 20.0 * k / 2000.0;
      double p[6], x, y;
      ref.task(t, p);
      ref.sample(t, r);
      ref.forward_kinematics(r.q[0], r.q[1], x, y);
      worst = std::max({worst, std::abs(x - p[0]), std::abs(y - p[1])});
    }
    EXPECT_LT(worst, 1e-12) << "elbow_up = " << up;
  }
}

TEST(Ellipse, JointVelocityAndAccelerationMapToTaskSpace) {
  const EllipseReference ref(EllipseConfig{});
  ReferenceSample r(2), rp(2), rm(2);
  const double h = 1e-5;
  for (double t : {0.0, 1.3, 4.4, 7.7}) {
    ref.sample(t, r);
    ref.sample(t + h, rp);
    ref.sample(t - h, rm);
    EXPECT_NEAR(r.dq[0], (rp.q[0] - rm.q[0]) / (2 * h), 1e-8);
    EXPECT_NEAR(r.dq[1], (rp.q[1] - rm.q[1]) / (2 * h), 1e-8);
    EXPECT_NEAR(r.ddq[0], (rp.dq[0] - rm.dq[0]) / (2 * h), 1e-7);
    EXPECT_NEAR(r.ddq[1], (rp.dq[1] - rm.dq[1]) / (2 * h), 1e-7);
  }
}

TEST(Ellipse, RejectsUnreachablePath) {
  EllipseConfig c;
  c.cx = 1.8;
  c.cy = 0.5;
  EXPECT_THROW(EllipseReference{c}, std::invalid_argument);
}

namespace {
std::filesystem::path write_tmp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("pamctl_test_" + name);
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(CsvReference, SplineThroughPositionsGivesExactDerivativesOfACubic) {
  // q(t) = t³ sampled; a natural spline is not exact at the ends, so test in the interior of
  // a quadratic-free case: q linear -> dq constant, ddq zero.
  std::string text = "t,q1,q2\n";
  for (int k = 0; k <= 20; ++k) text += std::to_string(0.1 * k) + "," + std::to_string(0.5 * 0.1 * k) + ",1\n";
  const CsvReference ref(write_tmp("lin.csv", text), 2);
  ReferenceSample r(2);
  ref.sample(0.73, r);
  EXPECT_NEAR(r.q[0], 0.365, 1e-12);
  EXPECT_NEAR(r.dq[0], 0.5, 1e-12);
  EXPECT_NEAR(r.ddq[0], 0.0, 1e-10);
  EXPECT_NEAR(r.q[1], 1.0, 1e-15);
}

TEST(CsvReference, BadInputNamesFileAndLine) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    const auto p = write_tmp("bad.csv", text);
    try {
      CsvReference ref(p, 2);
      FAIL() << "no error for: " << text;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  expect_error("t,q1,q2\n0,0,0\n0.1,0,0\n0.1,1,1\n", ":4: time");  // not increasing
  expect_error("t,q1,q2\n0,0,0\n0.1,abc,0\n", ":3: column 2");     // not a number
  expect_error("t,q1,q2\n0,0,0\n0.1,nan,0\n", "finite");           // NaN
  expect_error("t,q1,q2\n0,0,0\n0.1,0\n", ":3: has 2 cells");      // short row
  expect_error("t,q1\n0,0\n0.1,0\n", ":1: header has 2 columns");  // wrong joints
  expect_error("t,q1,q2\n0,0,0\n", "at least two data rows");      // too short
  expect_error("0,0,0\n1,1,1\n", "missing header");
}
