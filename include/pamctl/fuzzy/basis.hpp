#pragma once
/// @file basis.hpp
/// Normalised fuzzy basis functions ξ (paper eq 27, 29, 30): product t-norm over a full grid
/// of rules, centre-average (singleton) defuzzification, so that an output is θᵀ ξ(x).
///
/// Definition (GridBasis, immutable) and workspace (GridWorkspace, preallocated scratch) are
/// apart; the adaptive consequents θ are held by the user of the basis (a controller's state).
///
/// Rule ordering: rule l corresponds to MF indices (a_0, …, a_{m−1}) with
///   l = Σ_i a_i · stride_i,  stride_{m−1} = 1, stride_i = stride_{i+1} · k_{i+1}
/// (input 0 most significant, the last input varies fastest).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pamctl/fuzzy/membership.hpp"

namespace pamctl::fuzzy {

class GridBasis;

/// S = Σ_a μ(a) the way every basis here sums an input's memberships: four interleaved partial
/// sums (a mod 4) added as (s0 + s1) + (s2 + s3), so the add latency chain is ⌈k/4⌉ + 2 long
/// instead of k.
inline double membership_sum(const double* mu, std::size_t k) noexcept {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  std::size_t a = 0;
  for (; a + 3 < k; a += 4) {
    s0 += mu[a];
    s1 += mu[a + 1];
    s2 += mu[a + 2];
    s3 += mu[a + 3];
  }
  if (a < k) s0 += mu[a];
  if (a + 1 < k) s1 += mu[a + 1];
  if (a + 2 < k) s2 += mu[a + 2];
  return (s0 + s1) + (s2 + s3);
}

/// x / S the way every basis here normalises memberships: x · (1/S) (one division per input
/// instead of one per MF; within 1 ulp of the quotient) when S ≥ 1e-300, so that 1/S is finite,
/// else the quotient itself (safe for any S > 0, subnormal included). Never above 1 for x ≤ S:
/// rounding is monotonic and S·RN(1/S) = 1 + δ, |δ| ≤ 2⁻⁵³, rounds to at most 1.
struct Normaliser {
  explicit Normaliser(double s) noexcept : s_(s), inv_(s >= 1e-300 ? 1.0 / s : 0.0) {}
  [[nodiscard]] double operator()(double x) const noexcept { return inv_ != 0.0 ? x * inv_ : x / s_; }

 private:
  double s_, inv_;
};

/// Scratch for GridBasis::eval; make one per basis with GridBasis::make_workspace().
struct GridWorkspace {
  std::vector<double> mu;       ///< concatenated per-input memberships
  std::vector<double> scratch;  ///< size rule_count()
};

class GridBasis {
 public:
  /// One partition per input (m = inputs.size() ≥ 1). Throws std::invalid_argument on an
  /// empty partition or more than 2^24 rules.
  explicit GridBasis(std::vector<InputPartition> inputs);
  [[nodiscard]] std::size_t inputs() const noexcept { return inputs_.size(); }
  [[nodiscard]] std::size_t rule_count() const noexcept { return rules_; }
  [[nodiscard]] const InputPartition& partition(std::size_t i) const noexcept { return inputs_[i]; }
  [[nodiscard]] GridWorkspace make_workspace() const;

  /// ξ(x) into xi (xi.size() == rule_count()), Σ ξ = 1. Returns the total firing Σ_l Π_i μ
  /// before normalisation; when it is below 1e-300 (no rule fires) xi is set to zero and the
  /// return value is 0, so callers can detect "input outside the partition". No allocation.
  double eval(std::span<const double> x, std::span<double> xi, GridWorkspace& ws) const noexcept;

  /// After eval() returned a positive firing: input i's memberships normalised by their sum,
  /// μ_i(a) / Σ_a μ_i(a), which is also the normalised basis of a single-input system over the
  /// same partition (views ws, valid until the next eval).
  [[nodiscard]] std::span<const double> normalized_memberships(const GridWorkspace& ws,
                                                               std::size_t input) const noexcept {
    return {ws.mu.data() + offset_[input], inputs_[input].size()};
  }

  /// MF index of input i in rule l.
  [[nodiscard]] std::size_t mf_index(std::size_t rule, std::size_t input) const noexcept;

 private:
  std::vector<InputPartition> inputs_;
  std::vector<std::size_t> stride_;
  std::vector<std::size_t> offset_;  ///< start of input i in GridWorkspace::mu
  std::size_t rules_ = 1;
  std::size_t mu_total_ = 0;
  /// Two inputs on the vector path (src/fuzzy/pair_kernel.hpp): its lane tables; empty = the
  /// general loop.
  std::vector<std::int64_t> pair_idx_;
};

}  // namespace pamctl::fuzzy
