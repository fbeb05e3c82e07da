#pragma once
/// @file rigid_arm.hpp
/// Rigid serial manipulators: M(q) q̈ + C1(q, q̇) q̇ + G(q) = τ (paper eq 1, 5, 41).
///
/// `RigidArm` is the abstract model used both as the simulated plant and as the *estimated*
/// model inside model-based controllers (SMC eq 10, computed torque). All methods are const,
/// allocation-free when the outputs are preallocated to size dof(), and noexcept.

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstddef>
#include <memory>

#include "pamctl/types.hpp"

namespace pamctl {

class RigidArm {
 public:
  virtual ~RigidArm() = default;
  [[nodiscard]] virtual std::size_t dof() const noexcept = 0;
  /// Inertia matrix M(q), symmetric positive definite.
  virtual void mass_matrix(CVecRef q, MatRef M) const noexcept = 0;
  /// Coriolis/centrifugal matrix C1(q, q̇) in the factorisation for which Ṁ − 2 C1 is
  /// skew-symmetric (paper eq 6, 15–16).
  virtual void coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept = 0;
  /// Gravity torque G(q) (zero in the paper's horizontal-plane study).
  virtual void gravity(CVecRef q, VecRef G) const noexcept = 0;
  /// q̈ = M⁻¹ (τ − C1 q̇ − G) (paper eq 22).
  virtual void forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept = 0;
  /// τ = M q̈ + C1 q̇ + G.
  virtual void inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept = 0;
  /// Kinetic energy ½ q̇ᵀ M q̇.
  [[nodiscard]] virtual double kinetic_energy(CVecRef q, CVecRef dq) const noexcept = 0;
  [[nodiscard]] virtual std::unique_ptr<RigidArm> clone() const = 0;
};

/// Parameters of the paper's two-link arm (SPEC §2): point masses at the link tips, equal
/// link length l, P1 = m1 l², P2 = m2 l².
struct TwoLinkParams {
  double P1 = 1.0;       ///< m1 l² [kg m²]
  double P2 = 2.0;       ///< m2 l² [kg m²]
  double length = 1.0;   ///< l [m]: only used by gravity and kinematics
  bool gravity = false;  ///< the paper's arm lies in a horizontal plane (G = 0)
  double g = 9.81;       ///< [m/s²], gravity acts along −y of the arm's plane
};

class ParamVisitor;
/// P1, P2, length, gravity, g (params.hpp).
void visit_params(ParamVisitor& v, TwoLinkParams& p);

/// The model part of the sliding-mode laws (SMC eq 10, super-twisting): τ = M(q) a + C1(q, q̇) v
/// + G(q) with v = q̇_r, a = q̈_r (Slotine–Li form). M, C, g are the caller's preallocated
/// workspace; nothing is allocated.
void reference_torque(const RigidArm& arm, CVecRef q, CVecRef dq, CVecRef v, CVecRef a, MatRef M, MatRef C, VecRef g,
                      VecRef tau) noexcept;

/// The paper's 2-link arm in closed form (eq 41–44), with erratum E1 applied:
/// M12 = M21 = P2 (1 + cos q2), not the printed P1 + P2 cos q2.
class TwoLinkArm final : public RigidArm {
 public:
  explicit TwoLinkArm(const TwoLinkParams& p = {}) noexcept : p_(p) {}
  [[nodiscard]] const TwoLinkParams& params() const noexcept { return p_; }

  [[nodiscard]] std::size_t dof() const noexcept override { return 2; }
  void mass_matrix(CVecRef q, MatRef M) const noexcept override;
  void coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept override;
  void gravity(CVecRef q, VecRef G) const noexcept override;
  void forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept override;
  void inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept override;
  [[nodiscard]] double kinetic_energy(CVecRef q, CVecRef dq) const noexcept override;
  [[nodiscard]] std::unique_ptr<RigidArm> clone() const override { return std::make_unique<TwoLinkArm>(*this); }

  // Fixed-size kernels (no virtual dispatch, no allocation) used by the 2-DOF hot paths.
  [[nodiscard]] Eigen::Matrix2d M(double q2) const noexcept {
    const double c2 = std::cos(q2);
    Eigen::Matrix2d m;
    m << p_.P1 + 2.0 * p_.P2 + 2.0 * p_.P2 * c2, p_.P2 * (1.0 + c2), p_.P2 * (1.0 + c2), p_.P2;
    return m;
  }
  [[nodiscard]] Eigen::Matrix2d C1(double q2, double dq1, double dq2) const noexcept {
    const double h = p_.P2 * std::sin(q2);
    Eigen::Matrix2d c;
    c << -h * dq2, -h * (dq1 + dq2), h * dq1, 0.0;
    return c;
  }
  [[nodiscard]] Eigen::Vector2d G(double q1, double q2) const noexcept;
  /// forward_dynamics on plain values: q̈ = M(q)⁻¹ (τ − C1 q̇ − G) in closed form, one sin/cos
  /// pair and the 2 × 2 solve. The plants' hot path (4 calls per RK4 step) calls it directly: no
  /// virtual dispatch and no Eigen::Ref temporaries. forward_dynamics() is this function.
  void accelerations(double q1, double q2, double dq1, double dq2, double tau1, double tau2,
                     double* ddq) const noexcept {
    const double c2 = std::cos(q2), s2 = std::sin(q2);
    const double P1 = p_.P1, P2 = p_.P2, h = P2 * s2;
    double r1 = tau1 + h * dq2 * dq1 + h * (dq1 + dq2) * dq2;  // τ − C1 q̇ (eq 6)
    double r2 = tau2 - h * dq1 * dq1;
    if (p_.gravity) {
      const Eigen::Vector2d g = G(q1, q2);
      r1 -= g[0];
      r2 -= g[1];
    }
    const double m11 = P1 + 2.0 * P2 + 2.0 * P2 * c2, m12 = P2 * (1.0 + c2), m22 = P2;
    const double det = m11 * m22 - m12 * m12;  // > 0: M is SPD for P1, P2 > 0
    ddq[0] = (m22 * r1 - m12 * r2) / det;
    ddq[1] = (m11 * r2 - m12 * r1) / det;
  }
  /// τ = M(q) a + C1(q, q̇) v (+ G(q) when the arm has gravity) in closed form: one sin/cos pair,
  /// no virtual dispatch, no temporaries (the model part of SMC eq 10 with a = q̈_r, v = q̇_r;
  /// inverse dynamics with a = q̈, v = q̇). Same operations as M(q2) * a + C1(q2, dq1, dq2) * v.
  [[nodiscard]] Eigen::Vector2d mass_coriolis_product(double q1, double q2, double dq1, double dq2, double a1,
                                                      double a2, double v1, double v2) const noexcept {
    const double c2 = std::cos(q2), s2 = std::sin(q2);
    const double P1 = p_.P1, P2 = p_.P2, h = P2 * s2;
    const double m11 = P1 + 2.0 * P2 + 2.0 * P2 * c2, m12 = P2 * (1.0 + c2), m22 = P2;
    const double c11 = -h * dq2, c12 = -h * (dq1 + dq2), c21 = h * dq1;
    Eigen::Vector2d t(m11 * a1 + m12 * a2 + (c11 * v1 + c12 * v2), m12 * a1 + m22 * a2 + c21 * v1);
    if (p_.gravity) t += G(q1, q2);
    return t;
  }

 private:
  TwoLinkParams p_;
};

}  // namespace pamctl
