// The n-link planar arm (model/serial_arm.hpp) against KDL and against the paper's closed-form
// two-link arm, and its physics invariants (paper eq 1, 6, 14-16).
//
// Tolerance rule for comparisons with an independent implementation: for a result x and a
// reference y, max_i |x_i − y_i| ≤ tol · max(1, max_i |y_i|), i.e. absolute near zero and
// relative to the magnitude of the reference otherwise (tol = 1e-9 against KDL, 1e-12 against
// the closed form).
//
// KDL conventions matched here (orocos-kdl 1.5.1):
//  * a Segment's RigidBodyInertia is expressed in the segment's TIP frame (after f_tip), not at
//    the joint: a COM at distance r from joint i is KDL::Vector(r − l, 0, 0), not (r, 0, 0)
//    (SerialArmKdl.SegmentInertiaIsExpressedInTheTipFrame pins this down);
//  * RigidBodyInertia(m, c, Ic) takes the rotational inertia about the COM and the COM vector;
//  * ChainDynParam's gravity argument is the gravitational acceleration, (0, −g, 0) for gravity
//    along −y, and JntToGravity returns the holding torque G of M q̈ + C q̇ + G = τ;
//  * JntToCoriolis returns the vector C(q, q̇) q̇, not the matrix.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/model/serial_arm.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double scale(const Eigen::Ref<const MatrixXd>& ref) { return std::max(1.0, ref.cwiseAbs().maxCoeff()); }
double max_diff(const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

/// Random arm: l in [0.2, 1.5], m in [0.1, 5] (10 % of links massless), r in [0, l] (10 % at the
/// joint, 10 % at the tip), I in [0.01, 0.5] (10 % zero, when m r² > 0).
SerialArmParams random_params(std::size_t n, std::mt19937& rng, bool gravity) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  SerialArmParams p;
  p.gravity = gravity;
  p.g = 9.81 * (0.5 + U(rng));
  for (std::size_t i = 0; i < n; ++i) {
    SerialLink L;
    L.length = 0.2 + 1.3 * U(rng);
    L.mass = U(rng) < 0.1 ? 0.0 : 0.1 + 4.9 * U(rng);
    const double pick = U(rng);
    L.com = pick < 0.1 ? 0.0 : (pick < 0.2 ? L.length : L.length * U(rng));
    L.inertia = 0.01 + 0.49 * U(rng);
    if (U(rng) < 0.1 && L.mass * *L.com * *L.com > 0.0) L.inertia = 0.0;
    p.links.push_back(L);
  }
  return p;
}

VectorXd random_vector(std::size_t n, std::mt19937& rng, double a) {
  std::uniform_real_distribution<double> U(-a, a);
  VectorXd v(static_cast<Eigen::Index>(n));
  for (auto& x : v) x = U(rng);
  return v;
}

/// The same arm as a KDL chain, with its dynamics solvers (which keep references to the chain).
class KdlArm {
 public:
  explicit KdlArm(const SerialArmParams& p) {
    for (const auto& L : p.links) {
      const double r = L.com_or_tip();
      // RigidBodyInertia is expressed in the segment's tip frame: the COM is r − l along x from it.
      chain_.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(L.length, 0, 0)),
                                     KDL::RigidBodyInertia(L.mass, KDL::Vector(r - L.length, 0, 0),
                                                           KDL::RotationalInertia(0, 0, L.inertia, 0, 0, 0))));
    }
    const KDL::Vector grav(0, p.gravity ? -p.g : 0.0, 0);
    dyn_ = std::make_unique<KDL::ChainDynParam>(chain_, grav);
    id_ = std::make_unique<KDL::ChainIdSolver_RNE>(chain_, grav);
    fd_ = std::make_unique<KDL::ChainFdSolver_RNE>(chain_, grav);
    n_ = chain_.getNrOfJoints();
  }
  KdlArm(const KdlArm&) = delete;
  KdlArm& operator=(const KdlArm&) = delete;

  MatrixXd M(const VectorXd& q) {
    KDL::JntSpaceInertiaMatrix H(n_);
    EXPECT_GE(dyn_->JntToMass(jnt(q), H), 0);
    return H.data;
  }
  VectorXd Cdq(const VectorXd& q, const VectorXd& dq) {
    KDL::JntArray c(n_);
    EXPECT_GE(dyn_->JntToCoriolis(jnt(q), jnt(dq), c), 0);
    return c.data;
  }
  VectorXd G(const VectorXd& q) {
    KDL::JntArray g(n_);
    EXPECT_GE(dyn_->JntToGravity(jnt(q), g), 0);
    return g.data;
  }
  VectorXd inverse(const VectorXd& q, const VectorXd& dq, const VectorXd& ddq) {
    KDL::JntArray tau(n_);
    const KDL::Wrenches f(n_, KDL::Wrench::Zero());
    EXPECT_GE(id_->CartToJnt(jnt(q), jnt(dq), jnt(ddq), f, tau), 0);
    return tau.data;
  }
  VectorXd forward(const VectorXd& q, const VectorXd& dq, const VectorXd& tau) {
    KDL::JntArray ddq(n_);
    const KDL::Wrenches f(n_, KDL::Wrench::Zero());
    EXPECT_GE(fd_->CartToJnt(jnt(q), jnt(dq), jnt(tau), f, ddq), 0);
    return ddq.data;
  }

 private:
  static KDL::JntArray jnt(const VectorXd& v) {
    KDL::JntArray a(static_cast<unsigned int>(v.size()));
    a.data = v;
    return a;
  }
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainDynParam> dyn_;
  std::unique_ptr<KDL::ChainIdSolver_RNE> id_;
  std::unique_ptr<KDL::ChainFdSolver_RNE> fd_;
  unsigned int n_ = 0;
};

