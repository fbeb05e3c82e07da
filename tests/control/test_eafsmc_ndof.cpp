// EAFSMC beyond two joints (issue 7 groundwork): m = 3 on a serial arm, sparse and dense bases,
// allocation-free update with the general-m projection.
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/model/serial_arm.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {
EafsmcConfig config3(double sparse) {
  EafsmcConfig c;
  c.lambda = Eigen::Vector3d(2, 2, 2);
  c.chi_f = Eigen::Vector3d(2e4, 2e4, 2e4);
  c.chi_b = Eigen::Matrix3d::Constant(5.0);
  c.chi_h = Eigen::Vector3d(0.02, 0.02, 0.02);
  c.B0 = Eigen::Matrix3d::Identity();
  c.robust_K = Eigen::Vector3d::Zero();
  c.robust_phi = Eigen::Vector3d(0.1, 0.1, 0.1);
  c.premise_gain = Eigen::Vector3d::Ones();
  c.sparse_threshold = sparse;
  return c;
}
SerialArmParams arm3() {
  SerialArmParams p;
  p.links = {SerialLink{1.0, 1.0, {}, 0.0}, SerialLink{0.8, 1.0, {}, 0.0}, SerialLink{0.5, 0.5, {}, 0.0}};
  return p;
}
StepSequenceConfig steps3() {
  StepSequenceConfig s;
  s.levels = {{0.5, 0.0, -0.5, 0.0}, {0.0, 0.5, 0.0, -0.5}, {0.3, -0.3, 0.3, -0.3}};
  return s;
}
}  // namespace

TEST(EafsmcNdof, ThreeJointsTrackAFilteredStepWithDenseAndSparseBases) {
  const StepSequenceReference ref(steps3());
  SimulationConfig sim;
  sim.duration = 20.0;
  std::vector<double> rmse_dense;
  for (const double sparse : {0.0, 1e-6}) {
    RigidArmPlant plant(std::make_unique<SerialArm>(arm3()), Eigen::Vector3d(0.2, 0.2, 0.2), Eigen::Vector3d::Zero());
    Eafsmc c(config3(sparse));
    EXPECT_EQ(c.grid_rules(), 343u);
    EXPECT_EQ(c.rule_count(), 4u * 343u + 7u);  // (m+1) k^m + k
    const auto r = simulate(plant, ref, c, sim);
    ASSERT_FALSE(r.aborted) << "sparse " << sparse << ": " << r.abort_reason;
    for (int j = 1; j <= 3; ++j) {
      double worst = 0, se = 0;
      std::size_t n = 0;
      for (std::size_t k = 0; k < r.log.rows(); ++k) {
        if (r.log.at(k, 0) < 5.0) continue;
        const double e = r.log.at(k, r.log.index("e" + std::to_string(j)));
        worst = std::max(worst, std::abs(e));
        se += e * e;
        ++n;
      }
      EXPECT_LT(worst, 0.02) << "joint " << j << ", sparse " << sparse;
      if (sparse == 0.0)
        rmse_dense.push_back(std::sqrt(se / static_cast<double>(n)));
      else
        EXPECT_NEAR(std::sqrt(se / static_cast<double>(n)), rmse_dense[static_cast<std::size_t>(j - 1)],
                    0.2 * rmse_dense[static_cast<std::size_t>(j - 1)] + 1e-5);
    }
    EXPECT_GE(c.min_rule_sym_eigenvalue(), c.config().sigma_min - 1e-12);
  }
}

TEST(EafsmcNdof, UpdateAllocatesNothingForThreeJoints) {
  for (const double sparse : {0.0, 1e-6}) {
    EafsmcConfig cfg = config3(sparse);
    cfg.chi_b = Eigen::Matrix3d::Constant(1e4);  // keep the general-m projection busy
    Eafsmc c(cfg);
    const StepSequenceReference ref(steps3());
    Measurement m(3);
    ReferenceSample r(3);
    Eigen::VectorXd u(3);
    VecRef ur(u);
    m.q << 0.3, -0.2, 0.1;
    ref.sample(0.0, r);
    c.reset(m, r);
    std::size_t allocs = 0;
    for (int k = 0; k < 500; ++k) {
      m.q[0] = 0.3 + 0.1 * std::sin(0.01 * k);
      ref.sample(1e-3 * k, r);
      pamctl::testing::AllocationCounter count;
      (void)c.update(1e-3 * k, 1e-3, m, r, ur);
      if (k > 10) allocs += count.count();
    }
    EXPECT_EQ(allocs, 0u) << "sparse " << sparse;
    EXPECT_GT(c.projections(), 0u);
  }
}
