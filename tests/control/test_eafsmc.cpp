// EAFSMC (paper eq 22-31, 46; SPEC §5): adaptation laws, projection, divergence of the printed
// law, tracking and chattering against SMC, rule counts, Lyapunov monitor.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;

namespace {
Scenario eafsmc_scenario(const std::string& set) {
  Scenario s = builtin_scenario("paper-steps");
  s.name = "eafsmc-" + set;
  s.controller.type = "eafsmc";
  s.controller.params = eafsmc_preset(set);
  return s;
}
std::string src(const std::string& rel) { return std::string(PAMCTL_SOURCE_DIR) + "/" + rel; }
}  // namespace

TEST(Eafsmc, RuleCountsComeFromTheFuzzySystems) {
  const Eafsmc c(eafsmc_preset("tuned"));
  EXPECT_EQ(c.grid_rules(), 49u);   // 7^2 rules over (s1, s2)
  EXPECT_EQ(c.single_rules(), 7u);  // 7 rules over s_j
  EXPECT_EQ(c.rule_count(), 154u);  // (m+1) k^m + k per joint (Table 2)
  EafsmcConfig five = eafsmc_preset("tuned");
  five.mf_grid = fuzzy::paper_eq46_partition5();
  five.mf_single = fuzzy::paper_eq46_partition5();
  EXPECT_EQ(Eafsmc(five).rule_count(), 3u * 25u + 5u);
}