/// Compares M, C1 q̇ (from the matrix and from coriolis_vector), G, inverse and forward dynamics
/// with KDL on `arms` random arms × `states` random states each.
void compare_with_kdl(std::size_t n, int arms, int states, unsigned seed) {
  constexpr double kTol = 1e-9;
  std::mt19937 rng(seed);
  int checked = 0;
  for (int a = 0; a < arms; ++a) {
    const SerialArmParams p = random_params(n, rng, /*gravity=*/a % 4 != 3);
    const SerialArm arm(p);
    KdlArm kdl(p);
    const auto N = static_cast<Eigen::Index>(n);
    MatrixXd M(N, N), C(N, N);
    VectorXd G(N), c(N), tau(N), ddq_out(N);
    for (int s = 0; s < states; ++s, ++checked) {
      const VectorXd q = random_vector(n, rng, M_PI), dq = random_vector(n, rng, 3.0);
      const VectorXd ddq = random_vector(n, rng, 5.0);
      SCOPED_TRACE("n = " + std::to_string(n) + ", arm " + std::to_string(a) + ", state " + std::to_string(s));

      arm.mass_matrix(q, M);
      const MatrixXd Mk = kdl.M(q);
      EXPECT_LE(max_diff(M, Mk), kTol * scale(Mk));

      arm.coriolis_matrix(q, dq, C);
      arm.coriolis_vector(q, dq, c);
      const VectorXd ck = kdl.Cdq(q, dq);
      EXPECT_LE(max_diff(C * dq, ck), kTol * scale(ck));
      EXPECT_LE(max_diff(c, ck), kTol * scale(ck));

      arm.gravity(q, G);
      const VectorXd Gk = kdl.G(q);
      EXPECT_LE(max_diff(G, Gk), kTol * scale(Gk));

      arm.inverse_dynamics(q, dq, ddq, tau);
      const VectorXd tauk = kdl.inverse(q, dq, ddq);
      EXPECT_LE(max_diff(tau, tauk), kTol * scale(tauk));

      arm.forward_dynamics(q, dq, tauk, ddq_out);
      const VectorXd ddqk = kdl.forward(q, dq, tauk);
      // Both are Cholesky-type solves: their difference is ~ ε cond(M), far below kTol here
      // (cond(M) ≤ ~1e4 for these arms).
      const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
      const double cond = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
      EXPECT_LE(max_diff(ddq_out, ddqk), kTol * scale(ddqk)) << "cond(M) = " << cond;
      EXPECT_LE(max_diff(ddq_out, ddq), kTol * scale(ddq)) << "cond(M) = " << cond;
    }
  }
  EXPECT_GE(checked, 100);
}

