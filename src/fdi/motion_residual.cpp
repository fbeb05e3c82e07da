#include "pamctl/fdi/motion_residual.hpp"

#include <cmath>
#include <stdexcept>

namespace pamctl::fdi {

MotionResidual::MotionResidual(const RigidArm& arm, const MotionResidualParams& p)
    : arm_(arm.clone()), p_(p), momentum_(arm, p.momentum_gain) {
  if (!(p.alpha > 0.0 && p.alpha <= 1.0) || !(p.beta >= 0.0 && p.beta < 2.0))
    throw std::invalid_argument("MotionResidual: alpha must be in (0, 1], beta in [0, 2)");
  const auto n = static_cast<Eigen::Index>(arm.dof());
  qh_ = vh_ = a_ = tau_ = nu_ = e_ = a0_ = ak_ = zero_ = Eigen::VectorXd::Zero(n);
  sens_ = Eigen::MatrixXd::Zero(n, n);
}

double MotionResidual::sigma_factor() const noexcept {
  // The one-step innovation of the α tracker on a constant: Var ν = σ² (1 + α / (2 − α)).
  return std::sqrt(1.0 + p_.alpha / (2.0 - p_.alpha));
}

void MotionResidual::reset(CVecRef q, CVecRef dq) noexcept {
  momentum_.reset(q, dq);
  qh_ = q;
  vh_ = dq;
  nu_.setZero();
}

bool MotionResidual::update(CVecRef q, CVecRef dq, CVecRef tau_hat, double dt) noexcept {
  nu_.setZero();
  if (!q.allFinite() || !dq.allFinite() || !tau_hat.allFinite() || !(dt > 0.0)) return false;
  tau_ = tau_hat + momentum_.residual();  // the residual of the last sample: the slow model error
  arm_->forward_dynamics(qh_, vh_, tau_, a_);
  qh_ += dt * vh_ + (0.5 * dt * dt) * a_;
  vh_ += dt * a_;
  nu_ = q - qh_;
  qh_ += p_.alpha * nu_;
  vh_ += (p_.beta / dt) * nu_;
  // |M⁻¹| column by column from the forward dynamics at rest: a torque error on joint k also
  // accelerates the other joints.
  const double gain = p_.beta > 0.0 ? dt * dt / p_.beta : dt * dt;
  arm_->forward_dynamics(qh_, zero_, zero_, a0_);
  for (Eigen::Index k = 0; k < e_.size(); ++k) {
    e_.setZero();
    e_[k] = 1.0;
    arm_->forward_dynamics(qh_, zero_, e_, ak_);
    sens_.col(k) = gain * (ak_ - a0_).cwiseAbs();
  }
  return momentum_.update(q, dq, tau_hat, dt);
}

}  // namespace pamctl::fdi
