// Classical SMC (paper eq 7-19, SPEC §4): exact-model behaviour and closed-loop tracking.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "pamctl/control/smc.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/k_selection.hpp"

using namespace pamctl;

namespace {
SimulationResult run_smc(const SmcConfig& c, const TwoLinkParams& truth, const TwoLinkParams& est,
                         const Eigen::Vector2d& q0, const Eigen::Vector2d& dq0, const Reference& ref,
                         const SimulationConfig& sim) {
  RigidArmPlant plant(std::make_unique<TwoLinkArm>(truth), q0, dq0);
  SlidingModeController smc(c, std::make_unique<TwoLinkArm>(est));
  return simulate(plant, ref, smc, sim);
}
}  // namespace

// With M̂ = M, Ĉ1 = C1 and K = 0, eq 11 becomes M ṡ + (C1 + A) s = 0: the closed loop is the
// model-exact (computed-torque) one. Then V = ½ sᵀ M s obeys V̇ = −sᵀ A s (eq 17 with Δf = 0),
// so with A = 0 it is conserved, and from s(0) = 0 the error follows ė = −λ e exactly.
TEST(Smc, ExactModelWithZeroKIsComputedTorqueBehaviour) {
  const TwoLinkParams truth{1.0, 2.0};
  SmcConfig c;
  c.K = Eigen::Vector2d::Zero();
  c.A = Eigen::Vector2d::Zero();
  SinusoidReference ref({{0.2, -0.1}, {0.6, 0.4}, {0.25, 0.4}, {0.0, 1.0}});
  SimulationConfig sim;
  sim.duration = 5.0;
  sim.period = 1e-4;  // fine ZOH so that the continuous-time identities hold to 1e-6
  sim.substeps = 4;

  // (a) off the surface, A = 0: V conserved up to the zero-order-hold error, which is O(Ts).
  {
    auto drift = [&](double period) {
      SimulationConfig sc = sim;
      sc.period = period;
      const auto r = run_smc(c, truth, truth, {0.5, 0.5}, {0.0, 0.0}, ref, sc);
      EXPECT_FALSE(r.aborted) << r.abort_reason;
      const TwoLinkArm arm(truth);
      auto V = [&](std::size_t row) {
        const Eigen::Vector2d s(r.log.at(row, r.log.index("s1")), r.log.at(row, r.log.index("s2")));
        return 0.5 * s.dot(arm.M(r.log.at(row, r.log.index("q2"))) * s);
      };
      const double V0 = V(0);
      EXPECT_GT(V0, 0.01);
      double worst = 0;
      for (std::size_t row = 0; row < r.log.rows(); ++row) worst = std::max(worst, std::abs(V(row) - V0) / V0);
      return worst;
    };
    const double d1 = drift(1e-4), d2 = drift(5e-5);
    EXPECT_LT(d1, 2e-3);
    EXPECT_LT(d2, 0.6 * d1);  // first order in Ts: halves with the period
  }
  // (b) started on the surface: e(t) = e(0) exp(−λ t).
  {
    ReferenceSample r0(2);
    ref.sample(0.0, r0);
    const Eigen::Vector2d e0(0.3, -0.2);
    const Eigen::Vector2d q0 = r0.q + e0;
    const Eigen::Vector2d dq0 = r0.dq - 2.0 * e0;  // s(0) = ė + λ e = 0, λ = 2
    SmcConfig damped = c;
    damped.A = Eigen::Vector2d(5.0, 5.0);  // keeps the O(Ts) hold error from accumulating on s
    const auto r = run_smc(damped, truth, truth, q0, dq0, ref, sim);
    ASSERT_FALSE(r.aborted);
    for (std::size_t row = 0; row < r.log.rows(); row += 500) {
      const double t = r.log.at(row, 0);
      EXPECT_NEAR(r.log.at(row, r.log.index("e1")), e0[0] * std::exp(-2.0 * t), 5e-5) << "t = " << t;
      EXPECT_NEAR(r.log.at(row, r.log.index("e2")), e0[1] * std::exp(-2.0 * t), 5e-5) << "t = " << t;
    }
  }
  // (c) with A > 0 and the exact model: V decreases monotonically.
  {
    c.A = Eigen::Vector2d(1.0, 1.0);
    const auto r = run_smc(c, truth, truth, {0.5, 0.5}, {0.0, 0.0}, ref, sim);
    const TwoLinkArm arm(truth);
    double prev = 1e300;
    for (std::size_t row = 0; row < r.log.rows(); row += 200) {
      const Eigen::Vector2d s(r.log.at(row, r.log.index("s1")), r.log.at(row, r.log.index("s2")));
      const double V = 0.5 * s.dot(arm.M(r.log.at(row, r.log.index("q2"))) * s);
      EXPECT_LE(V, prev * (1 + 1e-9) + 1e-14);
      prev = V;
    }
  }
}