/// Zero torque: the free (or falling) arm.
class FreeSwingController final : public Controller {
 public:
  explicit FreeSwingController(std::size_t n) : Controller(VectorXd::Ones(static_cast<Eigen::Index>(n))) {}
  std::string_view name() const noexcept override { return "free-swing"; }
  void reset(const Measurement&, const ReferenceSample&) override {}
  ControlStatus update(double, double, const Measurement&, const ReferenceSample&, VecRef u) noexcept override {
    u.setZero();
    return ControlStatus::Ok;
  }
};

struct EnergyRun {
  double worst_relative_drift = 0.0;  ///< max |E(t) − E(0)| / energy scale
  double q_last_range = 0.0;          ///< range swept by the last joint [rad]
};

/// Integrates the free arm (τ = 0) with RK4 and tracks E = T + U.
EnergyRun free_run(const SerialArmParams& p, const VectorXd& q0, const VectorXd& dq0, double duration, int substeps) {
  const std::size_t n = p.links.size();
  RigidArmPlant plant(std::make_unique<SerialArm>(p), q0, dq0);
  const std::vector<double> zeros(n, 0.0);
  SinusoidReference ref({zeros, zeros, zeros, zeros});
  FreeSwingController ctrl(n);
  SimulationConfig cfg;
  cfg.duration = duration;
  cfg.period = 1e-3;
  cfg.substeps = substeps;
  cfg.error_limit = 1e9;  // the free arm swings far from the (zero) reference
  const auto res = simulate(plant, ref, ctrl, cfg);
  EXPECT_FALSE(res.aborted) << res.abort_reason;
  const SerialArm arm(p);
  const auto energy = [&](const VectorXd& q, const VectorXd& dq) {
    return arm.kinetic_energy(q, dq) + arm.potential_energy(q);
  };
  // Scale: the initial kinetic energy plus the largest potential-energy swing possible, m g Σ l.
  double reach = 0.0, mass = 0.0;
  for (const auto& L : p.links) reach += L.length, mass += L.mass;
  const double escale = arm.kinetic_energy(q0, dq0) + (p.gravity ? mass * p.g * reach : 0.0);
  const double E0 = energy(q0, dq0);
  const auto& log = res.log;
  EnergyRun out;
  double lo = 1e300, hi = -1e300;
  VectorXd q(static_cast<Eigen::Index>(n)), dq(static_cast<Eigen::Index>(n));
  for (std::size_t r = 0; r < log.rows(); ++r) {
    for (std::size_t i = 0; i < n; ++i) {
      q[idx(i)] = log.at(r, log.index("q" + std::to_string(i + 1)));
      dq[idx(i)] = log.at(r, log.index("dq" + std::to_string(i + 1)));
    }
    out.worst_relative_drift = std::max(out.worst_relative_drift, std::abs(energy(q, dq) - E0) / escale);
    lo = std::min(lo, q[idx(n - 1)]);
    hi = std::max(hi, q[idx(n - 1)]);
  }
  out.q_last_range = hi - lo;
  return out;
}

