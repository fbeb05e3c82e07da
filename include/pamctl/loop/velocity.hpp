#pragma once
/// @file velocity.hpp
/// The velocity the controller sees, from the angle readings (the sensing chain's last stage,
/// and the one part of it a hardware loop reuses: hardware gives encoder angles, this gives q̇).
/// Per joint, y_k = the angle reading of sample k, Ts = the control period:
///
///   True:        ẏ_k = the velocity handed in (a tachometer; in simulation the delayed true q̇)
///
///   Difference:  ẏ_k = ẏ_{k−1} + α ((y_k − y_{k−1})/Ts − ẏ_{k−1}),  α = 1 − exp(−2π f_c Ts)
///
///   Levant:      Levant's robust exact differentiator, first order (Levant 1998, the n = 1
///                case of the arbitrary-order form, Levant 2003, λ1 = 1.5, λ0 = 1.1), for an
///                angle whose second derivative is bounded, |q̈| ≤ L [rad/s²]:
///                  ż0 = z1 − λ1 L^½ |z0 − y|^½ sign(z0 − y),   ż1 = −λ0 L sign(z0 − y)
///                discretised by explicit Euler at Ts (e_k = z0_k − y_k, both updates from the
///                values at k):
///                  z0_{k+1} = z0_k + Ts (z1_k − λ1 L^½ |e_k|^½ sign e_k)
///                  z1_{k+1} = z1_k − Ts λ0 L sign e_k,          ẏ_k = z1_{k+1}
///                Without noise z1 converges in finite time to within O(L Ts) of q̇ (the sign
///                term's chatter is λ0 L Ts per sample); with angle noise of amplitude ε the
///                error is O((L ε)^½). A larger L follows faster changes of q̇ and lets more
///                noise through.
///
///   Kalman:      a time-varying Kalman filter on x = (q, q̇) with a white-acceleration
///                (constant-velocity) process model of intensity q_a [rad²/s³] and the
///                measurement y_k = q_k + v_k, v_k of variance R:
///                  F = [1 Ts; 0 1],  Q = q_a [Ts³/3 Ts²/2; Ts²/2 Ts],  H = [1 0]
///                  predict  x⁻ = F x,   P⁻ = F P Fᵀ + Q
///                  correct  K = P⁻Hᵀ / (H P⁻ Hᵀ + R),  x = x⁻ + K (y_k − H x⁻),  P = (I − K H) P⁻
///                  ẏ_k = x[1]
///                R is the encoder quantisation plus the angle noise, R = lsb²/12 + σ_n²
///                (SensingChain sets it from SensorConfig::resolution() and noise_std). It
///                starts at x = (y_0, the velocity handed in), P = diag(R, 1 rad²/s²).
///                2 × 2 per joint in plain doubles: no allocation.
///
/// A missing reading (NaN angle) gives a NaN velocity and leaves the velocity estimate where it
/// was. Difference: the next difference is taken against the last finite reading. Levant and
/// Kalman: the angle estimate moves on at the held velocity (z0 += Ts z1; Kalman: the predict
/// step alone, so P grows), so the next reading is compared with where the joint should be.
/// The first sample after reset() starts the filter at the velocity handed in (0 on hardware at
/// rest); Levant and Kalman start on a joint's first finite reading.

#include <cstddef>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

enum class VelocitySource {
  True,        ///< the plant's joint velocity (delayed like the angle): an ideal tachometer
  Difference,  ///< backward difference of the measured angle through a first-order low-pass
  Levant,      ///< Levant's first-order robust exact differentiator (explicit Euler at Ts)
  Kalman       ///< Kalman filter on (q, q̇), white-acceleration model
};

/// The keyword of a source in a scenario ("true", "difference", "levant", "kalman").
[[nodiscard]] const char* velocity_source_name(VelocitySource s) noexcept;

/// Settings of the Levant and Kalman estimators (the others ignore them).
struct VelocityOptions {
  double lipschitz = 10.0;            ///< Levant: L, a bound on |q̈| [rad/s²]
  double process_noise = 1.0;         ///< Kalman: white-acceleration intensity q_a [rad²/s³]
  double measurement_variance = 0.0;  ///< Kalman: R [rad²] (0: exact readings)
};

class VelocityEstimator {
 public:
  /// Throws std::invalid_argument unless period > 0 and cutoff_hz > 0 and, for the source
  /// that uses them, lipschitz > 0 (Levant), process_noise > 0 and measurement_variance >= 0
  /// (Kalman), all finite.
  VelocityEstimator(std::size_t joints, VelocitySource source, double cutoff_hz, double period,
                    const VelocityOptions& options = {});

  /// The next update is the first: it starts the filter.
  void reset() noexcept;
  /// q: this sample's angle readings (NaN = missing). dq: in, the tachometer reading (True) or,
  /// on the first sample, the filter's start (Difference, Levant, Kalman); out, the velocity
  /// estimate. Real-time safe: no allocation.
  void update(Eigen::Ref<const Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq) noexcept;

  [[nodiscard]] VelocitySource source() const noexcept { return source_; }
  [[nodiscard]] double alpha() const noexcept { return alpha_; }  ///< the low-pass gain α
  [[nodiscard]] const VelocityOptions& options() const noexcept { return options_; }

 private:
  struct Joint {  // Levant: (z0, z1); Kalman: x = (x0, x1), P = [p00 p01; p01 p11]
    double x0 = 0, x1 = 0, p00 = 0, p01 = 0, p11 = 0;
    bool started = false;
  };
  void update_levant(double q, double& dq, Joint& j) const noexcept;
  void update_kalman(double q, double& dq, Joint& j) const noexcept;

  VelocitySource source_;
  double period_, alpha_;
  VelocityOptions options_;
  double q00_ = 0, q01_ = 0, q11_ = 0;  // Kalman: Q
  bool first_ = true;
  std::vector<double> q_prev_, dq_est_;
  std::vector<Joint> joints_;
};

}  // namespace pamctl
