#include "pamctl/model/rigid_arm.hpp"

#include <cmath>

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
  const Eigen::Vector2d dqv(dq[0], dq[1]);
  const Eigen::Vector2d rhs = Eigen::Vector2d(tau[0], tau[1]) - C1(q[1], dq[0], dq[1]) * dqv - G(q[0], q[1]);
  ddq = M(q[1]).inverse() * rhs;  // closed-form 2x2 inverse; M is SPD for P1, P2 > 0
}

void TwoLinkArm::inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept {
  const Eigen::Vector2d dqv(dq[0], dq[1]);
  tau = M(q[1]) * Eigen::Vector2d(ddq[0], ddq[1]) + C1(q[1], dq[0], dq[1]) * dqv + G(q[0], q[1]);
}

double TwoLinkArm::kinetic_energy(CVecRef q, CVecRef dq) const noexcept {
  const Eigen::Vector2d dqv(dq[0], dq[1]);
  return 0.5 * dqv.dot(M(q[1]) * dqv);
}

}  // namespace pamctl
