// Hybrid fuzzy-CMAC + SMC comparator (a reconstruction of Shi & Shen, SPEC §6): memory size,
// continuity of the FCMAC output, the signs and sizes of both learning laws, the ṡ estimator,
// closed-loop tracking on the paper's steps, the real-time path and config validation.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "alloc_counter.hpp"
#include "pamctl/analysis/metrics.hpp"
#include "pamctl/control/fcmac_smc.hpp"
#include "pamctl/sim/simulator.hpp"
#include "support/closed_loop.hpp"

using namespace pamctl;

namespace {

StepSequenceConfig paper_levels() {
  StepSequenceConfig c;
  c.hold = 5.0;
  c.levels = {{1, 0, -1, 0}, {0, 1, 0, -1}};
  return c;
}

std::unique_ptr<RigidArmPlant> paper_plant() {
  return std::make_unique<RigidArmPlant>(std::make_unique<TwoLinkArm>(TwoLinkParams{1.0, 2.0}),
                                         Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d::Zero());
}

SimulationResult run_paper_steps(const FcmacSmcConfig& c, double duration) {
  const auto plant = paper_plant();
  const StepSequenceReference ref(paper_levels());
  FcmacSmc ctrl(c);
  SimulationConfig sim;
  sim.duration = duration;
  return simulate(*plant, ref, ctrl, sim);
}

FcmacSmcConfig config_for(bool learning, FcmacLaw law = FcmacLaw::FeedbackError) {
  FcmacSmcConfig c;
  c.learning = learning;
  c.law = law;
  return c;
}

Metrics window(const SignalLog& log, double from, double to) {
  MetricsConfig m;
  m.t_from = from;
  m.t_to = to;
  return compute_metrics(log, m);
}

double internal(const FcmacSmc& c, const std::string& name) {
  std::vector<double> v(c.internal_names().size());
  c.internals(v.data());
  for (std::size_t i = 0; i < v.size(); ++i)
    if (c.internal_names()[i] == name) return v[i];
  ADD_FAILURE() << "no internal signal " << name;
  return 0.0;
}

// Lipschitz bound of the normalised output in the l1 norm of the input (for x in [-1, 1]^2):
//   ∂u = Σ_k (w_k − u) ∂b_k / B,  |w_k − u| ≤ 2 w_max,
//   Σ_k |∂b_k| / B ≤ max over layers and inputs of Σ_a |μ'_a| / Σ_a μ_a,
// and inside the support |μ'(z)| = 2|z| e^{-z²} / v ≤ (2R/v) e^{-z²}, while Σ_a μ_a =
// Σ_a e^{-z_a²} − (active fields)·e^{-R²} with Σ_a e^{-z_a²} ≥ e^{-(Δ/v)²} (nearest centre < Δ).
double lipschitz_bound(const FcmacSmc& c) {
  const auto& cfg = c.config();
  const double R = cfg.support_widths, v = c.field_width(), D = c.spacing();
  const double nearest = std::exp(-(D / v) * (D / v));
  const double lowered = cfg.n_fields * std::exp(-R * R);
  return 2.0 * cfg.w_max * (2.0 * R / v) * nearest / (nearest - lowered);
}

Eigen::MatrixXd random_weights(const FcmacSmc& c, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-c.config().w_max, c.config().w_max);
  Eigen::MatrixXd w(c.weights().rows(), c.weights().cols());
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = d(gen);
  return w;
}

}  // namespace

