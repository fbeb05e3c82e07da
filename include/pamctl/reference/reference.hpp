#pragma once
/// @file reference.hpp
/// Desired joint trajectories q_d(t) with exact q̇_d, q̈_d (SPEC §3).
///
/// Every reference computes its derivatives analytically (filter states, closed forms or
/// spline derivatives); none differentiates numerically.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

class Reference {
 public:
  virtual ~Reference() = default;
  [[nodiscard]] virtual std::size_t dof() const noexcept = 0;
  /// Fills out.q, out.dq, out.ddq (each preallocated to dof()) at time t ≥ 0.
  virtual void sample(double t, ReferenceSample& out) const noexcept = 0;
};

/// Second-order prefilter W(s) = K / (s² + a1 s + a0) (paper eq 20/45; erratum E2: K = 4 gives
/// unit DC gain with a1 = a0 = 4, the default).
struct PrefilterConfig {
  double gain = 4.0;  ///< K
  double a1 = 4.0;
  double a0 = 4.0;
};

/// Exact response of the prefilter to a piecewise-constant input, evaluated in closed form
/// from the filter's own states (y, ẏ) at the start of each segment.
class PrefilterResponse {
 public:
  /// `switch_times` strictly increasing, starting at 0; `inputs[i]` holds on
  /// [switch_times[i], switch_times[i+1]). Initial filter state y(0) = y0, ẏ(0) = 0.
  PrefilterResponse(const PrefilterConfig& f, std::vector<double> switch_times, std::vector<double> inputs,
                    double y0 = 0.0);
  /// y, ẏ, ÿ at time t.
  void eval(double t, double& y, double& dy, double& ddy) const noexcept;

 private:
  void propagate(double z0, double v0, double tau, double& z, double& v) const noexcept;
  PrefilterConfig f_;
  std::vector<double> t_, u_, y_start_, dy_start_;
};

/// The paper's reference: per joint a sequence of step levels, each held `hold` seconds,
/// passed through the prefilter. After the last level the input stays at that level.
struct StepSequenceConfig {
  PrefilterConfig prefilter;
  double hold = 5.0;                        ///< seconds per level
  std::vector<std::vector<double>> levels;  ///< levels[joint][segment], rad
  std::vector<double> initial;              ///< filter output at t = 0 per joint (default 0)
};

class StepSequenceReference final : public Reference {
 public:
  explicit StepSequenceReference(const StepSequenceConfig& c);
  [[nodiscard]] std::size_t dof() const noexcept override { return joints_.size(); }
  void sample(double t, ReferenceSample& out) const noexcept override;

 private:
  std::vector<PrefilterResponse> joints_;
};

/// q_d,i(t) = offset_i + amplitude_i sin(2π f_i t + phase_i).
struct SinusoidConfig {
  std::vector<double> offset, amplitude, frequency, phase;  ///< per joint; rad, rad, Hz, rad
};

class SinusoidReference final : public Reference {
 public:
  explicit SinusoidReference(const SinusoidConfig& c);
  [[nodiscard]] std::size_t dof() const noexcept override { return c_.offset.size(); }
  void sample(double t, ReferenceSample& out) const noexcept override;

 private:
  SinusoidConfig c_;
};

/// End-effector ellipse for the 2-link arm with equal links (Figure 13, SPEC §3):
/// x = cx + ax cos(ω t), y = cy + ay sin(ω t), ω = 2π / period; joint references by inverse
/// kinematics with exact q̇_d = J⁻¹ ẋ and q̈_d = J⁻¹ (ẍ − J̇ q̇_d).
struct EllipseConfig {
  double link_length = 1.0;   ///< l1 = l2 [m]
  double cx = 1.0, cy = 1.0;  ///< centre [m]
  double ax = 0.4, ay = 0.2;  ///< semi-axes [m]
  double period = 10.0;       ///< [s]
  bool elbow_up = false;      ///< false: q2 > 0 branch ("elbow down" in the x-y plane)
};

class EllipseReference final : public Reference {
 public:
  explicit EllipseReference(const EllipseConfig& c);
  [[nodiscard]] std::size_t dof() const noexcept override { return 2; }
  void sample(double t, ReferenceSample& out) const noexcept override;
  /// Task-space point at time t (x, y, ẋ, ẏ, ẍ, ÿ).
  void task(double t, double* x6) const noexcept;
  /// Inverse kinematics of one point; returns false when it is out of reach.
  [[nodiscard]] bool inverse_kinematics(double x, double y, double& q1, double& q2) const noexcept;
  /// Forward kinematics of the 2-link arm.
  void forward_kinematics(double q1, double q2, double& x, double& y) const noexcept;

 private:
  EllipseConfig c_;
};

/// A reference read from a CSV file with a header line: t, q1..qn [, dq1..dqn [, ddq1..ddqn]].
/// With positions only, a natural cubic spline gives q̇_d and q̈_d analytically. With
/// velocities (and accelerations) given, they are interpolated linearly. Outside the time
/// range the first/last row holds with zero derivatives.
/// What a reference CSV file may hold; beyond it the reader stops with an InputError.
struct CsvLimits {
  std::uintmax_t max_bytes = std::uintmax_t{256} << 20;  ///< file size (checked before reading)
  std::size_t max_rows = 10'000'000;                     ///< data rows (2.8 h at 1 kHz)
  std::size_t max_line = 65536;                          ///< characters per line
};

class CsvReference final : public Reference {
 public:
  /// Reads the file line by line. Throws pamctl::InputError naming the file (and line) for a
  /// path that is not a regular file, content beyond `limits`, or malformed content.
  CsvReference(const std::filesystem::path& file, std::size_t dof, const CsvLimits& limits = {});
  [[nodiscard]] std::size_t dof() const noexcept override { return n_; }
  void sample(double t, ReferenceSample& out) const noexcept override;
  [[nodiscard]] double duration() const noexcept { return t_.empty() ? 0.0 : t_.back(); }

 private:
  /// Refuses rows between which the interpolated q_d, q̇_d or q̈_d would overflow (error at the
  /// later row's file line, `row_line`).
  void check_between_rows(const std::filesystem::path& file, const std::vector<std::size_t>& row_line) const;

  std::size_t n_;
  bool has_dq_ = false, has_ddq_ = false;
  std::vector<double> t_;
  std::vector<std::vector<double>> q_, dq_, ddq_;  ///< [joint][row]
  std::vector<std::vector<double>> m_;             ///< spline second derivatives [joint][row]
};

}  // namespace pamctl
