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
  double a[2];
  accelerations(q[0], q[1], dq[0], dq[1], tau[0], tau[1], a);
  ddq[0] = a[0];
  ddq[1] = a[1];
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