TEST(FcmacMemory, CellCountEqualsTheConfiguration) {
  const FcmacSmc def(FcmacSmcConfig{});
  EXPECT_EQ(def.cells_per_joint(), 4u * 7u * 7u);  // n_l · n_e^n, n = 2 inputs
  EXPECT_EQ(def.rule_count(), 196u);               // per joint (the Controller contract)
  EXPECT_EQ(def.rules_total(), 2u * 196u);         // n_l · n_e² · m
  EXPECT_EQ(def.weights().rows(), 196);
  EXPECT_EQ(def.weights().cols(), 2);

  FcmacSmcConfig c;
  c.n_layers = 5;
  c.n_fields = 9;
  c.lambda = Eigen::Vector3d(1, 2, 3);
  for (auto* v : {&c.G_s, &c.G_ds, &c.K_s, &c.phi, &c.A}) *v = Eigen::Vector3d::Constant(0.5);
  const FcmacSmc big(c);
  EXPECT_EQ(big.cells_per_joint(), 5u * 81u);
  EXPECT_EQ(big.rule_count(), 405u);
  EXPECT_EQ(big.rules_total(), 3u * 405u);
  EXPECT_EQ(big.dof(), 3u);
  EXPECT_DOUBLE_EQ(big.spacing(), 0.25);
  EXPECT_DOUBLE_EQ(big.field_width(), 0.25);  // width 0 = the grid spacing
  EXPECT_EQ(big.name(), "fcmac-smc");
  EXPECT_NE(def.adapts().find("feedback-error"), std::string_view::npos);
  EXPECT_NE(FcmacSmc(config_for(true, FcmacLaw::Lyapunov)).adapts().find("Lyapunov"), std::string_view::npos);
  EXPECT_EQ(FcmacSmc(config_for(false)).adapts().find("FCMAC"), std::string_view::npos);
}

TEST(FcmacMemory, InternalNamesAndDecomposition) {
  FcmacSmc c(FcmacSmcConfig{});
  const std::vector<std::string> expect{"u_fcmac1", "u_fcmac2", "u_smc1", "u_smc2", "ds1",   "ds2",
                                        "sn1",      "sn2",      "dsn1",   "dsn2",   "wabs1", "wabs2"};
  EXPECT_EQ(c.internal_names(), expect);
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.03, -0.01;  // s = λ e = (0.06, −0.02): inside the boundary layer
  c.reset(m, r);
  c.set_weights(random_weights(c, 7));  // reset restored w0; put the random memory back
  Eigen::VectorXd u(2);
  ASSERT_EQ(c.update(0.0, 1e-3, m, r, u), ControlStatus::Ok);
  for (int j = 1; j <= 2; ++j) {
    const std::string J = std::to_string(j);
    EXPECT_NEAR(u[j - 1], internal(c, "u_fcmac" + J) + internal(c, "u_smc" + J), 1e-12);
    EXPECT_NEAR(internal(c, "u_fcmac" + J), c.evaluate(j - 1, internal(c, "sn" + J), internal(c, "dsn" + J)), 1e-12);
    EXPECT_LE(internal(c, "wabs" + J), c.config().w_max);
  }
  EXPECT_NEAR(internal(c, "u_smc1"), -45.0 * 0.06 / 0.1, 1e-12);  // −K_s sat(s/Φ)
  EXPECT_NEAR(internal(c, "u_smc2"), -21.0 * -0.02 / 0.1, 1e-12);
  EXPECT_NEAR(internal(c, "sn1"), 0.06, 1e-15);  // G_s = 1
  EXPECT_EQ(internal(c, "ds1"), 0.0);            // first update: ṡ = 0
}

TEST(FcmacOutput, ConstantMemoryGivesThatConstant) {
  // Normalised output: a memory holding one value everywhere returns exactly that value.
  FcmacSmc c(FcmacSmcConfig{});
  c.set_weights(Eigen::MatrixXd::Constant(c.weights().rows(), 2, -3.25));
  for (double x : {-1.0, -0.77, 0.0, 0.31, 1.0})
    for (double y : {-1.0, -0.2, 0.5, 1.0}) EXPECT_NEAR(c.evaluate(0, x, y), -3.25, 1e-12);
  EXPECT_EQ(c.evaluate(1, 5.0, -7.0), c.evaluate(1, 1.0, -1.0));  // inputs saturate to [−1, 1]
}