TEST(Smc, PaperStepsTracksWithin002RadAfter2s) {
  const Scenario s = builtin_scenario("paper-steps");
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const auto r = simulate(*plant, *ref, *ctrl, s.simulation);
  ASSERT_FALSE(r.aborted) << r.abort_reason;
  ASSERT_EQ(r.log.rows(), 20001u);
  double worst = 0;
  for (std::size_t row = 0; row < r.log.rows(); ++row) {
    if (r.log.at(row, 0) < 2.0) continue;
    worst = std::max({worst, std::abs(r.log.at(row, r.log.index("e1"))), std::abs(r.log.at(row, r.log.index("e2")))});
  }
  EXPECT_LT(worst, 0.02);
}

TEST(Smc, SignSwitchingChattersMoreThanSaturation) {
  Scenario s = builtin_scenario("paper-steps");
  s.simulation.duration = 6.0;
  s.metrics.t_to = 6.0;
  auto tv = [&](Switching sw, double phi) {
    s.controller.get<SmcConfig>().switching = sw;
    s.controller.get<SmcConfig>().phi = Eigen::Vector2d(phi, phi);
    auto r = simulate(*make_plant(s), *make_reference(s), *make_controller(s), s.simulation);
    return compute_metrics(r.log, s.metrics).joints[0].total_variation;
  };
  const double sign = tv(Switching::Sign, 1.0), thin = tv(Switching::Saturation, 0.05),
               wide = tv(Switching::Saturation, 0.2);
  EXPECT_GT(sign, thin);
  EXPECT_GT(thin, 10.0 * wide);  // Φ = 0.05 chatters at 1 ms, Φ = 0.2 does not (SPEC §4)
}

namespace {
/// A TwoLinkArm behind the plain RigidArm interface (not a TwoLinkArm itself), so that an SMC
/// built on it takes the general, virtual, dynamic-size path.
class OpaqueTwoLink final : public RigidArm {
 public:
  explicit OpaqueTwoLink(const TwoLinkParams& p) : a_(p) {}
  [[nodiscard]] std::size_t dof() const noexcept override { return 2; }
  void mass_matrix(CVecRef q, MatRef M) const noexcept override { a_.mass_matrix(q, M); }
  void coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept override { a_.coriolis_matrix(q, dq, C); }
  void gravity(CVecRef q, VecRef G) const noexcept override { a_.gravity(q, G); }
  void forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept override {
    a_.forward_dynamics(q, dq, tau, ddq);
  }
  void inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept override {
    a_.inverse_dynamics(q, dq, ddq, tau);
  }
  [[nodiscard]] double kinetic_energy(CVecRef q, CVecRef dq) const noexcept override {
    return a_.kinetic_energy(q, dq);
  }
  [[nodiscard]] std::unique_ptr<RigidArm> clone() const override { return std::make_unique<OpaqueTwoLink>(*this); }

 private:
  TwoLinkArm a_;
};
}  // namespace

