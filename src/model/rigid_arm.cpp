#include "pamctl/model/rigid_arm.hpp"

#include <cmath>

#include "pamctl/params.hpp"

namespace pamctl {

void TwoLinkArm::mass_matrix(CVecRef q, MatRef M_out) const noexcept { M_out = M(q[1]); }

void TwoLinkArm::coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept { C = C1(q[1], dq[0], dq[1]); }

Eigen::Vector2d TwoLinkArm::G(double q1, double q2) const noexcept {
  if (!p_.gravity) return Eigen::Vector2d::Zero();
  // Point masses at the link tips: m_i g l = P_i g / l.
  const double m1gl = p_.P1 * p_.g / p_.length;
  const double m2gl = p_.P2 * p_.g / p_.length;
  const double c1 = std::cos(q1);
  const double c12 = std::cos(q1 + q2);
  return {(m1gl + m2gl) * c1 + m2gl * c12, m2gl * c12};
}

void TwoLinkArm::gravity(CVecRef q, VecRef G_out) const noexcept { G_out = G(q[0], q[1]); }

void TwoLinkArm::forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept {
  // Hot path of the simulator (4 calls per RK4 step): one sin/cos pair, closed-form 2×2 solve.
  const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double P1 = p_.P1, P2 = p_.P2, h = P2 * s2;
  const double dq1 = dq[0], dq2 = dq[1];
  double r1 = tau[0] + h * dq2 * dq1 + h * (dq1 + dq2) * dq2;  // τ − C1 q̇ (eq 6)
  double r2 = tau[1] - h * dq1 * dq1;
  if (p_.gravity) {
    const Eigen::Vector2d g = G(q[0], q[1]);
    r1 -= g[0];
    r2 -= g[1];
  }
  const double m11 = P1 + 2.0 * P2 + 2.0 * P2 * c2, m12 = P2 * (1.0 + c2), m22 = P2;
  const double det = m11 * m22 - m12 * m12;  // > 0: M is SPD for P1, P2 > 0
  ddq[0] = (m22 * r1 - m12 * r2) / det;
  ddq[1] = (m11 * r2 - m12 * r1) / det;
}

void TwoLinkArm::inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept {
  const Eigen::Vector2d dqv(dq[0], dq[1]);
  tau = M(q[1]) * Eigen::Vector2d(ddq[0], ddq[1]) + C1(q[1], dq[0], dq[1]) * dqv + G(q[0], q[1]);
}

double TwoLinkArm::kinetic_energy(CVecRef q, CVecRef dq) const noexcept {
  const Eigen::Vector2d dqv(dq[0], dq[1]);
  return 0.5 * dqv.dot(M(q[1]) * dqv);
}

void visit_params(ParamVisitor& v, TwoLinkParams& p) {
  v.number({"P1", "kg m^2", "m1 l^2 (eq 41-44)", Range::positive()}, p.P1);
  v.number({"P2", "kg m^2", "m2 l^2 (eq 41-44)", Range::positive()}, p.P2);
  v.number({"length", "m", "link length l (gravity and kinematics only)", Range::positive()}, p.length);
  v.boolean({"gravity", "", "include G(q) (the paper's arm is horizontal: false)"}, p.gravity);
  v.number({"g", "m/s^2", "gravitational acceleration", Range::non_negative()}, p.g);
}

void reference_torque(const RigidArm& arm, CVecRef q, CVecRef dq, CVecRef v, CVecRef a, MatRef M, MatRef C, VecRef g,
                      VecRef tau) noexcept {
  arm.mass_matrix(q, M);
  arm.coriolis_matrix(q, dq, C);
  arm.gravity(q, g);
  tau.noalias() = M * a;
  tau.noalias() += C * v;
  tau += g;
}

}  // namespace pamctl
