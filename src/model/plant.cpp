#include "pamctl/model/plant.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

namespace pamctl {

double disturbance_torque(const std::vector<TorquePulse>& pulses, std::size_t j, double t) noexcept {
  double tau = 0.0;
  for (const auto& p : pulses)
    if (p.joint == j && t >= p.start && t < p.start + p.duration) tau += p.torque;
  return tau;
}

RigidArmPlant::RigidArmPlant(std::unique_ptr<RigidArm> arm, Eigen::VectorXd q0, Eigen::VectorXd dq0,
                             std::vector<TorquePulse> disturbances)
    : arm_(std::move(arm)), q0_(std::move(q0)), dq0_(std::move(dq0)), dist_(std::move(disturbances)) {
  if (!arm_) throw std::invalid_argument("RigidArmPlant: no arm");
  const auto n = static_cast<Eigen::Index>(arm_->dof());
  if (q0_.size() != n || dq0_.size() != n)
    throw std::invalid_argument("RigidArmPlant: initial q and dq need " + std::to_string(n) + " entries");
  for (const auto& d : dist_)
    if (d.joint >= arm_->dof() || !std::isfinite(d.start) || !std::isfinite(d.torque) || !(d.duration >= 0.0))
      throw std::invalid_argument("RigidArmPlant: disturbance on joint " + std::to_string(d.joint + 1) +
                                  " invalid (joint out of range or non-finite start/duration/torque)");
  if (!dist_.empty() && arm_->dof() > kMaxDisturbedJoints)
    throw std::invalid_argument("RigidArmPlant: disturbances supported up to 16 joints");
  two_ = dynamic_cast<const TwoLinkArm*>(arm_.get());
}

void RigidArmPlant::initial_state(std::span<double> x) const {
  const auto n = arm_->dof();
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = q0_[idx(i)];
    x[n + i] = dq0_[idx(i)];
  }
}

void RigidArmPlant::derivative(double t, std::span<const double> x, std::span<const double> u,
                               std::span<double> dx) const noexcept {
  if (two_ && dist_.empty()) {  // the paper's arm: TwoLinkArm::forward_dynamics's arithmetic, called directly
    dx[0] = x[2];
    dx[1] = x[3];
    two_->accelerations(x[0], x[1], x[2], x[3], u[0], u[1], dx.data() + 2);
    return;
  }
  const auto n = static_cast<Eigen::Index>(arm_->dof());
  const Eigen::Map<const Eigen::VectorXd> q(x.data(), n), dq(x.data() + n, n);
  Eigen::Map<Eigen::VectorXd> dqo(dx.data(), n), ddq(dx.data() + n, n);
  dqo = dq;
  if (dist_.empty()) {
    arm_->forward_dynamics(q, dq, Eigen::Map<const Eigen::VectorXd>(u.data(), n), ddq);
    return;
  }
  std::array<double, kMaxDisturbedJoints> tau{};
  for (Eigen::Index i = 0; i < n; ++i)
    tau[static_cast<std::size_t>(i)] =
        u[static_cast<std::size_t>(i)] + disturbance_torque(dist_, static_cast<std::size_t>(i), t);
  arm_->forward_dynamics(q, dq, Eigen::Map<const Eigen::VectorXd>(tau.data(), n), ddq);
}

void RigidArmPlant::joints(std::span<const double> x, Measurement& m) const noexcept {
  const auto n = arm_->dof();
  for (std::size_t i = 0; i < n; ++i) {
    m.q[idx(i)] = x[i];
    m.dq[idx(i)] = x[n + i];
  }
}

}  // namespace pamctl
