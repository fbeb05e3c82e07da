#pragma once
/// @file cusum.hpp
/// Page's two-sided CUSUM test on a normalised residual z_k (Basseville & Nikiforov, "Detection
/// of Abrupt Changes", 1993, §2.2): the decision statistics
///
///   g⁺_k = max(0, g⁺_{k−1} + z_k − ν),   g⁻_k = max(0, g⁻_{k−1} − z_k − ν),   alarm: max(g⁺, g⁻) > h
///
/// detect a change of the residual's mean from 0 to ±μ; the drift ν is half the smallest change
/// to detect (ν = μ/2 minimises the delay for that change) and the threshold h sets the false-alarm
/// rate. For white Gaussian z with unit variance, Siegmund's approximation of the mean run length
/// between false alarms of one side is ARL₀ ≈ (e^{2νh'} − 1 − 2νh') / (2ν²), h' = h + 1.166
/// (arl0()); the delay for a change μ > ν is ≈ (h + 1.166) / (μ − ν) samples.
/// update() is noexcept and allocation-free.

namespace pamctl::fdi {

struct CusumParams {
  double drift = 1.0;       ///< ν, in units of the residual's standard deviation
  double threshold = 12.0;  ///< h, in the same units
};

/// Siegmund's ARL₀ (samples between false alarms) of one side for white unit-variance Gaussian input.
[[nodiscard]] double arl0(const CusumParams& p) noexcept;
/// The threshold h whose ARL₀ of both sides together (half of one side's) is `samples` (drift fixed).
[[nodiscard]] double threshold_for_arl0(double drift, double samples) noexcept;

class Cusum {
 public:
  Cusum() = default;
  explicit Cusum(CusumParams p) noexcept : p_(p) {}
  void reset() noexcept { up_ = down_ = 0.0; }
  /// One sample of the normalised residual; returns whether the statistic is beyond the threshold.
  /// A non-finite z leaves the statistics unchanged and returns false.
  bool update(double z) noexcept;
  [[nodiscard]] double statistic() const noexcept { return up_ > down_ ? up_ : down_; }
  /// +1 when the upward statistic leads, −1 the downward one (the sign of the change).
  [[nodiscard]] int sign() const noexcept { return up_ >= down_ ? 1 : -1; }
  [[nodiscard]] bool alarm() const noexcept { return statistic() > p_.threshold; }
  [[nodiscard]] const CusumParams& params() const noexcept { return p_; }

 private:
  CusumParams p_;
  double up_ = 0.0, down_ = 0.0;
};

}  // namespace pamctl::fdi