TEST(FcmacOutput, ContinuousAlongALineThroughTheInputSpace) {
  FcmacSmc c(FcmacSmcConfig{});
  c.set_weights(random_weights(c, 42));
  const double L = lipschitz_bound(c);
  ASSERT_GT(L, 0.0);
  // A fine line across [−1, 1]² (through both edges and the corner region).
  const double x0 = -1.0, y0 = -0.83, x1 = 1.0, y1 = 0.91;
  const int N = 200000;
  const double step_l1 = (std::abs(x1 - x0) + std::abs(y1 - y0)) / N;
  double prev = c.evaluate(0, x0, y0), worst = 0, lo = prev, hi = prev;
  for (int k = 1; k <= N; ++k) {
    const double t = static_cast<double>(k) / N;
    const double u = c.evaluate(0, x0 + t * (x1 - x0), y0 + t * (y1 - y0));
    worst = std::max(worst, std::abs(u - prev));
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    prev = u;
  }
  EXPECT_LE(worst, L * step_l1) << "L = " << L;
  EXPECT_GT(hi - lo, 1.0);  // the random memory really varies along the line
  EXPECT_LE(hi, c.config().w_max);
  EXPECT_GE(lo, -c.config().w_max);  // convex combination of the weights

  // Targeted: straddle every point where the evaluation changes discretely — the support edges
  // c_i ± R v (the compact-support cut) and the midpoints c_i + h/2 where the recurrence
  // restarts — by ±1e-9. A hard cut of the Gaussian would jump by ~e^{-9} w_max / B ≈ 1e-4 here.
  const double h = c.spacing() / c.config().n_layers, Rv = c.config().support_widths * c.field_width();
  const double delta = 1e-9;
  double worst_edge = 0;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> other(-1.0, 1.0);
  for (int i = 0; i < c.config().n_layers * c.config().n_fields; ++i) {
    const double ci = -1.0 + i * h;
    for (double edge : {ci - Rv, ci + Rv, ci + 0.5 * h}) {
      if (edge - delta < -1.0 || edge + delta > 1.0) continue;
      const double y = other(gen);
      worst_edge = std::max(worst_edge, std::abs(c.evaluate(0, edge + delta, y) - c.evaluate(0, edge - delta, y)));
      worst_edge = std::max(worst_edge, std::abs(c.evaluate(1, y, edge + delta) - c.evaluate(1, y, edge - delta)));
    }
  }
  EXPECT_LE(worst_edge, L * 2 * delta + 1e-12) << "L = " << L;
}

TEST(FcmacOutput, CompactSupportIsCloseToTheFullGaussian) {
  // R = 3 versus R = 30 (every field, plain Gaussian to double precision). Each membership differs
  // by at most e^{-R²} (lowering inside the support, dropped tail outside), so with Σ_a μ_a ≥
  // e^{-1} per input |Δu| ≤ 2 w_max · 2 n_e e^{-9} · e (the bound asserted).
  FcmacSmcConfig wide;
  wide.support_widths = 30.0;
  FcmacSmc a(FcmacSmcConfig{}), b(wide);
  const Eigen::MatrixXd w = random_weights(a, 11);
  a.set_weights(w);
  b.set_weights(w);
  const double bound = 2.0 * a.config().w_max * 2.0 * a.config().n_fields * std::exp(-9.0) * std::exp(1.0);
  double worst = 0;
  for (double x = -1.0; x <= 1.0; x += 0.01)
    for (double y = -1.0; y <= 1.0; y += 0.05)
      worst = std::max(worst, std::abs(a.evaluate(0, x, y) - b.evaluate(0, x, y)));
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);  // the windowed evaluation really is a (tiny) approximation
}

