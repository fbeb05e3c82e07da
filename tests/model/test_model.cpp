// Physics invariants of the paper's two-link arm (SPEC §2, eq 3, 6, 14-16).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "pamctl/model/plant.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

TEST(TwoLinkArm, MassMatrixSymmetricPositiveDefiniteOverQ2Grid) {
  const TwoLinkArm arm({1.0, 2.0});
  Eigen::MatrixXd M(2, 2);
  for (int k = 0; k <= 720; ++k) {
    const double q2 = -2.0 * M_PI + 4.0 * M_PI * k / 720.0;
    arm.mass_matrix(Eigen::Vector2d(0.3, q2), M);
    EXPECT_DOUBLE_EQ(M(0, 1), M(1, 0)) << "q2 = " << q2;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 1e-3) << "q2 = " << q2;  // min over q2 is > 0 (P1 > 0)
  }
}

TEST(TwoLinkArm, ErratumE1OffDiagonalIsP2TimesOnePlusCosQ2) {
  const TwoLinkArm arm({1.0, 2.0});
  const double q2 = 0.7;
  const Eigen::Matrix2d M = arm.M(q2);
  EXPECT_DOUBLE_EQ(M(0, 1), 2.0 * (1.0 + std::cos(q2)));  // not the printed P1 + P2 cos q2
  EXPECT_DOUBLE_EQ(M(0, 0), 1.0 + 4.0 + 4.0 * std::cos(q2));
  EXPECT_DOUBLE_EQ(M(1, 1), 2.0);
}

namespace {
double q2dot_sin(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
  return 2.0 * dq[1] * std::sin(q[1]);
}  // P2 = 2
}  // namespace

TEST(TwoLinkArm, MdotMinusTwoCIsSkewSymmetric) {
  const TwoLinkArm arm({1.0, 2.0});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector2d q(U(rng), U(rng)), dq(U(rng), U(rng));
    // Ṁ by central difference along the motion: Ṁ = d/dt M(q + t q̇) at t = 0.
    const double h = 1e-6;
    const Eigen::Matrix2d Mdot = (arm.M(q[1] + h * dq[1]) - arm.M(q[1] - h * dq[1])) / (2.0 * h);
    // Eq 14 in closed form: Ṁ = −P2 q̇2 sin q2 [[2, 1], [1, 0]].
    const double h2 = -2.0 * q2dot_sin(q, dq);
    Eigen::Matrix2d Mdot14;
    Mdot14 << h2, h2 / 2, h2 / 2, 0.0;
    EXPECT_LT((Mdot - Mdot14).cwiseAbs().maxCoeff(), 1e-7);
    const Eigen::Matrix2d N = Mdot14 - 2.0 * arm.C1(q[1], dq[0], dq[1]);
    EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff(), 1e-13) << "q = " << q.transpose();
    const Eigen::Vector2d s(U(rng), U(rng));
    EXPECT_NEAR(s.dot(N * s), 0.0, 1e-12);  // eq 16
  }
}

