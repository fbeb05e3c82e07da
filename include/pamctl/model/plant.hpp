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

/// An external disturbance torque on one joint: `torque` [N m] on joint `joint` (0-based)
/// for t in [start, start + duration).
struct TorquePulse {
  std::size_t joint = 0;
  double start = 0.0, duration = 0.0, torque = 0.0;
};
/// Sum of the pulses acting on joint j at time t [N m].
[[nodiscard]] double disturbance_torque(const std::vector<TorquePulse>& pulses, std::size_t j, double t) noexcept;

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

  /// Physical range of input i (the actuator saturates there): ±∞ for torque, [0, 10] V for a
  /// valve. The simulator clamps commands to it.
  [[nodiscard]] virtual double input_min(std::size_t /*i*/) const noexcept { return -1e300; }
  [[nodiscard]] virtual double input_max(std::size_t /*i*/) const noexcept { return 1e300; }
  /// The input that puts actuator i in its safe state (torque 0, valve centred at 5 V).
  [[nodiscard]] virtual double neutral_input(std::size_t /*i*/) const noexcept { return 0.0; }

  /// Pressure sensors: how many (2 per joint on the PAM rig, agonist then antagonist), and
  /// their true values [Pa, absolute] for state x. No allocation.
  [[nodiscard]] virtual std::size_t pressure_count() const noexcept { return 0; }
  virtual void sense_pressures(std::span<const double> /*x*/, double* /*out*/) const noexcept {}

  /// The safe actions' side channel (types.hpp SafeAction), outside the state x and the input
  /// u: switches joint j's safety valve for every derivative() from the next integration step
  /// on. It is the plant's only state besides x (a plant serves one run at a time), set by the
  /// loop in the safe state and cleared to Hold by initial_state(). Returns false (and changes
  /// nothing) when the plant cannot do `a` (a torque-driven arm: Hold only). No allocation.
  virtual bool set_safety(std::size_t /*j*/, SafeAction a) const noexcept { return a == SafeAction::Hold; }
  [[nodiscard]] virtual bool has_safety(SafeAction a) const noexcept { return a == SafeAction::Hold; }
  [[nodiscard]] virtual SafeAction safety(std::size_t /*j*/) const noexcept { return SafeAction::Hold; }

  /// Internal physical signals logged every sample (names without prefix; the log adds "plant.").
  [[nodiscard]] virtual std::vector<std::string> internal_names() const { return {}; }
  virtual void internals(std::span<const double> /*x*/, double* /*out*/) const noexcept {}
};

/// A rigid arm driven directly by joint torque: x = [q; q̇], u = τ.
class RigidArmPlant final : public Plant {
 public:
  RigidArmPlant(std::unique_ptr<RigidArm> arm, Eigen::VectorXd q0, Eigen::VectorXd dq0,
                std::vector<TorquePulse> disturbances = {});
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
  const TwoLinkArm* two_ = nullptr;  ///< arm_ when it is the paper's arm: derivative() calls it directly
  Eigen::VectorXd q0_, dq0_;
  std::vector<TorquePulse> dist_;
  static constexpr std::size_t kMaxDisturbedJoints = 16;
};

}  // namespace pamctl
