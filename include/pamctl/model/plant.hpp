#pragma once
/// @file plant.hpp
/// A continuous-time plant ẋ = f(t, x, u) integrated by the simulator between control samples.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

class Plant {
 public:
  virtual ~Plant() = default;
  [[nodiscard]] virtual std::size_t dof() const noexcept = 0;         ///< joints
  [[nodiscard]] virtual std::size_t state_size() const noexcept = 0;  ///< dim x
  [[nodiscard]] virtual std::size_t input_size() const noexcept = 0;  ///< dim u
  /// Input signal name prefix ("tau" for torque-driven plants, "u" for valve volts).
  [[nodiscard]] virtual std::string input_name() const { return "tau"; }
  virtual void initial_state(std::span<double> x) const = 0;
  /// ẋ = f(t, x, u). Must not allocate (called at every integrator stage).
  virtual void derivative(double t, std::span<const double> x, std::span<const double> u,
                          std::span<double> dx) const noexcept = 0;
  /// True joint positions and velocities in the state.
  virtual void joints(std::span<const double> x, Measurement& m) const noexcept = 0;
};

/// A rigid arm driven directly by joint torque: x = [q; q̇], u = τ.
class RigidArmPlant final : public Plant {
 public:
  RigidArmPlant(std::unique_ptr<RigidArm> arm, Eigen::VectorXd q0, Eigen::VectorXd dq0);
  [[nodiscard]] std::size_t dof() const noexcept override { return arm_->dof(); }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 2 * arm_->dof(); }
  [[nodiscard]] std::size_t input_size() const noexcept override { return arm_->dof(); }
  void initial_state(std::span<double> x) const override;
  void derivative(double t, std::span<const double> x, std::span<const double> u,
                  std::span<double> dx) const noexcept override;
  void joints(std::span<const double> x, Measurement& m) const noexcept override;
  [[nodiscard]] const RigidArm& arm() const noexcept { return *arm_; }

 private:
  std::unique_ptr<RigidArm> arm_;
  Eigen::VectorXd q0_, dq0_;
};

}  // namespace pamctl