TEST(FcmacLearning, ZeroErrorWithZeroWeightsGivesZeroTorqueAndNoLearning) {
  for (const FcmacLaw law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    FcmacSmcConfig cfg;
    cfg.law = law;
    cfg.A = Eigen::Vector2d(1.0, 1.0);
    FcmacSmc c(cfg);
    const SinusoidReference ref({{0.1, -0.2}, {0.5, 0.3}, {0.2, 0.3}, {0.0, 0.5}});
    Measurement m(2);
    ReferenceSample r(2);
    ref.sample(0.0, r);
    m.q = r.q;
    m.dq = r.dq;
    c.reset(m, r);
    Eigen::VectorXd u = Eigen::VectorXd::Constant(2, 9.0);
    for (int k = 0; k < 3000; ++k) {
      const double t = 1e-3 * k;
      ref.sample(t, r);
      m.q = r.q;  // the plant follows exactly: e = ė = s = 0
      m.dq = r.dq;
      ASSERT_EQ(c.update(t, 1e-3, m, r, u), ControlStatus::Ok);
      ASSERT_EQ(u.cwiseAbs().maxCoeff(), 0.0) << "t = " << t;
    }
    EXPECT_EQ(c.weights().cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(c.clamp_events(), 0u);
  }
}

TEST(FcmacLearning, OneStepOfEachLawHasTheDerivedSizeAndSign) {
  // Constant measurement with s = (+0.2, −0.1): the sample at t = 0 is learnt at t = dt. Σ_k b̄_k
  // = 1, so the weights' total change is the law's scalar factor exactly, and the output at the
  // same input moves against s (the learned output reduces s: s > 0 → FCMAC output decreases).
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.1, -0.05;  // e = q, ė = 0 → s = λ e
  const double dt = 2e-3;
  for (const FcmacLaw law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    FcmacSmcConfig cfg;
    cfg.law = law;
    FcmacSmc c(cfg);
    c.reset(m, r);
    Eigen::VectorXd u(2);
    ASSERT_EQ(c.update(0.0, dt, m, r, u), ControlStatus::Ok);
    EXPECT_EQ(c.weights().cwiseAbs().maxCoeff(), 0.0);  // nothing learnt at the first update
    const Eigen::Vector2d u_smc(internal(c, "u_smc1"), internal(c, "u_smc2"));
    EXPECT_NEAR(u_smc[0], -45.0, 1e-12);  // s/Φ = 2 saturates
    EXPECT_NEAR(u_smc[1], 21.0, 1e-12);
    ASSERT_EQ(c.update(dt, dt, m, r, u), ControlStatus::Ok);
    const Eigen::Vector2d s(0.2, -0.1);
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double expect = law == FcmacLaw::FeedbackError ? cfg.eta / cfg.n_layers * u_smc[j]
                                                           : -dt * cfg.gamma * s[j];  // σ w = 0 at w = 0
      EXPECT_NEAR(c.weights().col(j).sum(), expect, 1e-9 * std::abs(expect)) << "joint " << j;
    }
    EXPECT_LT(internal(c, "u_fcmac1"), 0.0);
    EXPECT_GT(internal(c, "u_fcmac2"), 0.0);
    // Every cell's change has the sign of −s_j (x = (0.2, 0) for joint 1, (−0.1, 0) for joint 2).
    EXPECT_LE(c.weights().col(0).maxCoeff(), 0.0);
    EXPECT_GE(c.weights().col(1).minCoeff(), 0.0);
  }
}

TEST(FcmacLearning, SigmaModificationLeaksOnlyWhenOn) {
  // Learn at s ≠ 0, then hold s = 0: the σ-modification shrinks every weight by (1 − dt Γ σ)
  // per sample; without it the memory stays.
  for (const bool leak : {true, false}) {
    FcmacSmcConfig cfg;
    cfg.law = FcmacLaw::Lyapunov;
    cfg.sigma_modification = leak;
    cfg.sigma = 1e-4;
    FcmacSmc c(cfg);
    Measurement m(2);
    ReferenceSample r(2);
    m.q << 0.05, 0.02;
    c.reset(m, r);
    Eigen::VectorXd u(2);
    const double dt = 1e-3;
    for (int k = 0; k < 50; ++k) ASSERT_EQ(c.update(dt * k, dt, m, r, u), ControlStatus::Ok);
    m.q.setZero();                                                 // s = 0 from now on
    ASSERT_EQ(c.update(dt * 50, dt, m, r, u), ControlStatus::Ok);  // learns the last s ≠ 0 sample
    const Eigen::MatrixXd w0 = c.weights();
    ASSERT_GT(w0.cwiseAbs().maxCoeff(), 0.0);
    const int K = 100;
    for (int k = 51; k <= 50 + K; ++k) ASSERT_EQ(c.update(dt * k, dt, m, r, u), ControlStatus::Ok);
    const double factor = leak ? std::pow(1.0 - dt * cfg.gamma * cfg.sigma, K) : 1.0;
    EXPECT_LT((c.weights() - factor * w0).cwiseAbs().maxCoeff(), 1e-12 * w0.cwiseAbs().maxCoeff()) << leak;
  }
}

TEST(FcmacLearning, WeightsAreClampedToWMax) {
  FcmacSmcConfig cfg;
  cfg.law = FcmacLaw::Lyapunov;
  cfg.gamma = 1e7;
  cfg.sigma_modification = false;
  cfg.w_max = 5.0;
  FcmacSmc c(cfg);
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.2, -0.3;
  c.reset(m, r);
  Eigen::VectorXd u(2);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(c.update(1e-3 * k, 1e-3, m, r, u), ControlStatus::Ok);
  EXPECT_GT(c.clamp_events(), 0u);
  EXPECT_DOUBLE_EQ(c.weights().col(0).minCoeff(), -5.0);  // s1 > 0 drives weights down
  EXPECT_DOUBLE_EQ(c.weights().col(1).maxCoeff(), 5.0);
  EXPECT_LE(c.weights().cwiseAbs().maxCoeff(), 5.0);
  EXPECT_GE(internal(c, "u_fcmac1"), -5.0 - 1e-12);
}

