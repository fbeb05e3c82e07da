#pragma once
/// @file types.hpp
/// Small value types shared by plants, references, controllers and the simulator.

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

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

/// The noise the sensing chain leaves on each joint's reading, measured before a run
/// (measure_sensing_noise, loop/sensing.hpp): the standard deviations of q̂ − q and of the
/// velocity estimate's error, and their covariance. Empty vectors: unknown (no noise assumed).
/// What a controller's adaptation dead zone is derived from (control/robust_adaptation.hpp).
struct SensingNoise {
  Eigen::VectorXd q_std;     ///< std of the angle error per joint [rad]
  Eigen::VectorXd dq_std;    ///< std of the velocity error per joint [rad/s]
  Eigen::VectorXd q_dq_cov;  ///< covariance of the two [rad²/s]
  /// std of the error of s_j = ė_j + λ e_j that the sensing puts in: √(σ_v² + λ² σ_q² + 2λ c).
  [[nodiscard]] double surface_std(Eigen::Index j, double lambda) const noexcept {
    auto at = [j](const Eigen::VectorXd& v) { return j < v.size() ? v[j] : 0.0; };
    const double sq = at(q_std), sv = at(dq_std), c = at(q_dq_cov);
    return std::sqrt(std::max(0.0, sv * sv + lambda * lambda * sq * sq + 2.0 * lambda * c));
  }
};

/// What the loop does with a joint in the safe state (docs/fault-diagnosis.md "Safe actions"):
///   Hold:     the valve at its centre (the actuation chain's neutral input: both ports closed)
///   Vent:     both muscles exhausted to atmosphere (the joint's safety valve, or both pressure
///             regulators' set points at 0 gauge)
///   Equalise: both muscles at the safety line's pressure (stiff and centred)
/// The valve gets its neutral input in all three; Vent and Equalise also switch the plant's
/// side channel (Plant::set_safety). A torque-driven plant has Hold only.
enum class SafeAction : std::uint8_t { Hold, Vent, Equalise };
/// "hold", "vent", "equalise".
[[nodiscard]] constexpr std::string_view to_string(SafeAction a) noexcept {
  return a == SafeAction::Vent ? "vent" : a == SafeAction::Equalise ? "equalise" : "hold";
}

inline Eigen::Index idx(std::size_t i) noexcept { return static_cast<Eigen::Index>(i); }

}  // namespace pamctl