// The fixed-size two-link path of update() against the general path on the same model, over
// random states, references, both switching laws and with/without gravity.
TEST(Smc, TwoLinkFastPathEqualsGeneralPath) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (const bool gravity : {false, true}) {
    for (const Switching sw : {Switching::Saturation, Switching::Sign}) {
      TwoLinkParams p{1.5, 3.0};
      p.gravity = gravity;
      p.length = 0.7;
      SmcConfig c;
      c.switching = sw;
      c.lambda = Eigen::Vector2d(2.0, 3.5);
      c.A = Eigen::Vector2d(1.0, 0.5);
      c.phi = Eigen::Vector2d(0.05, 0.2);
      SlidingModeController fast(c, std::make_unique<TwoLinkArm>(p));
      SlidingModeController general(c, std::make_unique<OpaqueTwoLink>(p));
      ASSERT_TRUE(fast.two_link_fast_path());
      ASSERT_FALSE(general.two_link_fast_path());
      Measurement m(2);
      ReferenceSample r(2);
      fast.reset(m, r);
      general.reset(m, r);
      Eigen::VectorXd uf(2), ug(2);
      std::vector<double> inf(fast.internal_names().size()), ing(general.internal_names().size());
      ASSERT_EQ(inf.size(), ing.size());
      for (int k = 0; k < 2000; ++k) {
        m.q << 3.0 * U(rng), 3.0 * U(rng);
        m.dq << 5.0 * U(rng), 5.0 * U(rng);
        r.q << 3.0 * U(rng), 3.0 * U(rng);
        r.dq << 5.0 * U(rng), 5.0 * U(rng);
        r.ddq << 20.0 * U(rng), 20.0 * U(rng);
        if (k % 10 == 0) r.q = m.q;  // small s: the saturation's linear part
        ASSERT_EQ(fast.update(1e-3 * k, 1e-3, m, r, uf), ControlStatus::Ok);
        ASSERT_EQ(general.update(1e-3 * k, 1e-3, m, r, ug), ControlStatus::Ok);
        for (int j = 0; j < 2; ++j) {
          EXPECT_NEAR(uf[j], ug[j], 1e-12 * (1.0 + std::abs(ug[j]))) << k;
          EXPECT_NEAR(fast.surface()[j], general.surface()[j], 1e-12) << k;
        }
        fast.internals(inf.data());
        general.internals(ing.data());
        for (std::size_t i = 0; i < inf.size(); ++i) EXPECT_NEAR(inf[i], ing[i], 1e-12 * (1.0 + std::abs(ing[i])));
      }
      // A non-finite input is reported, not passed on.
      m.q[0] = std::numeric_limits<double>::quiet_NaN();
      uf.setConstant(7.0);
      EXPECT_EQ(fast.update(0.0, 1e-3, m, r, uf), ControlStatus::NonFinite);
      EXPECT_EQ(general.update(0.0, 1e-3, m, r, ug), ControlStatus::NonFinite);
      EXPECT_EQ(uf[0], 7.0);
    }
  }
}

TEST(Smc, RejectsInconsistentGains) {
  SmcConfig c;
  c.K = Eigen::Vector3d(1, 2, 3);
  EXPECT_THROW(SlidingModeController(c, std::make_unique<TwoLinkArm>()), std::invalid_argument);
  SmcConfig d;
  d.lambda = Eigen::Vector2d(0.0, 1.0);
  EXPECT_THROW(SlidingModeController(d, std::make_unique<TwoLinkArm>()), std::invalid_argument);
}

TEST(KSelection, BoundsTheModelMismatchAlongTheTrialRun) {
  const KSelection ks = select_k(builtin_scenario("paper-steps"), {20.0, 10.0});
  ASSERT_EQ(ks.max_abs_df.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_GT(ks.max_abs_df[i], 1.0);
    EXPECT_GE(ks.suggested[i], ks.max_abs_df[i]);
    EXPECT_LT(ks.suggested[i], ks.max_abs_df[i] + 1.0);
  }
  // With exact estimates there is no mismatch at all.
  Scenario exact = builtin_scenario("paper-steps");
  exact.controller.get<SmcConfig>().estimate = exact.plant.arm;
  const KSelection k0 = select_k(exact, {20.0, 10.0});
  EXPECT_LT(k0.max_abs_df[0], 1e-12);
  EXPECT_LT(k0.max_abs_df[1], 1e-12);
}
