#include "pamctl/model/plant.hpp"

#include <stdexcept>

namespace pamctl {

RigidArmPlant::RigidArmPlant(std::unique_ptr<RigidArm> arm, Eigen::VectorXd q0, Eigen::VectorXd dq0)
    : arm_(std::move(arm)), q0_(std::move(q0)), dq0_(std::move(dq0)) {
  if (!arm_) throw std::invalid_argument("RigidArmPlant: no arm");
  const auto n = static_cast<Eigen::Index>(arm_->dof());
  if (q0_.size() != n || dq0_.size() != n)
    throw std::invalid_argument("RigidArmPlant: initial q and dq need " + std::to_string(n) + " entries");
}

void RigidArmPlant::initial_state(std::span<double> x) const {
  const auto n = arm_->dof();
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = q0_[idx(i)];
    x[n + i] = dq0_[idx(i)];
  }
}

void RigidArmPlant::derivative(double /*t*/, std::span<const double> x, std::span<const double> u,
                               std::span<double> dx) const noexcept {
  const auto n = static_cast<Eigen::Index>(arm_->dof());
  const Eigen::Map<const Eigen::VectorXd> q(x.data(), n), dq(x.data() + n, n), tau(u.data(), n);
  Eigen::Map<Eigen::VectorXd> dqo(dx.data(), n), ddq(dx.data() + n, n);
  dqo = dq;
  arm_->forward_dynamics(q, dq, tau, ddq);
}

void RigidArmPlant::joints(std::span<const double> x, Measurement& m) const noexcept {
  const auto n = arm_->dof();
  for (std::size_t i = 0; i < n; ++i) {
    m.q[idx(i)] = x[i];
    m.dq[idx(i)] = x[n + i];
  }
}

}  // namespace pamctl