TEST(FcmacLearning, ResetRestoresTheInitialWeights) {
  FcmacSmcConfig cfg;
  cfg.w0 = 0.75;
  FcmacSmc c(cfg);
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.2, 0.1;
  c.reset(m, r);
  Eigen::VectorXd u(2);
  for (int k = 0; k < 200; ++k) ASSERT_EQ(c.update(1e-3 * k, 1e-3, m, r, u), ControlStatus::Ok);
  ASSERT_GT((c.weights().array() - 0.75).abs().maxCoeff(), 0.1);
  c.reset(m, r);
  EXPECT_EQ((c.weights().array() - 0.75).abs().maxCoeff(), 0.0);
  EXPECT_EQ(c.clamp_events(), 0u);
  ASSERT_EQ(c.update(5.0, 1e-3, m, r, u), ControlStatus::Ok);  // first update after reset: ṡ = 0, no learning
  EXPECT_EQ(internal(c, "ds1"), 0.0);
  EXPECT_EQ((c.weights().array() - 0.75).abs().maxCoeff(), 0.0);
  EXPECT_NEAR(internal(c, "u_fcmac1"), 0.75, 1e-12);
}

TEST(FcmacEstimator, SurfaceRateIsALowPassedBackwardDifferenceAtTheMeasuredDt) {
  // s = λ e with e = a t (q = a t, q̇ = 0, reference 0) → the backward difference is λ a exactly;
  // the filter gives ṡ_k = ṡ_{k−1} + α(dt_k) (λ a − ṡ_{k−1}), α = 1 − exp(−2π f_c dt).
  FcmacSmcConfig cfg;
  cfg.learning = false;
  FcmacSmc c(cfg);
  Measurement m(2);
  ReferenceSample r(2);
  const double a = 0.3, lam = 2.0, fc = cfg.ds_cutoff_hz;
  // Non-uniform periods: the filter uses the dt it is given (a loop passes its fixed period).
  const std::vector<double> times{0.0, 1e-3, 3e-3, 3.5e-3, 6e-3};
  c.reset(m, r);
  Eigen::VectorXd u(2);
  double ds = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k], dt = k > 0 ? t - times[k - 1] : 1e-3;
    m.q << a * t, -a * t;
    ASSERT_EQ(c.update(t, dt, m, r, u), ControlStatus::Ok);
    if (k > 0) ds += (1.0 - std::exp(-2.0 * std::numbers::pi * fc * dt)) * (lam * a - ds);
    EXPECT_NEAR(internal(c, "ds1"), ds, 1e-9) << "k = " << k;
    EXPECT_NEAR(internal(c, "ds2"), -ds, 1e-9) << "k = " << k;
  }
  // Settles on the true rate (time constant 1/(2π·20) ≈ 8 ms).
  for (int k = 7; k < 300; ++k) {
    const double t = 1e-3 * k;
    m.q << a * t, -a * t;
    ASSERT_EQ(c.update(t, 1e-3, m, r, u), ControlStatus::Ok);
  }
  EXPECT_NEAR(internal(c, "ds1"), lam * a, 1e-9);
  EXPECT_NEAR(internal(c, "dsn1"), 0.1 * lam * a, 1e-10);  // G_ds = 0.1
  // dt = 0 (no period) changes nothing in the estimator.
  const double before = internal(c, "ds1");
  ASSERT_EQ(c.update(0.299, 0.0, m, r, u), ControlStatus::Ok);
  EXPECT_EQ(internal(c, "ds1"), before);
}

