#pragma once
/// @file types.hpp
/// Small value types shared by plants, references, controllers and the simulator.

#include <Eigen/Core>
#include <Eigen/LU>
#include <cstddef>

namespace pamctl {

/// Writable and read-only views of a vector, and a writable view of a matrix: what plants,
/// models and controllers take for their (preallocated) inputs and outputs.
using VecRef = Eigen::Ref<Eigen::VectorXd>;
using CVecRef = Eigen::Ref<const Eigen::VectorXd>;
using MatRef = Eigen::Ref<Eigen::MatrixXd>;

/// What the controller sees each control period: measured joint positions and velocities.
struct Measurement {
  Eigen::VectorXd q;   ///< joint angles [rad]
  Eigen::VectorXd dq;  ///< joint velocities [rad/s]
  /// Muscle pressures [Pa, absolute], 2 per joint (agonist, antagonist), when the plant has
  /// pressure sensors (PAM rig with `sensors.pressure: true`); empty otherwise.
  Eigen::VectorXd p;
  explicit Measurement(std::size_t n = 0)
      : q(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n))),
        dq(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n))) {}
};

/// Desired trajectory at one instant, with exact derivatives.
struct ReferenceSample {
  Eigen::VectorXd q;    ///< q_d [rad]
  Eigen::VectorXd dq;   ///< q̇_d [rad/s]
  Eigen::VectorXd ddq;  ///< q̈_d [rad/s²]
  explicit ReferenceSample(std::size_t n = 0)
      : q(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n))),
        dq(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n))),
        ddq(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n))) {}
};

inline Eigen::Index idx(std::size_t i) noexcept { return static_cast<Eigen::Index>(i); }

}  // namespace pamctl