TEST(Eafsmc, ZeroErrorLeavesThetaUnchanged) {
  Eafsmc c(eafsmc_preset("tuned"));
  const SinusoidReference ref({{0.1, -0.2}, {0.5, 0.3}, {0.2, 0.3}, {0.0, 0.5}});
  Measurement m(2);
  ReferenceSample r(2);
  ref.sample(0.0, r);
  m.q = r.q;
  m.dq = r.dq;
  c.reset(m, r);
  const EafsmcState before = c.state();
  Eigen::VectorXd u(2);
  for (int k = 0; k < 2000; ++k) {
    const double t = 1e-3 * k;
    ref.sample(t, r);
    m.q = r.q;  // the plant follows the reference exactly: e = ė = s = 0
    m.dq = r.dq;
    ASSERT_EQ(c.update(t, 1e-3, m, r, u), ControlStatus::Ok);
  }
  EXPECT_EQ((c.state().grid - before.grid).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((c.state().theta_h - before.theta_h).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Eafsmc, AdaptationFollowsTheCorrectedLawsForOneStep) {
  // One forward-Euler step of eq 31 with E3 (sign +) and E4 (τ_k in the b law), checked
  // against the controller's own ξ evaluation at s: θ_f1 changes by Ts χ_f s_1 ξ(s).
  EafsmcConfig cfg = eafsmc_preset("paper-corrected");
  cfg.projection = false;
  Eafsmc c(cfg);
  Measurement m(2);
  ReferenceSample r(2);
  m.q << 0.1, -0.05;  // e = q, ė = 0 → s = λ e = (0.2, −0.1)
  c.reset(m, r);
  Eigen::VectorXd u(2);
  ASSERT_EQ(c.update(0.0, 1e-3, m, r, u), ControlStatus::Ok);
  const EafsmcState s0 = c.state();
  ASSERT_EQ(c.update(1e-3, 1e-3, m, r, u), ControlStatus::Ok);  // applies the step from t = 0
  const EafsmcState s1 = c.state();
  fuzzy::GridBasis grid(std::vector<fuzzy::InputPartition>(2, fuzzy::paper_eq46_partition()));
  auto ws = grid.make_workspace();
  std::vector<double> xi(grid.rule_count());
  const double sv[2] = {0.2, -0.1};
  grid.eval(sv, xi, ws);
  const Eigen::Map<const Eigen::VectorXd> Xi(xi.data(), static_cast<Eigen::Index>(xi.size()));
  const Eigen::VectorXd dF1 = s1.theta_f(0) - s0.theta_f(0);
  EXPECT_LT((dF1 - 1e-3 * 4.5e3 * 0.2 * Xi).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::VectorXd dF2 = s1.theta_f(1) - s0.theta_f(1);
  EXPECT_LT((dF2 - 1e-3 * 4.5e3 * (-0.1) * Xi).cwiseAbs().maxCoeff(), 1e-12);
  // b̂_12: χ_b s_1 τ_2 ξ with the τ computed at t = 0 (held over the period).
  Eafsmc c2(cfg);
  c2.reset(m, r);
  Eigen::VectorXd u0(2);
  ASSERT_EQ(c2.update(0.0, 1e-3, m, r, u0), ControlStatus::Ok);
  const Eigen::VectorXd dB12 = s1.theta_b(0, 1, 2) - s0.theta_b(0, 1, 2);
  EXPECT_LT((dB12 - 1e-3 * 4.5e3 * 0.2 * u0[1] * Xi).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Eafsmc, PrintedLawDivergesAndIsReported) {
  const RunOutcome r = simulate_scenario(eafsmc_scenario("paper-literal"));
  ASSERT_TRUE(r.sim.aborted);
  EXPECT_NE(r.sim.abort_reason.find("divergence"), std::string::npos) << r.sim.abort_reason;
  EXPECT_LT(r.sim.abort_time, 20.0);
  EXPECT_TRUE(r.metrics.joints.empty());  // no metrics for an aborted run
}

TEST(Eafsmc, PrintedLawThroughTheCliExitsNonZeroAndWritesNoResult) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl_literal";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(PAMCTL_CLI) + " run " + src("scenarios/paper-eafsmc-literal.yaml") +
                          " --no-plots -o " + dir.string() + " >/dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(st), 3);
  EXPECT_FALSE(std::filesystem::exists(dir / "metrics.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "log.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "aborted.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "log.aborted.csv"));
}

TEST(Eafsmc, TunedBeatsSmcOnRmseAndChattering) {
  const RunOutcome smc = simulate_scenario(builtin_scenario("paper-steps"));  // Φ = 0.05
  const RunOutcome ea = simulate_scenario(load_scenario(src("scenarios/paper-eafsmc.yaml")));
  ASSERT_FALSE(smc.sim.aborted);
  ASSERT_FALSE(ea.sim.aborted) << ea.sim.abort_reason;
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_LT(ea.metrics.joints[j].rmse, smc.metrics.joints[j].rmse) << "joint " << j + 1;
    EXPECT_LT(ea.metrics.joints[j].total_variation, smc.metrics.joints[j].total_variation / 100.0) << "joint " << j + 1;
  }
  // The paper's ±0.005 rad claim, after the transient (t ≥ 5 s).
  for (std::size_t row = 0; row < ea.sim.log.rows(); ++row) {
    if (ea.sim.log.at(row, 0) < 5.0) continue;
    EXPECT_LT(std::abs(ea.sim.log.at(row, ea.sim.log.index("e1"))), 0.005);
    EXPECT_LT(std::abs(ea.sim.log.at(row, ea.sim.log.index("e2"))), 0.005);
  }
}

TEST(Eafsmc, PrintedGainsWithCorrectedLawsTrack) {
  const RunOutcome r = simulate_scenario(eafsmc_scenario("paper-corrected"));
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_LT(r.metrics.joints[0].max_abs_e, 0.1);
  EXPECT_LT(r.metrics.joints[1].max_abs_e, 0.1);
}

TEST(Eafsmc, BHatNeverSingularOverA200sRunAndStaysInTheProjectionSet) {
  for (const std::string set : {"tuned", "paper-corrected"}) {
    Scenario s = eafsmc_scenario(set);
    s.simulation.duration = 200.0;
    s.metrics.t_to = 200.0;
    for (auto& lv : s.reference.steps.levels) {
      const auto base = lv;
      for (int rep = 1; rep < 10; ++rep) lv.insert(lv.end(), base.begin(), base.end());
    }
    auto plant = make_plant(s);
    auto ref = make_reference(s);
    Eafsmc c(s.controller.get<EafsmcConfig>());
    const auto r = simulate(*plant, *ref, c, s.simulation);
    if (set == "paper-corrected") {
      // χ_b = 4.5e3 (printed) does not track over 200 s — but it must fail loudly, never with a
      // singular B̂: the projection holds, so the abort is a divergence, not a singular matrix.
      if (r.aborted) {
        EXPECT_NE(r.abort_reason.find("divergence"), std::string::npos) << r.abort_reason;
      }
    } else {
      ASSERT_FALSE(r.aborted) << r.abort_reason;
    }
    const auto detB = r.log.column("ctrl.detB");
    const auto B11 = r.log.column("ctrl.B11"), B12 = r.log.column("ctrl.B12"), B21 = r.log.column("ctrl.B21"),
               B22 = r.log.column("ctrl.B22");
    double min_eig = 1e300;
    for (std::size_t k = 0; k < detB.size(); ++k) {
      EXPECT_GT(detB[k], 0.0);
      Eigen::Matrix2d S;
      S << B11[k], 0.5 * (B12[k] + B21[k]), 0.5 * (B12[k] + B21[k]), B22[k];
      min_eig = std::min(min_eig, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(S).eigenvalues().minCoeff());
    }
    EXPECT_GE(min_eig, 0.05 - 1e-9) << set;  // σ_min(sym B̂(s)) ≥ sigma_min at every sample
    EXPECT_GE(c.min_rule_sym_eigenvalue(), 0.05 - 1e-12) << set;
    if (set == "paper-corrected") {
      EXPECT_GT(c.projections(), 0u);  // the projection did work
    }
  }
}

namespace {
/// A B0 on the edge of the projection set and a large χ_b: the projection acts on most steps.
EafsmcConfig busy_projection_config() {
  EafsmcConfig cfg = eafsmc_preset("tuned");
  cfg.chi_b.setConstant(1e5);
  cfg.B0 << 0.05, 0.0, 0.0, 0.05;
  cfg.sigma_max = 0.5;
  cfg.skew_max = 0.01;
  return cfg;
}

/// Open-loop measurements around the reference (decaying, bounded) for the path-equality tests.
void open_loop_sample(Reference& ref, double t, Measurement& m, ReferenceSample& r) {
  ref.sample(t, r);
  const double decay = std::exp(-t);
  m.q = r.q + decay * Eigen::Vector2d(0.3 * std::cos(3.0 * t), -0.2 * std::cos(2.0 * t));
  m.dq = r.dq + decay * Eigen::Vector2d(-0.9 * std::sin(3.0 * t), 0.4 * std::sin(2.0 * t));
}
}  // namespace

TEST(Eafsmc, ProjectionIsForcedAndHolds) {
  // A B0 on the edge of the set and a large χ_b force the projection on every step.
  const EafsmcConfig cfg = busy_projection_config();
  Scenario s = eafsmc_scenario("tuned");
  s.simulation.duration = 5.0;
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  Eafsmc c(cfg);
  (void)simulate(*plant, *ref, c, s.simulation);
  EXPECT_GT(c.projections(), 100u);
  EXPECT_GE(c.min_rule_sym_eigenvalue(), 0.05 - 1e-12);
  const auto& G = c.state().grid;
  for (Eigen::Index l = 0; l < G.rows(); ++l) {
    Eigen::Matrix2d B;
    B << G(l, 2), G(l, 3), G(l, 4), G(l, 5);
    const Eigen::Matrix2d S = 0.5 * (B + B.transpose()), A = 0.5 * (B - B.transpose());
    const auto ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(S).eigenvalues();
    EXPECT_GE(ev.minCoeff(), 0.05 - 1e-12);
    EXPECT_LE(ev.maxCoeff(), 0.5 + 1e-12);
    EXPECT_LE(A.norm(), 0.01 + 1e-12);
  }
}

TEST(Eafsmc, RejectsBadConfigurations) {
  EafsmcConfig c = eafsmc_preset("tuned");
  c.B0 << 0.01, 0, 0, 1;  // outside the projection set
  EXPECT_THROW(Eafsmc{c}, std::invalid_argument);
  EafsmcConfig d = eafsmc_preset("tuned");
  d.chi_f = Eigen::Vector3d(1, 1, 1);
  EXPECT_THROW(Eafsmc{d}, std::invalid_argument);
  EXPECT_THROW(eafsmc_preset("bogus"), InputError);
}

TEST(Eafsmc, LyapunovMonitorReportsAPosterioriV) {
  const RunOutcome r = simulate_scenario(eafsmc_scenario("tuned"));
  ASSERT_TRUE(r.lyapunov.available);
  ASSERT_EQ(r.lyapunov.violation_fraction.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_GT(r.lyapunov.V0[j], 0.0);
    EXPECT_LT(r.lyapunov.Vend[j], 1e-6 * r.lyapunov.V0[j]);  // θ → θ*, s → 0
    EXPECT_GE(r.lyapunov.violation_fraction[j], 0.0);
    EXPECT_LE(r.lyapunov.violation_fraction[j], r.lyapunov.increase_fraction[j]);
  }
}

TEST(Eafsmc, ScenarioFileKeysAndErrors) {
  const Scenario s = load_scenario(src("scenarios/paper-eafsmc.yaml"));
  EXPECT_EQ(s.controller.type, "eafsmc");
  EXPECT_EQ(s.controller.get<EafsmcConfig>().chi_f[0], 2e4);
  EXPECT_EQ(s.controller.get<EafsmcConfig>().mf_grid.size(), 7u);
  const Scenario lit = load_scenario(src("scenarios/paper-eafsmc-literal.yaml"));
  EXPECT_TRUE(lit.controller.get<EafsmcConfig>().printed_sign);
  EXPECT_FALSE(lit.controller.get<EafsmcConfig>().projection);
  auto err = [](const std::string& y) {
    try {
      (void)parse_scenario(y, "e.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("controller: {type: eafsmc, parameter_set: magic}").find("tuned, paper-corrected, paper-literal"),
            std::string::npos);
  EXPECT_NE(err("controller: {type: eafsmc, chi_b: [[1, 2]]}").find("controller.chi_b"), std::string::npos);
  EXPECT_NE(err("controller: {type: eafsmc, mf_grid: [{shape: gaussian, params: [0, -1]}]}")
                .find("controller.mf_grid[0].params"),
            std::string::npos);
  EXPECT_NE(err("controller: {type: eafsmc, K: [1, 2]}").find("unknown key 'controller.K'"), std::string::npos);
  // Custom MF lists are read and echoed in the effective config.
  const Scenario custom = parse_scenario(
      "controller:\n  type: eafsmc\n  mf_single:\n    - {name: N, shape: triangular, params: [-1, -1, 0]}\n"
      "    - {name: Z, shape: triangular, params: [-1, 0, 1]}\n    - {name: P, shape: triangular, params: [0, 1, 1]}\n",
      "c.yaml");
  EXPECT_EQ(custom.controller.get<EafsmcConfig>().mf_single.size(), 3u);
  EXPECT_NE(custom.effective_yaml.find("name: Z"), std::string::npos) << custom.effective_yaml;
}

TEST(Eafsmc, SharedSingleInputBasisEqualsSeparateEvaluation) {
  // When ĥ uses the grid's partition the controller reuses the grid's normalised memberships;
  // a renamed (so not shared) but identical partition must give the same run bit for bit.
  Scenario shared = eafsmc_scenario("tuned");
  shared.simulation.duration = 3.0;
  Scenario separate = shared;
  auto mfs = fuzzy::paper_eq46_partition().mfs();
  for (auto& mf : mfs) mf.name += "'";
  separate.controller.get<EafsmcConfig>().mf_single = fuzzy::InputPartition(mfs);
  const auto a = simulate_scenario(shared), b = simulate_scenario(separate);
  ASSERT_EQ(a.sim.log.rows(), b.sim.log.rows());
  for (const char* sig : {"tau1", "tau2", "ctrl.H1", "ctrl.H2"}) {
    const auto x = a.sim.log.column(sig), y = b.sim.log.column(sig);
    for (std::size_t k = 0; k < x.size(); ++k) ASSERT_EQ(x[k], y[k]) << sig << " at sample " << k;
  }
}

// The fixed 2-joint path's pass over Θ at every SIMD width the CPU offers (128-bit, AVX2,
// AVX-512F) against the general path: the same multiply-add (fused where the CPU has FMA) and one
// summation order, so bitwise equal, in a run that projects on most steps (the kernels' fix-up
// branch) and one that does not; and the same for the separate multiply and add (use_fma(false)).
TEST(Eafsmc, SimdKernelsAreBitwiseEqual) {
  const EafsmcConfig busy = busy_projection_config();
  // Grids of 5², 8² and 9² rules besides 7²: the kernels' last group has 1 or 0 rules.
  EafsmcConfig five = eafsmc_preset("tuned"), eight = busy;
  five.mf_grid = five.mf_single = fuzzy::paper_eq46_partition5();
  std::vector<fuzzy::MembershipFunction> mfs = fuzzy::paper_eq46_partition().mfs();
  mfs.insert(mfs.begin() + 3, {"ZZ", fuzzy::MfShape::Gaussian, {-0.2, 0.2, 0.0}});
  eight.mf_grid = eight.mf_single = fuzzy::InputPartition(mfs);
  // 9 MFs per input: the 2-joint ĥ kernels take more than one 8-lane chunk (9² = 81 rules).
  EafsmcConfig nine = eight;
  mfs.insert(mfs.begin() + 5, {"ZY", fuzzy::MfShape::Gaussian, {0.2, 0.2, 0.0}});
  nine.mf_grid = nine.mf_single = fuzzy::InputPartition(mfs);
  for (const EafsmcConfig& cfg : {eafsmc_preset("tuned"), busy, five, eight, nine}) {
    const Scenario s = eafsmc_scenario("tuned");
    auto ref = make_reference(s);
    std::vector<std::unique_ptr<Eafsmc>> c;
    for (int level = 0; level <= 2; ++level) {
      c.push_back(std::make_unique<Eafsmc>(cfg));
      c.back()->limit_simd(level);
      EXPECT_LE(c.back()->simd_level(), level);
    }
    c.push_back(std::make_unique<Eafsmc>(cfg));
    c.back()->allow_fixed_two_path(false);
    std::cout << "SIMD level of this CPU: " << Eafsmc(cfg).simd_level() << ", FMA " << Eafsmc(cfg).fma_enabled()
              << "\n";
    // Without FMA (the arithmetic of CPUs that lack it): the fixed path against the general one,
    // compared with each other below (they differ from the fused results in the last bits).
    std::vector<std::unique_ptr<Eafsmc>> plain;
    for (int general = 0; general < 2; ++general) {
      plain.push_back(std::make_unique<Eafsmc>(cfg));
      plain.back()->use_fma(false);
      EXPECT_FALSE(plain.back()->fma_enabled());
      EXPECT_EQ(plain.back()->simd_level(), 0);
      if (general == 1) plain.back()->allow_fixed_two_path(false);
    }
    Measurement m(2);
    ReferenceSample r(2);
    ref->sample(0.0, r);
    m.q = r.q + Eigen::Vector2d(0.3, -0.2);
    for (auto& x : c) x->reset(m, r);
    for (auto& x : plain) x->reset(m, r);
    std::vector<Eigen::VectorXd> u(c.size(), Eigen::VectorXd::Zero(2)), w(2, Eigen::VectorXd::Zero(2));
    for (int k = 0; k < 3000; ++k) {
      const double t = 1e-3 * k;
      open_loop_sample(*ref, t, m, r);
      for (std::size_t i = 0; i < c.size(); ++i) ASSERT_EQ(c[i]->update(t, 1e-3, m, r, u[i]), ControlStatus::Ok) << k;
      for (std::size_t i = 1; i < c.size(); ++i) {
        ASSERT_EQ(u[i][0], u[0][0]) << "variant " << i << ", k = " << k;
        ASSERT_EQ(u[i][1], u[0][1]) << "variant " << i << ", k = " << k;
      }
      for (std::size_t i = 0; i < 2; ++i) ASSERT_EQ(plain[i]->update(t, 1e-3, m, r, w[i]), ControlStatus::Ok) << k;
      ASSERT_EQ(w[1][0], w[0][0]) << "plain, k = " << k;
      ASSERT_EQ(w[1][1], w[0][1]) << "plain, k = " << k;
    }
    for (std::size_t i = 1; i < c.size(); ++i) {
      EXPECT_EQ(c[i]->state().grid, c[0]->state().grid) << i;
      EXPECT_EQ(c[i]->state().theta_h, c[0]->state().theta_h) << i;
      EXPECT_EQ(c[i]->projections(), c[0]->projections()) << i;
    }
    EXPECT_EQ(plain[1]->state().grid, plain[0]->state().grid);
    EXPECT_EQ(plain[1]->projections(), plain[0]->projections());
    if (cfg.sigma_max == 0.5) {
      EXPECT_GT(c[0]->projections(), 100u);
    }
  }
}

// The kernel table (src/control/eafsmc/kernels.hpp) follows limit_simd and use_fma: one table
// per level, "scalar" without FMA, and the test hooks never raise the level above the CPU's.
TEST(Eafsmc, KernelTableFollowsTheLimits) {
  Eafsmc c(eafsmc_preset("tuned"));
  const int widest = c.simd_level();
  const bool fma = c.fma_enabled();
  const char* const names[] = {"scalar-fma", "avx2", "avx512"};
  for (int level = 0; level <= 2; ++level) {
    c.limit_simd(level);
    EXPECT_EQ(c.simd_level(), std::min(level, widest));
    if (fma) {
      EXPECT_EQ(c.kernel_name(), names[c.simd_level()]);
    }
  }
  c.use_fma(false);
  EXPECT_EQ(c.kernel_name(), "scalar");
  EXPECT_EQ(c.simd_level(), 0);
  EXPECT_FALSE(c.fma_enabled());
  c.use_fma(true);  // FMA back where the CPU has it; the level stays where use_fma(false) put it
  EXPECT_EQ(c.fma_enabled(), fma);
  EXPECT_EQ(c.simd_level(), 0);
  c.limit_simd(2);
  EXPECT_EQ(c.simd_level(), widest);
}

// The sparse pass (m = 2..6: every m + m² the kernel is instantiated for) with 512-bit registers
// against the scalar pass: bitwise equal, with and without rule pruning, with a busy projection
// and with the θ_f box (the kernel's reload-after-fix branch). Skipped below AVX-512F.
TEST(Eafsmc, SparseSimdPassIsBitwiseTheScalarPass) {
  for (int m = 2; m <= 6; ++m) {
    for (int variant = 0; variant < 3; ++variant) {
      if (m >= 5 && variant != 1) continue;  // 7^m rules: the busy variant only
      EafsmcConfig cfg;
      cfg.lambda = Eigen::VectorXd::Constant(m, 2.0);
      cfg.chi_f = Eigen::VectorXd::Constant(m, 2e4);
      cfg.chi_h = Eigen::VectorXd::Constant(m, 0.02);
      cfg.chi_b = Eigen::MatrixXd::Constant(m, m, 5.0);
      cfg.B0 = Eigen::MatrixXd::Identity(m, m);
      cfg.robust_K = Eigen::VectorXd::Zero(m);
      cfg.robust_phi = Eigen::VectorXd::Constant(m, 0.1);
      cfg.premise_gain = Eigen::VectorXd::Ones(m);
      cfg.sparse_threshold = 1e-6;
      if (variant == 1) {  // pruned, projection on most steps
        cfg.sparse_rule_threshold = 1e-6;
        cfg.chi_b.setConstant(1e5);
        cfg.B0 *= 0.05;
        cfg.sigma_max = 0.5;
        cfg.skew_max = 0.01;
      }
      if (variant == 2) cfg.theta_f_max = 0.5;
      Eafsmc wide(cfg), narrow(cfg);
      narrow.limit_simd(0);
      if (wide.simd_level() < 2) GTEST_SKIP() << "no AVX-512F on this CPU";
      Measurement meas(static_cast<std::size_t>(m));
      ReferenceSample r(static_cast<std::size_t>(m));
      auto sample = [&](double t) {
        for (int j = 0; j < m; ++j) {
          const double w = 1.0 + 0.3 * j, decay = std::exp(-t);
          r.q[j] = 0.2 * std::sin(w * t);
          r.dq[j] = 0.2 * w * std::cos(w * t);
          r.ddq[j] = -0.2 * w * w * std::sin(w * t);
          meas.q[j] = r.q[j] + decay * 0.3 * std::cos((2.0 + j) * t);
          meas.dq[j] = r.dq[j] - decay * 0.6 * std::sin((2.0 + j) * t);
        }
      };
      sample(0.0);
      wide.reset(meas, r);
      narrow.reset(meas, r);
      Eigen::VectorXd uw = Eigen::VectorXd::Zero(m), un = Eigen::VectorXd::Zero(m);
      const int steps = m >= 5 ? 300 : 1500;
      for (int k = 0; k < steps; ++k) {
        const double t = 1e-3 * k;
        sample(t);
        const auto sw = wide.update(t, 1e-3, meas, r, uw), sn = narrow.update(t, 1e-3, meas, r, un);
        ASSERT_EQ(sw, sn) << "m = " << m << ", k = " << k;
        ASSERT_EQ(sw, ControlStatus::Ok) << "m = " << m << ", k = " << k;
        for (int j = 0; j < m; ++j) ASSERT_EQ(uw[j], un[j]) << "m = " << m << " variant " << variant << ", k = " << k;
      }
      EXPECT_EQ(wide.state().grid, narrow.state().grid);
      EXPECT_EQ(wide.projections(), narrow.projections());
      if (variant == 1) {
        EXPECT_GT(wide.projections(), 10u) << "m = " << m;
      }
    }
  }
}

// The fixed-size 2-joint path of update() (scalars, p = 6 kernels) against the general m-joint
// path on the same inputs: measurements around the paper-steps reference (bounded, so that also
// the set that projects on most steps, which diverges in closed loop, runs the whole time), the
// tuned set, the busy projection set (margin bookkeeping and projection on both paths) and a
// robust term; adaptation frozen for a while in the middle.
TEST(Eafsmc, FixedTwoJointPathEqualsGeneralPath) {
  const EafsmcConfig busy = busy_projection_config();
  EafsmcConfig robust = eafsmc_preset("tuned");
  robust.robust_K = Eigen::Vector2d(0.5, 0.2);
  for (const EafsmcConfig& cfg : {eafsmc_preset("tuned"), busy, robust}) {
    const Scenario s = eafsmc_scenario("tuned");
    auto ref = make_reference(s);
    Eafsmc fast(cfg), general(cfg);
    general.allow_fixed_two_path(false);
    ASSERT_TRUE(fast.fixed_two_path());
    ASSERT_FALSE(general.fixed_two_path());
    Measurement m(2);
    ReferenceSample r(2);
    ref->sample(0.0, r);
    m.q = r.q + Eigen::Vector2d(0.3, -0.2);
    fast.reset(m, r);
    general.reset(m, r);
    Eigen::VectorXd uf = Eigen::VectorXd::Zero(2), ug = Eigen::VectorXd::Zero(2);
    std::vector<double> inf(fast.internal_names().size()), ing(general.internal_names().size());
    for (int k = 0; k < 4000; ++k) {
      const double t = 1e-3 * k;
      open_loop_sample(*ref, t, m, r);
      const bool freeze = k >= 1500 && k < 1700;
      fast.freeze_adaptation(freeze);
      general.freeze_adaptation(freeze);
      const auto sf = fast.update(t, 1e-3, m, r, uf);
      const auto sg = general.update(t, 1e-3, m, r, ug);
      ASSERT_EQ(sf, sg) << k;
      ASSERT_EQ(sf, ControlStatus::Ok) << k;
      for (int j = 0; j < 2; ++j) ASSERT_NEAR(uf[j], ug[j], 1e-12 * (1.0 + std::abs(ug[j]))) << "k = " << k;
      fast.internals(inf.data());
      general.internals(ing.data());
      for (std::size_t i = 0; i < inf.size(); ++i)
        ASSERT_NEAR(inf[i], ing[i], 1e-12 * (1.0 + std::abs(ing[i]))) << fast.internal_names()[i] << ", k = " << k;
    }
    EXPECT_LT((fast.state().grid - general.state().grid).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((fast.state().theta_h - general.state().theta_h).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(fast.projections(), general.projections());
    if (cfg.sigma_max == 0.5) {
      EXPECT_GT(fast.projections(), 100u);
    }
  }
}
