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

namespace detail {
struct PairKernel;  // GridBasis's two-input vector path (src/fuzzy/pair_kernel.hpp)
}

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
  /// μ_k(x) for every MF k into mu (mu.size() == size()): each MF's eval(), bit for bit.
  void eval(double x, std::span<double> mu) const noexcept;
  /// The same memberships, faster (what GridBasis and the sparse basis use).
  /// Vector path (x86-64 with AVX-512F or AVX2 and glibc's libmvec; partitions of Gaussians and
  /// sigmoids only, ≤ 32 MFs): t = (x − c)·(1/w) for every MF in one register, one vector exp per
  /// 8 (4) MFs, the logistic's two branches as a select.
  /// Scalar path otherwise: every scaled distance is (x − c)·(1/w) with the reciprocal stored
  /// (eval() divides), and a run of ≥ 3 consecutive Gaussians with one width w and equally spaced
  /// centres c_k = c_0 + k d (the paper's NM..PM) is evaluated from the centre c_j nearest to x:
  /// μ_j = exp(−z_j²), z_j = (x − c_j)/w; then outwards with exact ratios,
  ///   μ_{k+1} = μ_k · E₊ q^{k−j},  μ_{k−1} = μ_k · E₋ q^{j−k},
  ///   E± = exp(±2δ z_j − δ²), E₋ = q / E₊,  q = exp(−2δ²),  δ = d/w (q^i tabulated),
  /// i.e. 2 exp per run instead of one per MF.
  /// Every μ_k differs from eval() by a few ulp relative plus the conditioning that eval() itself
  /// has (μ = exp(−z²) or 1/(1 + e^{2z}) carries an error of ≈ z² or |z| ulp from z's rounding:
  /// eval() is no more exact than that): tests/fuzzy/test_fuzzy.cpp checks ≤ (12 + 4 z_k²) ulp for every
  /// shape on both paths (a partition with a triangle takes the scalar one), and < 4e-15 relative
  /// wherever μ_k ≥ 1e-3. Triangles, MFs with a subnormal width, non-finite x and runs with δ > 8
  /// (ratios near underflow) use eval().
  void eval_fast(double x, std::span<double> mu) const noexcept;
  /// eval_fast, then S = membership_sum(μ) and ν = Normaliser(S)(μ) into nu (μ itself where
  /// S = 0); returns S. Bitwise those three steps; the vector path keeps μ in registers.
  double eval_normalized(double x, std::span<double> nu) const noexcept;
  bool operator==(const InputPartition& o) const { return mfs_ == o.mfs_; }

 private:
  friend struct detail::PairKernel;
  /// A run of equally spaced, equal-width Gaussians (see eval_fast).
  struct GaussianRun {
    std::size_t first = 0, count = 0;
    double c0 = 0, d = 1, w = 1, inv_d = 1, inv_w = 1;
    double two_delta = 0, delta_sq = 0, q = 0;
    std::vector<double> qpow;  ///< q^i, i < count − 1 (exp(−2δ² i), correctly rounded)
  };
  std::vector<MembershipFunction> mfs_;
  std::vector<GaussianRun> runs_;  ///< sorted by first, disjoint
  std::vector<double> scale_;      ///< per MF: 1/w (Gaussian), ±2/w (sigmoids), 0 = use eval()
  /// Vector-exp path (x86-64 with AVX2 or AVX-512F and glibc's libmvec): centres, scales and
  /// 1 = Gaussian / 0 = sigmoid per MF, padded to 8 lanes; empty = the scalar path.
  std::vector<double> batch_c_, batch_sc_, batch_gauss_;
  [[nodiscard]] double eval_one_fast(std::size_t a, double x) const noexcept;
  double batch_eval(double x, std::span<double> mu, bool normalise) const noexcept;
};

/// The paper's 7-MF set of eq 46 (NB, NM, NS, ZO, PS, PM, PB; Gaussian width 0.3, centres
/// −1, −0.5, 0, 0.5, 1; sigmoid shoulders at ∓1.25 with width 0.1).
InputPartition paper_eq46_partition();
/// The 5-MF set the paper also names (k1 = 5: NM, NS, ZO, PS, PM of eq 46).
InputPartition paper_eq46_partition5();

}  // namespace pamctl::fuzzy