/// "what()" of the exception thrown by constructing the arm, "" when none is thrown.
std::string construction_error(const SerialArmParams& p) {
  try {
    const SerialArm arm(p);
    (void)arm;
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

SerialArmParams three_links() {
  SerialArmParams p;
  p.links = {SerialLink{1.0, 1.0, 0.5, 0.1}, SerialLink{0.8, 2.0, 0.4, 0.05}, SerialLink{0.5, 0.5, {}, 0.0}};
  return p;
}

}  // namespace

// ---- against KDL ---------------------------------------------------------------------------

TEST(SerialArmKdl, SegmentInertiaIsExpressedInTheTipFrame) {
  // One link, point mass m at distance r from the joint: H = m r², G = m g r cos q. KDL gives
  // this only with the COM vector (r − l, 0, 0); (r, 0, 0) would put the mass at l + r.
  SerialArmParams p;
  p.links = {SerialLink{1.0, 2.0, 0.25, 0.0}};
  p.gravity = true;
  KdlArm kdl(p);
  const VectorXd q = VectorXd::Constant(1, 0.3);
  EXPECT_NEAR(kdl.M(q)(0, 0), 2.0 * 0.25 * 0.25, 1e-14);
  EXPECT_NEAR(kdl.G(q)[0], 2.0 * 9.81 * 0.25 * std::cos(0.3), 1e-13);  // holding torque, (0, −g, 0) input
  const SerialArm arm(p);
  MatrixXd M(1, 1);
  VectorXd G(1);
  arm.mass_matrix(q, M);
  arm.gravity(q, G);
  EXPECT_NEAR(M(0, 0), 2.0 * 0.25 * 0.25, 1e-15);
  EXPECT_NEAR(G[0], 2.0 * 9.81 * 0.25 * std::cos(0.3), 1e-14);
}

TEST(SerialArmKdl, OneLinkMatches) { compare_with_kdl(1, 10, 10, 11); }
TEST(SerialArmKdl, TwoLinksMatchAt200RandomStates) { compare_with_kdl(2, 25, 8, 21); }
TEST(SerialArmKdl, ThreeLinksMatchAt200RandomStates) { compare_with_kdl(3, 25, 8, 31); }
TEST(SerialArmKdl, SixLinksMatchAt200RandomStates) { compare_with_kdl(6, 25, 8, 61); }

// ---- against the paper's closed form -------------------------------------------------------

TEST(SerialArmTwoLink, FromTwoLinkEqualsClosedFormAndKdl) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<TwoLinkParams> cases{{1.0, 2.0, 1.0, false, 9.81}, {1.0, 2.0, 1.0, true, 9.81}};
  for (int k = 0; k < 6; ++k)
    cases.push_back({0.2 + 3.0 * U(rng), 0.2 + 3.0 * U(rng), 0.3 + 1.5 * U(rng), k % 2 == 0, 5.0 + 10.0 * U(rng)});
  for (const auto& tp : cases) {
    const TwoLinkArm closed(tp);
    const SerialArmParams sp = SerialArmParams::from_two_link(tp);
    ASSERT_EQ(sp.links.size(), 2u);
    for (const auto& L : sp.links) {
      EXPECT_DOUBLE_EQ(L.length, tp.length);
      EXPECT_DOUBLE_EQ(L.com_or_tip(), tp.length);
      EXPECT_DOUBLE_EQ(L.inertia, 0.0);
    }
    EXPECT_DOUBLE_EQ(sp.links[0].mass * tp.length * tp.length, tp.P1);
    EXPECT_DOUBLE_EQ(sp.links[1].mass * tp.length * tp.length, tp.P2);
    EXPECT_EQ(sp.gravity, tp.gravity);
    const SerialArm arm(sp);
    KdlArm kdl(sp);
    MatrixXd M(2, 2), Mc(2, 2), C(2, 2), Cc(2, 2);
    VectorXd G(2), Gc(2), ddq(2), ddqc(2), tau(2), tauc(2);
    for (int s = 0; s < 100; ++s) {
      const VectorXd q = random_vector(2, rng, 2.0 * M_PI), dq = random_vector(2, rng, 3.0);
      const VectorXd ddq_in = random_vector(2, rng, 5.0), tau_in = random_vector(2, rng, 10.0);
      SCOPED_TRACE("P1 = " + std::to_string(tp.P1) + ", gravity " + std::to_string(tp.gravity));
      arm.mass_matrix(q, M);
      closed.mass_matrix(q, Mc);
      EXPECT_LE(max_diff(M, Mc), 1e-12 * scale(Mc));
      arm.coriolis_matrix(q, dq, C);
      closed.coriolis_matrix(q, dq, Cc);
      EXPECT_LE(max_diff(C, Cc), 1e-12 * scale(Cc));  // the same matrix, not only the same C q̇
      arm.gravity(q, G);
      closed.gravity(q, Gc);
      EXPECT_LE(max_diff(G, Gc), 1e-12 * scale(Gc));
      if (!tp.gravity) {
        EXPECT_EQ(G.cwiseAbs().maxCoeff(), 0.0);
      }
      arm.forward_dynamics(q, dq, tau_in, ddq);
      closed.forward_dynamics(q, dq, tau_in, ddqc);
      EXPECT_LE(max_diff(ddq, ddqc), 1e-10 * scale(ddqc));  // through two different 2×2 solves
      arm.inverse_dynamics(q, dq, ddq_in, tau);
      closed.inverse_dynamics(q, dq, ddq_in, tauc);
      EXPECT_LE(max_diff(tau, tauc), 1e-12 * scale(tauc));
      EXPECT_NEAR(arm.kinetic_energy(q, dq), closed.kinetic_energy(q, dq),
                  1e-12 * std::max(1.0, closed.kinetic_energy(q, dq)));

      const MatrixXd Mk = kdl.M(q);
      const VectorXd ck = kdl.Cdq(q, dq), Gk = kdl.G(q);
      EXPECT_LE(max_diff(Mc, Mk), 1e-9 * scale(Mk));
      EXPECT_LE(max_diff(Cc * dq, ck), 1e-9 * scale(ck));
      EXPECT_LE(max_diff(Gc, Gk), 1e-9 * scale(Gk));
    }
  }
}

