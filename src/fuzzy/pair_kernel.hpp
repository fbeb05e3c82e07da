#pragma once
/// @file pair_kernel.hpp
/// GridBasis::eval for two inputs of ≤ 8 vector-path MFs each (internal to the library): both
/// inputs' memberships, sums and normalisations in registers, then ξ = ν_0 ⊗ ν_1 eight rules per
/// register by lane permutes, stored full width (the last register masked). Bitwise the general
/// path (eval_normalized per input, then expand): the same operations per lane, the sums in
/// membership_sum's order.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pamctl/fuzzy/membership.hpp"

namespace pamctl::fuzzy::detail {

struct PairKernel {
  /// True when this CPU and both partitions can take the kernel (AVX-512F with libmvec, ≤ 8 MFs
  /// each, Gaussians and sigmoids only).
  static bool usable(const InputPartition& a, const InputPartition& b) noexcept;
  /// The lane tables of rule l = p·k_1 + q: idx[16 r + j] = p and idx[16 r + 8 + j] = q for
  /// l = 8 r + j (0 past the last rule).
  static std::vector<std::int64_t> tables(std::size_t k0, std::size_t k1);
  /// ν_0 into mu[0..k_0), ν_1 into mu[k_0..k_0 + k_1), ξ into xi (k_0 k_1 rules) when the total
  /// firing S_0 S_1 is ≥ no_firing, else xi = 0; returns S_0 S_1 (0 when below no_firing).
  /// x0, x1 finite.
  static double eval(const InputPartition& a, const InputPartition& b, double x0, double x1, double* mu, double* xi,
                     const std::int64_t* idx, double no_firing) noexcept;
};

}  // namespace pamctl::fuzzy::detail
