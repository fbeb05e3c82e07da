#pragma once
/// @file membership.hpp
/// Membership functions and input partitions (definition only: immutable after construction).
///
/// Shapes and parameters (x the input):
///   Gaussian        p = {c, w}:        μ = exp(−((x − c)/w)²)            (paper eq 46 form;
///                                       MATLAB gaussmf / fuzzylite Gaussian σ = w/√2)
///   Triangular      p = {a, b, c}:     0 at a, 1 at b, 0 at c (a ≤ b ≤ c; a = b or b = c
///                                       gives a shoulder that stays 1 outside)
///   SigmoidLeft     p = {c, w}:        μ = 1 / (1 + exp((x − c)/w)²)     (paper's NB)
///   SigmoidRight    p = {c, w}:        μ = 1 / (1 + exp(−(x − c)/w)²)    (paper's PB)
///                                       (fuzzylite Sigmoid inflection c, slope ∓2/w)

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace pamctl::fuzzy {

enum class MfShape { Gaussian, Triangular, SigmoidLeft, SigmoidRight };

struct MembershipFunction {
  std::string name;  ///< linguistic label (NB, NM, …)
  MfShape shape = MfShape::Gaussian;
  std::array<double, 3> p{0.0, 1.0, 0.0};
  /// μ(x) in [0, 1]; never NaN for finite x (exp overflow saturates to 0 or 1).
  [[nodiscard]] double eval(double x) const noexcept;
  /// Throws std::invalid_argument when parameters are inconsistent (w ≤ 0, a > b, …).
  void validate() const;
  bool operator==(const MembershipFunction&) const = default;
};

/// The membership functions of one input variable.
class InputPartition {
 public:
  InputPartition() = default;
  explicit InputPartition(std::vector<MembershipFunction> mfs);  ///< validates; throws
  [[nodiscard]] std::size_t size() const noexcept { return mfs_.size(); }
  [[nodiscard]] const std::vector<MembershipFunction>& mfs() const noexcept { return mfs_; }
  /// μ_k(x) for every MF k into mu (mu.size() == size()).
  void eval(double x, std::span<double> mu) const noexcept;
  bool operator==(const InputPartition& o) const { return mfs_ == o.mfs_; }

 private:
  std::vector<MembershipFunction> mfs_;
};

/// The paper's 7-MF set of eq 46 (NB, NM, NS, ZO, PS, PM, PB; Gaussian width 0.3, centres
/// −1, −0.5, 0, 0.5, 1; sigmoid shoulders at ∓1.25 with width 0.1).
InputPartition paper_eq46_partition();
/// The 5-MF set the paper also names (k1 = 5: NM, NS, ZO, PS, PM of eq 46).
InputPartition paper_eq46_partition5();

}  // namespace pamctl::fuzzy