// ---- physics invariants --------------------------------------------------------------------

TEST(SerialArmPhysics, AnalyticMassMatrixDerivativeMatchesCentralDifference) {
  std::mt19937 rng(17);
  for (std::size_t n : {2u, 3u, 6u}) {
    for (int a = 0; a < 10; ++a) {
      const SerialArm arm(random_params(n, rng, false));
      const auto N = static_cast<Eigen::Index>(n);
      MatrixXd dM(N, N), Mp(N, N), Mm(N, N);
      const VectorXd q = random_vector(n, rng, M_PI);
      for (std::size_t p = 0; p < n; ++p) {
        const double h = 1e-6;
        VectorXd qp = q, qm = q;
        qp[idx(p)] += h;
        qm[idx(p)] -= h;
        arm.mass_matrix(qp, Mp);
        arm.mass_matrix(qm, Mm);
        arm.mass_matrix_derivative(q, p, dM);
        const MatrixXd fd = (Mp - Mm) / (2.0 * h);
        // Central difference: O(h²) truncation plus ~ε |M| / h rounding.
        EXPECT_LE(max_diff(dM, fd), 1e-7 * scale(Mp)) << "n = " << n << ", p = " << p;
        EXPECT_EQ(max_diff(dM, dM.transpose()), 0.0);
        // M does not depend on q_1 (rotating the whole arm): the first slice is exactly zero.
        if (p == 0) {
          EXPECT_EQ(dM.cwiseAbs().maxCoeff(), 0.0);
        }
      }
    }
  }
}