TEST(FcmacClosedLoop, BothLawsReduceSOverAShortRun) {
  // Paper plant and steps, 10 s (two holds): RMS s after the initial transient (the project's
  // metrics window starts at 2 s) with learning on is below the run with the memory held at 0.
  // Measured RMS s on [2, 10] s (joint 1 / 2): off 0.00552 / 0.00478, feedback-error 0.00391 /
  // 0.00345 (ratio 0.71 / 0.72), Lyapunov 0.00479 / 0.00357 (0.87 / 0.75).
  const double T = 10.0;
  const auto off = run_paper_steps(config_for(false), T);
  ASSERT_FALSE(off.aborted) << off.abort_reason;
  const auto m_off = window(off.log, 2.0, T);
  for (const FcmacLaw law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    const auto on = run_paper_steps(config_for(true, law), T);
    ASSERT_FALSE(on.aborted) << on.abort_reason;
    const auto m_on = window(on.log, 2.0, T);
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_LT(m_on.joints[j].rms_s, 0.95 * m_off.joints[j].rms_s)
          << (law == FcmacLaw::Lyapunov ? "Lyapunov" : "feedback-error") << " joint " << j + 1 << ": on "
          << m_on.joints[j].rms_s << " off " << m_off.joints[j].rms_s;
      EXPECT_LT(m_on.joints[j].rmse, m_off.joints[j].rmse);
    }
  }
}

TEST(FcmacClosedLoop, TracksThePaperStepsWithinTheMeasuredBounds) {
  // Measured (20 s, Ts = 1 ms, RK4×4, window [2, 20] s):
  //   learning off (pure SMC part):  max|e| 0.0115 / 0.0120 rad, RMSE 0.0030 / 0.0029 rad
  //   feedback-error (default):      max|e| 0.0108 / 0.0115 rad, RMSE 0.0017 / 0.0017 rad
  //   Lyapunov:                      max|e| 0.0123 / 0.0108 rad, RMSE 0.0023 / 0.0018 rad
  // (max|e| on [2, 20] s is the tail of the initial transient at t = 2 s; after 5 s it is
  // 0.0068 / 0.0064 rad for feedback-error learning). Asserted with ~25 % margin.
  const double T = 20.0;
  const auto off = run_paper_steps(config_for(false), T);
  ASSERT_FALSE(off.aborted) << off.abort_reason;
  const auto m_off = window(off.log, 2.0, T);
  struct Case {
    FcmacLaw law;
    double max_e, rmse;
  };
  for (const Case k : {Case{FcmacLaw::FeedbackError, 0.0145, 0.0022}, Case{FcmacLaw::Lyapunov, 0.0155, 0.003}}) {
    const auto on = run_paper_steps(config_for(true, k.law), T);
    ASSERT_FALSE(on.aborted) << on.abort_reason;
    const auto m = window(on.log, 2.0, T);
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_LT(m.joints[j].max_abs_e, k.max_e) << "joint " << j + 1;
      EXPECT_LT(m.joints[j].rmse, k.rmse) << "joint " << j + 1;
      EXPECT_LT(m.joints[j].rmse, 0.85 * m_off.joints[j].rmse) << "joint " << j + 1;  // below the pure-SMC part
    }
    // The commands stay within K_s + w_max.
    for (std::size_t row = 0; row < on.log.rows(); ++row) {
      EXPECT_LE(std::abs(on.log.at(row, on.log.index("tau1"))), 45.0 + 20.0 + 1e-9);
      EXPECT_LE(std::abs(on.log.at(row, on.log.index("tau2"))), 21.0 + 20.0 + 1e-9);
    }
    if (k.law == FcmacLaw::FeedbackError) {
      const auto late = window(on.log, 5.0, T);
      for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(late.joints[j].max_abs_e, 0.009) << "joint " << j + 1;
    }
  }
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_LT(m_off.joints[j].max_abs_e, 0.015);  // the SMC part alone already keeps the error small
  }
}

TEST(FcmacRealTime, UpdateAllocatesNothingAfterWarmUp) {
  // The shared closed loop (support/closed_loop.hpp), on the controller directly.
  for (const FcmacLaw law : {FcmacLaw::FeedbackError, FcmacLaw::Lyapunov}) {
    const auto plant = paper_plant();
    const StepSequenceReference ref(paper_levels());
    FcmacSmc ctrl(config_for(true, law));
    const auto n = pamctl::testing::closed_loop(*plant, ref, ctrl, 3000, 1e-3);
    EXPECT_EQ(n.not_ok, 0u);
    EXPECT_EQ(n.allocations, 0u);
    EXPECT_GT(ctrl.weights().cwiseAbs().maxCoeff(), 0.0);  // it did learn meanwhile
  }
}