TEST(TwoLinkArm, InverseAndForwardDynamicsAreConsistent) {
  TwoLinkParams p{1.0, 2.0, 1.0, true, 9.81};
  const TwoLinkArm arm(p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  Eigen::VectorXd tau(2), ddq2(2);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector2d q(U(rng), U(rng)), dq(U(rng), U(rng)), ddq(U(rng), U(rng));
    arm.inverse_dynamics(q, dq, ddq, tau);
    arm.forward_dynamics(q, dq, tau, ddq2);
    EXPECT_LT((ddq2 - ddq).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(TwoLinkArm, GravityIsThePotentialGradient) {
  TwoLinkParams p{1.0, 2.0, 0.8, true, 9.81};
  const TwoLinkArm arm(p);
  // Point masses at the tips: U = m1 g l s1 + m2 g l (s1 + s12), m_i = P_i / l².
  auto U = [&](double q1, double q2) {
    const double m1 = p.P1 / (p.length * p.length), m2 = p.P2 / (p.length * p.length);
    return m1 * p.g * p.length * std::sin(q1) + m2 * p.g * p.length * (std::sin(q1) + std::sin(q1 + q2));
  };
  const double q1 = 0.4, q2 = -0.9, h = 1e-6;
  const Eigen::Vector2d G = arm.G(q1, q2);
  EXPECT_NEAR(G[0], (U(q1 + h, q2) - U(q1 - h, q2)) / (2 * h), 1e-7);
  EXPECT_NEAR(G[1], (U(q1, q2 + h) - U(q1, q2 - h)) / (2 * h), 1e-7);
}

namespace {
class ZeroController final : public Controller {
 public:
  ZeroController() : Controller(Eigen::Vector2d(2.0, 2.0)) {}
  std::string_view name() const noexcept override { return "zero"; }
  void reset(const Measurement&, const ReferenceSample&) override {}
  ControlStatus update(double, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
    u.setZero();
    return ControlStatus::Ok;
  }
};
}  // namespace

TEST(TwoLinkArm, KineticEnergyConservedWithZeroTorqueAndNoGravity) {
  const TwoLinkParams p{1.0, 2.0};
  const Eigen::Vector2d q0(0.5, 0.5), dq0(1.3, -2.1);
  RigidArmPlant plant(std::make_unique<TwoLinkArm>(p), q0, dq0);
  SinusoidReference ref({{0, 0}, {0, 0}, {0, 0}, {0, 0}});
  ZeroController zero;
  SimulationConfig cfg;
  cfg.duration = 10.0;
  cfg.period = 1e-3;
  cfg.substeps = 20;      // RK4 h = 5e-5 s
  cfg.error_limit = 1e9;  // the free arm swings far from the (zero) reference
  const auto res = simulate(plant, ref, zero, cfg);
  ASSERT_FALSE(res.aborted) << res.abort_reason;
  const TwoLinkArm arm(p);
  const double T0 = arm.kinetic_energy(q0, dq0);
  const auto& log = res.log;
  double worst = 0;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    const Eigen::Vector2d q(log.at(r, log.index("q1")), log.at(r, log.index("q2")));
    const Eigen::Vector2d dq(log.at(r, log.index("dq1")), log.at(r, log.index("dq2")));
    worst = std::max(worst, std::abs(arm.kinetic_energy(q, dq) - T0) / T0);
  }
  EXPECT_LT(worst, 1e-9);
  // The motion is not trivial: the elbow swings far.
  const auto q2 = log.column("q2");
  EXPECT_GT(*std::max_element(q2.begin(), q2.end()) - *std::min_element(q2.begin(), q2.end()), 1.0);
}

TEST(Simulator, Dopri5AgreesWithRk4) {
  const TwoLinkParams p{1.0, 2.0};
  RigidArmPlant plant(std::make_unique<TwoLinkArm>(p), Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(1.0, -1.0));
  SinusoidReference ref({{0, 0}, {0, 0}, {0, 0}, {0, 0}});
  ZeroController zero;
  SimulationConfig a;
  a.duration = 2.0;
  a.substeps = 20;
  SimulationConfig b = a;
  b.integrator = Integrator::Dopri5;
  b.abs_tol = b.rel_tol = 1e-11;
  const auto ra = simulate(plant, ref, zero, a), rb = simulate(plant, ref, zero, b);
  ASSERT_EQ(ra.log.rows(), rb.log.rows());
  const std::size_t last = ra.log.rows() - 1;
  EXPECT_NEAR(ra.log.at(last, ra.log.index("q1")), rb.log.at(last, rb.log.index("q1")), 1e-8);
  EXPECT_NEAR(ra.log.at(last, ra.log.index("q2")), rb.log.at(last, rb.log.index("q2")), 1e-8);
}