TEST(SerialArmPhysics, MdotMinusTwoCIsSkewSymmetric) {
  std::mt19937 rng(23);
  for (std::size_t n : {3u, 6u}) {
    for (int trial = 0; trial < 100; ++trial) {
      const SerialArm arm(random_params(n, rng, trial % 2 == 0));
      const auto N = static_cast<Eigen::Index>(n);
      const VectorXd q = random_vector(n, rng, M_PI), dq = random_vector(n, rng, 3.0);
      MatrixXd Mp(N, N), Mm(N, N), C(N, N), dM(N, N);
      // Ṁ by central difference along the motion: d/dt M(q + t q̇) at t = 0.
      const double h = 1e-6;
      arm.mass_matrix(q + h * dq, Mp);
      arm.mass_matrix(q - h * dq, Mm);
      const MatrixXd Mdot_fd = (Mp - Mm) / (2.0 * h);
      arm.coriolis_matrix(q, dq, C);
      // FD error: O(h² |q̇|³ |M'''|) + ε |M| / h ≈ 1e-10 |M|; allow 1e-7 relative to |M| |q̇|.
      const double fd_tol = 1e-7 * scale(Mp) * std::max(1.0, dq.cwiseAbs().maxCoeff());
      const MatrixXd N_fd = Mdot_fd - 2.0 * C;
      EXPECT_LE((N_fd + N_fd.transpose()).cwiseAbs().maxCoeff(), fd_tol) << "n = " << n;
      // With the analytic Ṁ = Σ_p ∂M/∂q_p q̇_p the property holds to rounding.
      MatrixXd Mdot = MatrixXd::Zero(N, N);
      for (std::size_t p = 0; p < n; ++p) {
        arm.mass_matrix_derivative(q, p, dM);
        Mdot += dq[idx(p)] * dM;
      }
      EXPECT_LE(max_diff(Mdot, Mdot_fd), fd_tol);
      const MatrixXd Na = Mdot - 2.0 * C;
      EXPECT_LE((Na + Na.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale(Mdot));
      const VectorXd s = random_vector(n, rng, 1.0);
      EXPECT_NEAR(s.dot(Na * s), 0.0, 1e-12 * scale(Mdot) * static_cast<double>(n * n));  // eq 16
      // And C1 is not just any skew factorisation: it is the Christoffel one, C1 q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q.
      VectorXd grad(N);
      for (std::size_t k = 0; k < n; ++k) {
        arm.mass_matrix_derivative(q, k, dM);
        grad[idx(k)] = dq.dot(dM * dq);
      }
      EXPECT_LE(max_diff(C * dq, Mdot * dq - 0.5 * grad), 1e-12 * scale(Mdot * dq));
    }
  }
}

TEST(SerialArmPhysics, MassMatrixSymmetricPositiveDefinite) {
  std::mt19937 rng(29);
  for (std::size_t n : {1u, 2u, 3u, 6u}) {
    for (int trial = 0; trial < 100; ++trial) {
      const SerialArm arm(random_params(n, rng, false));
      const auto N = static_cast<Eigen::Index>(n);
      MatrixXd M(N, N);
      const VectorXd q = random_vector(n, rng, M_PI);
      arm.mass_matrix(q, M);
      EXPECT_EQ(max_diff(M, M.transpose()), 0.0);
      const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "n = " << n;
      // Kinetic energy from the link velocities equals ½ q̇ᵀ M q̇.
      const VectorXd dq = random_vector(n, rng, 3.0);
      const double T = 0.5 * dq.dot(M * dq);
      EXPECT_NEAR(arm.kinetic_energy(q, dq), T, 1e-12 * std::max(1.0, T));
      EXPECT_GT(arm.kinetic_energy(q, dq), 0.0);
    }
  }
  // A massless link with rotational inertia, a COM at the joint: still SPD (validation's rule).
  SerialArmParams p;
  p.links = {SerialLink{1.0, 0.0, {}, 0.2}, SerialLink{1.0, 1.0, 0.0, 0.1}, SerialLink{1.0, 1.0, {}, 0.0}};
  const SerialArm arm(p);
  MatrixXd M(3, 3);
  arm.mass_matrix(VectorXd::Zero(3), M);  // stretched out: the configuration where point masses lose rank
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
}

TEST(SerialArmPhysics, GravityIsThePotentialGradient) {
  std::mt19937 rng(31);
  for (std::size_t n : {2u, 3u, 6u}) {
    for (int trial = 0; trial < 20; ++trial) {
      const SerialArm arm(random_params(n, rng, true));
      const VectorXd q = random_vector(n, rng, M_PI);
      VectorXd G(static_cast<Eigen::Index>(n));
      arm.gravity(q, G);
      for (std::size_t k = 0; k < n; ++k) {
        const double h = 1e-6;
        VectorXd qp = q, qm = q;
        qp[idx(k)] += h;
        qm[idx(k)] -= h;
        const double fd = (arm.potential_energy(qp) - arm.potential_energy(qm)) / (2.0 * h);
        EXPECT_NEAR(G[idx(k)], fd, 1e-6 * scale(G));
      }
    }
  }
  // Disabled gravity: G = 0 and U = 0 whatever g is.
  SerialArmParams p = three_links();
  p.gravity = false;
  p.g = 20.0;
  const SerialArm flat(p);
  VectorXd G(3);
  flat.gravity(VectorXd::Constant(3, 0.4), G);
  EXPECT_EQ(G.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(flat.potential_energy(VectorXd::Constant(3, 0.4)), 0.0);
}

TEST(SerialArmPhysics, InverseAndForwardDynamicsAreConsistent) {
  std::mt19937 rng(37);
  for (std::size_t n : {1u, 2u, 3u, 6u}) {
    for (int trial = 0; trial < 100; ++trial) {
      const SerialArm arm(random_params(n, rng, true));
      const auto N = static_cast<Eigen::Index>(n);
      const VectorXd q = random_vector(n, rng, M_PI), dq = random_vector(n, rng, 3.0);
      const VectorXd ddq = random_vector(n, rng, 5.0);
      VectorXd tau(N), ddq2(N), tau2(N);
      arm.inverse_dynamics(q, dq, ddq, tau);
      arm.forward_dynamics(q, dq, tau, ddq2);
      MatrixXd M(N, N);
      arm.mass_matrix(q, M);
      const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
      const double cond = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
      EXPECT_LE(max_diff(ddq2, ddq), 1e-13 * std::max(1.0, cond) * scale(ddq)) << "cond(M) = " << cond;
      arm.inverse_dynamics(q, dq, ddq2, tau2);
      EXPECT_LE(max_diff(tau2, tau), 1e-12 * scale(tau));
    }
  }
}

TEST(SerialArmPhysics, KineticEnergyConservedWithZeroTorqueAndNoGravity) {
  for (std::size_t n : {3u, 6u}) {
    SerialArmParams p = three_links();
    if (n == 6)
      for (int i = 0; i < 3; ++i) p.links.push_back(SerialLink{0.4, 0.3 + 0.1 * i, 0.2, 0.01});
    p.gravity = false;
    const auto N = static_cast<Eigen::Index>(n);
    const VectorXd q0 = VectorXd::LinSpaced(N, 0.3, -0.5), dq0 = VectorXd::LinSpaced(N, 1.5, -2.0);
    const EnergyRun r = free_run(p, q0, dq0, 3.0, 10);  // RK4 h = 1e-4 s
    EXPECT_LT(r.worst_relative_drift, 1e-9) << "n = " << n;
    EXPECT_GT(r.q_last_range, 1.0) << "n = " << n;  // the motion is not trivial
  }
}

TEST(SerialArmPhysics, TotalEnergyConservedWithGravity) {
  for (std::size_t n : {3u, 6u}) {
    SerialArmParams p = three_links();
    if (n == 6)
      for (int i = 0; i < 3; ++i) p.links.push_back(SerialLink{0.4, 0.3 + 0.1 * i, 0.2, 0.01});
    p.gravity = true;
    const auto N = static_cast<Eigen::Index>(n);
    const VectorXd q0 = VectorXd::LinSpaced(N, 0.8, 0.1), dq0 = VectorXd::Zero(N);  // released from rest
    // The falling 6-link arm whips (joint speeds of tens of rad/s): RK4 h = 5e-5 s keeps the
    // O(h⁴) drift ~ 5e-11.
    const EnergyRun r = free_run(p, q0, dq0, 2.0, 20);
    EXPECT_LT(r.worst_relative_drift, 1e-9) << "n = " << n;
    EXPECT_GT(r.q_last_range, 1.0) << "n = " << n;
  }
}

// ---- real-time contract ----------------------------------------------------------------------

TEST(SerialArmRealTime, NoAllocationAfterConstruction) {
  // The counter sees operator new (std containers, smart pointers, std::function, strings).
  // Eigen's own heap temporaries go through std::malloc and are invisible to it; the
  // implementation therefore uses only preallocated members, noalias() products and
  // coefficient-wise expressions.
  std::mt19937 rng(41);
  for (std::size_t n : {2u, 6u}) {
    const SerialArm arm(random_params(n, rng, true));
    RigidArmPlant plant(arm.clone(), VectorXd::Zero(static_cast<Eigen::Index>(n)),
                        VectorXd::Zero(static_cast<Eigen::Index>(n)));
    const auto N = static_cast<Eigen::Index>(n);
    const VectorXd q = random_vector(n, rng, M_PI), dq = random_vector(n, rng, 3.0), tau = random_vector(n, rng, 5.0);
    MatrixXd M(N, N), C(N, N), dM(N, N);
    VectorXd G(N), ddq(N), t2(N), c(N);
    std::vector<double> x(2 * n, 0.1), dx(2 * n), u(n, 0.5);
    double T = 0.0;
    {
      pamctl::testing::AllocationCounter counter;
      for (int k = 0; k < 100; ++k) {
        arm.forward_dynamics(q, dq, tau, ddq);
        arm.mass_matrix(q, M);
        arm.coriolis_matrix(q, dq, C);
        arm.coriolis_vector(q, dq, c);
        arm.gravity(q, G);
        arm.inverse_dynamics(q, dq, ddq, t2);
        arm.mass_matrix_derivative(q, n - 1, dM);
        T += arm.kinetic_energy(q, dq) + arm.potential_energy(q);
        plant.derivative(0.0, x, u, dx);
      }
      EXPECT_EQ(counter.count(), 0u) << "n = " << n;
    }
    EXPECT_TRUE(ddq.allFinite() && M.allFinite() && C.allFinite() && G.allFinite() && std::isfinite(T));
    EXPECT_LE(max_diff(t2, tau), 1e-9 * scale(tau));  // the calls did real work
  }
}

TEST(SerialArmRealTime, CloneHasItsOwnWorkBuffers) {
  const SerialArm a(three_links());
  const auto b = a.clone();
  ASSERT_EQ(b->dof(), 3u);
  const VectorXd q1 = VectorXd::Constant(3, 0.2), q2 = VectorXd::Constant(3, -1.1), dq = VectorXd::Constant(3, 0.7);
  MatrixXd Ma(3, 3), Mb(3, 3), Ma2(3, 3);
  a.mass_matrix(q1, Ma);
  b->mass_matrix(q2, Mb);  // must not disturb a
  a.mass_matrix(q1, Ma2);
  EXPECT_EQ(max_diff(Ma, Ma2), 0.0);
  MatrixXd Mb2(3, 3);
  a.mass_matrix(q2, Mb2);
  EXPECT_EQ(max_diff(Mb, Mb2), 0.0);
  EXPECT_GT(max_diff(Ma, Mb), 1e-3);
  EXPECT_EQ(a.kinetic_energy(q1, dq), b->kinetic_energy(q1, dq));
}

// ---- parameters --------------------------------------------------------------------------------

TEST(SerialArmParams, DefaultComIsTheTipAndIsResolved) {
  SerialArmParams p;
  p.links = {SerialLink{0.7, 1.0, {}, 0.0}, SerialLink{0.3, 1.0, 0.1, 0.0}};
  const SerialArm arm(p);
  ASSERT_TRUE(arm.params().links[0].com.has_value());
  EXPECT_DOUBLE_EQ(*arm.params().links[0].com, 0.7);
  EXPECT_DOUBLE_EQ(*arm.params().links[1].com, 0.1);
  EXPECT_FALSE(arm.params().gravity);  // the paper's horizontal arm, as TwoLinkParams
  EXPECT_EQ(arm.dof(), 2u);
}

TEST(SerialArmParams, BadParametersThrowNamingTheLinkAndField) {
  const auto expect_error = [](const SerialArmParams& p, const std::string& what) {
    const std::string msg = construction_error(p);
    EXPECT_NE(msg.find(what), std::string::npos) << "expected '" << what << "' in '" << msg << "'";
  };
  SerialArmParams empty;
  expect_error(empty, "links is empty");

  const auto with = [](auto edit) {
    SerialArmParams p = three_links();
    edit(p);
    return p;
  };
  expect_error(with([](SerialArmParams& p) { p.links[1].length = 0.0; }), "links[1].length");
  expect_error(with([](SerialArmParams& p) { p.links[0].length = -1.0; }), "links[0].length");
  expect_error(with([](SerialArmParams& p) { p.links[2].length = std::nan(""); }), "links[2].length");
  expect_error(with([](SerialArmParams& p) { p.links[1].mass = -0.1; }), "links[1].mass");
  expect_error(with([](SerialArmParams& p) { p.links[2].mass = INFINITY; }), "links[2].mass");
  expect_error(with([](SerialArmParams& p) { p.links[0].com = 1.5; }), "links[0].com");  // > l = 1
  expect_error(with([](SerialArmParams& p) { p.links[1].com = -0.01; }), "links[1].com");
  expect_error(with([](SerialArmParams& p) { p.links[2].inertia = -1e-3; }), "links[2].inertia");
  expect_error(with([](SerialArmParams& p) { p.links[1].mass = 0.0, p.links[1].inertia = 0.0; }),
               "links[1].mass * com^2 + inertia");
  expect_error(with([](SerialArmParams& p) { p.links[0].com = 0.0, p.links[0].inertia = 0.0; }),
               "links[0].mass * com^2 + inertia");
  expect_error(with([](SerialArmParams& p) { p.g = -9.81; }), "g = -9.81");
  expect_error(with([](SerialArmParams& p) { p.g = std::nan(""); }), "g = ");
  // from_two_link with P1 = 0 gives a massless point at the first tip: rejected.
  expect_error(SerialArmParams::from_two_link({0.0, 2.0, 1.0, false, 9.81}), "links[0].mass * com^2 + inertia");
  expect_error(SerialArmParams::from_two_link({1.0, 2.0, 0.0, false, 9.81}), "links[0].length");
  // Boundary values are fine.
  EXPECT_EQ(construction_error(with([](SerialArmParams& p) { p.links[0].com = 0.0, p.links[0].mass = 0.0; })), "");
  EXPECT_EQ(construction_error(with([](SerialArmParams& p) { p.links[1].com = p.links[1].length; })), "");
  EXPECT_EQ(construction_error(with([](SerialArmParams& p) { p.g = 0.0, p.gravity = true; })), "");
  EXPECT_THROW(SerialArm(SerialArmParams{}), std::invalid_argument);
}