TEST(FcmacRealTime, NonFiniteInputIsReportedAndChangesNothing) {
  FcmacSmc c(FcmacSmcConfig{});
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.1, 0.2;
  c.reset(m, r);
  Eigen::VectorXd u(2);
  ASSERT_EQ(c.update(0.0, 1e-3, m, r, u), ControlStatus::Ok);
  ASSERT_EQ(c.update(1e-3, 1e-3, m, r, u), ControlStatus::Ok);
  const Eigen::VectorXd u_ok = u;
  const Eigen::MatrixXd w = c.weights();
  Measurement bad = m;
  bad.dq[1] = std::nan("");
  EXPECT_EQ(c.update(2e-3, 1e-3, bad, r, u), ControlStatus::NonFinite);
  ReferenceSample rbad = r;
  rbad.q[0] = INFINITY;
  EXPECT_EQ(c.update(2e-3, 1e-3, m, rbad, u), ControlStatus::NonFinite);
  EXPECT_EQ(c.update(std::nan(""), 1e-3, m, r, u), ControlStatus::NonFinite);
  EXPECT_EQ(u, u_ok);
  EXPECT_EQ(c.weights(), w);
}

TEST(FcmacConfig, BadConfigsThrow) {
  const std::vector<std::pair<std::string, std::function<void(FcmacSmcConfig&)>>> bad{
      {"size", [](FcmacSmcConfig& c) { c.K_s = Eigen::Vector3d(1, 1, 1); }},
      {"empty", [](FcmacSmcConfig& c) { c.lambda = Eigen::VectorXd(); }},
      {"lambda", [](FcmacSmcConfig& c) { c.lambda[0] = 0.0; }},
      {"G_s", [](FcmacSmcConfig& c) { c.G_s[1] = -1.0; }},
      {"G_ds", [](FcmacSmcConfig& c) { c.G_ds[0] = -0.1; }},
      {"K_s", [](FcmacSmcConfig& c) { c.K_s[0] = -1.0; }},
      {"phi", [](FcmacSmcConfig& c) { c.phi[1] = 0.0; }},
      {"A", [](FcmacSmcConfig& c) { c.A[0] = -0.5; }},
      {"nan", [](FcmacSmcConfig& c) { c.K_s[0] = std::nan(""); }},
      {"cutoff", [](FcmacSmcConfig& c) { c.ds_cutoff_hz = 0.0; }},
      {"layers", [](FcmacSmcConfig& c) { c.n_layers = 0; }},
      {"fields", [](FcmacSmcConfig& c) { c.n_fields = 1; }},
      {"too many cells", [](FcmacSmcConfig& c) { c.n_fields = 5000; }},
      {"width", [](FcmacSmcConfig& c) { c.width = -0.1; }},
      {"support", [](FcmacSmcConfig& c) { c.support_widths = 0.0; }},
      {"coverage", [](FcmacSmcConfig& c) { c.width = 0.1; }},  // 3 · 0.1 < Δ = 1/3
      {"eta", [](FcmacSmcConfig& c) { c.eta = -1.0; }},
      {"gamma", [](FcmacSmcConfig& c) { c.gamma = INFINITY; }},
      {"sigma", [](FcmacSmcConfig& c) { c.sigma = -1e-3; }},
      {"w_max", [](FcmacSmcConfig& c) { c.w_max = 0.0; }},
      {"w0", [](FcmacSmcConfig& c) { c.w0 = 25.0; }},
  };
  for (const auto& [what, edit] : bad) {
    FcmacSmcConfig c;
    edit(c);
    EXPECT_THROW(FcmacSmc{c}, std::invalid_argument) << what;
  }
  try {
    FcmacSmcConfig c;
    c.phi[0] = 0.0;
    FcmacSmc f(c);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("phi"), std::string::npos) << e.what();
  }
  FcmacSmcConfig ok;
  ok.width = 0.12;
  ok.support_widths = 3.0;  // 0.36 ≥ Δ: accepted
  EXPECT_NO_THROW(FcmacSmc{ok});
  FcmacSmc c(FcmacSmcConfig{});
  EXPECT_THROW(c.set_weights(Eigen::MatrixXd::Zero(10, 2)), std::invalid_argument);
  EXPECT_THROW(c.set_weights(Eigen::MatrixXd::Constant(196, 2, 21.0)), std::invalid_argument);
  EXPECT_THROW((void)c.evaluate(2, 0.0, 0.0), std::out_of_range);
}
