#pragma once
/// @file velocity.hpp
/// The velocity the controller sees, from the angle readings (the sensing chain's last stage,
/// and the one part of it a hardware loop reuses: hardware gives encoder angles, this gives q̇):
///
///   True:        ẏ_k = the velocity handed in (a tachometer; in simulation the delayed true q̇)
///   Difference:  ẏ_k = ẏ_{k−1} + α ((y_k − y_{k−1})/Ts − ẏ_{k−1}),  α = 1 − exp(−2π f_c Ts)
///
/// A missing reading (NaN angle) gives a NaN velocity and leaves the filter where it was; the
/// next difference is taken against the last finite reading. The first sample after reset()
/// starts the filter at the velocity handed in (0 on hardware at rest).

#include <cstddef>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

enum class VelocitySource {
  True,       ///< the plant's joint velocity (delayed like the angle): an ideal tachometer
  Difference  ///< backward difference of the measured angle through a first-order low-pass
};

class VelocityEstimator {
 public:
  /// Throws std::invalid_argument unless period > 0 and cutoff_hz > 0.
  VelocityEstimator(std::size_t joints, VelocitySource source, double cutoff_hz, double period);

  /// The next update is the first: it starts the filter.
  void reset() noexcept;
  /// q: this sample's angle readings (NaN = missing). dq: in, the tachometer reading (True) or,
  /// on the first sample, the filter's start (Difference); out, the velocity estimate.
  /// Real-time safe: no allocation.
  void update(Eigen::Ref<const Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq) noexcept;

  [[nodiscard]] VelocitySource source() const noexcept { return source_; }
  [[nodiscard]] double alpha() const noexcept { return alpha_; }  ///< the low-pass gain α

 private:
  VelocitySource source_;
  double period_, alpha_;
  bool first_ = true;
  std::vector<double> q_prev_, dq_est_;
};

}  // namespace pamctl
