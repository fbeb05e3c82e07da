#pragma once
/// @file kernels.hpp
/// EAFSMC's passes over Θ behind one table of function pointers (internal to src/control/eafsmc/).
///
/// The law (eafsmc.cpp) calls `kernels_->pass2(...)` and never asks which instruction set runs:
/// the table is chosen once, when the controller is built, from the CPU's features
/// (src/cpu_features.hpp), and again only by the test hooks `limit_simd` / `use_fma`. Each call is
/// a whole pass (all R rules), so the indirect call costs once per step, not per element.
///
/// Tables (files):
///   scalar        kernels_scalar.cpp  separate multiply and add (CPUs without FMA3)       level 0
///   scalar-fma    kernels_scalar.cpp  the same loops with fused multiply-add              level 0
///   avx2          kernels_avx2.cpp    256-bit fused 2-joint pass, the rest as scalar-fma  level 1
///   avx512        kernels_avx512.cpp  512-bit 2-joint pass and ĥ update, sparse pass       level 2
/// Every table does the same operations in the same order on every element (one summation order,
/// the same multiply-add), so all tables give bitwise the same θ and τ on a given CPU (tests:
/// Eafsmc.SimdKernelsAreBitwiseEqual, Eafsmc.SparseSimdPassIsBitwiseTheScalarPass).

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace pamctl::detail::eafsmc {

/// The projection test of one rule, called by a pass when the rule's margin ran out: may rewrite
/// the rule's row of Θ and its margin (so Θ and the margins are never __restrict in the passes).
struct ProjectHook {
  void (*fn)(void* ctx, Eigen::Index l) noexcept;
  void* ctx;
  void operator()(Eigen::Index l) const noexcept { fn(ctx, l); }
};

/// What the sparse passes do to rule l after θ_l += v g: the margin of the projection test (and
/// the projection if it ran out), then the θ_f box.
struct RuleSettle {
  double* th;          ///< Θ, row-major R × p
  Eigen::Index m, p;   ///< joints, consequents per rule (m + m²)
  double* margin;      ///< μ_l per rule; nullptr: no projection
  double step, eta;    ///< μ_l −= v·step + eta
  double theta_f_max;  ///< > 0: clamp θ_f of the rule to ±theta_f_max
  ProjectHook project;
};

/// True when rule l's row may have changed (projected or clamped).
[[gnu::always_inline]] inline bool settle_rule(const RuleSettle& s, std::uint32_t l, double v) noexcept {
  bool changed = false;
  if (s.margin != nullptr) {
    s.margin[l] -= v * s.step + s.eta;
    if (!(s.margin[l] > 0.0)) {
      s.project(static_cast<Eigen::Index>(l));
      changed = true;
    }
  }
  if (s.theta_f_max > 0.0) {
    double* const row = s.th + static_cast<Eigen::Index>(l) * s.p;
    for (Eigen::Index c = 0; c < s.m; ++c) row[c] = std::clamp(row[c], -s.theta_f_max, s.theta_f_max);
    changed = true;
  }
  return changed;
}

/// One rule list of a sparse basis (fuzzy::SparseBasis): increasing rule indices and their ξ'.
struct RuleList {
  const std::uint32_t* index;
  const double* value;
  std::size_t count;
};

/// The arguments of Kernels::pass2, the fixed 2-joint step's work after the fuzzy bases.
struct Pass2 {
  /// ĥ: xis = [ν_1 ν_2] (k × 2 column-major; ν_j may be xis' own columns), then
  /// H_j = Σ_a θ_h(a, j) ξ_j(a) in index order (theta_h k × 2 column-major).
  const double* nu1;
  const double* nu2;
  double* xis;
  const double* theta_h;
  Eigen::Index k;
  /// Θ (R × 6): with adapt, rule l first moves by ξ_l(t_{k−1}) g (xo) and its margin
  /// (margin != nullptr) drops by ξ_l·step + eta; a rule whose margin runs out goes to fix(l);
  /// then the row enters est = Θᵀ ξ(t_k) (xn). Bitwise rank1 followed by gemv_t (the same
  /// multiply-add, the same four chains): one pass touches each row once instead of twice.
  bool adapt;
  double* th;
  Eigen::Index R;
  const double* xo;
  const double* g;
  double* margin;
  double step, eta;
  const double* xn;
  ProjectHook fix;
};

struct Kernels {
  const char* name;  ///< "scalar", "scalar-fma", "avx2", "avx512"
  int level;         ///< Eafsmc::simd_level(): 0 = scalar/128-bit, 1 = AVX2, 2 = AVX-512F
  bool fma;          ///< Eafsmc::fma_enabled(): the dense grid's multiply-adds are fused

  /// Θ += ξ gᵀ (θ_l += ξ_l g for every rule, R × p) and, with margin != nullptr,
  /// μ_l −= ξ_l·step + eta. Returns true when every μ_l is still > 0 (NaN counts as not).
  bool (*rank1)(double* th, Eigen::Index R, Eigen::Index p, const double* xi, const double* g, double* margin,
                double step, double eta) noexcept;
  /// out = Θᵀ ξ (p entries); ch is scratch of 3p doubles. Four chains, rule l into chain
  /// l mod 4, combined as (c0 + c1) + (c2 + c3): the summation order of every dense Θᵀ ξ.
  void (*gemv_t)(const double* th, Eigen::Index R, Eigen::Index p, const double* xi, double* out, double* ch) noexcept;
  /// The 2-joint ĥ update (θ_h column-major k × 2, ξ_j in xis likewise): θ_h,j += h_j ξ_j;
  /// true when every θ_h entry is finite.
  bool (*theta_h_step2)(double* th, const double* xis, Eigen::Index k, double h1, double h2) noexcept;
  /// The fixed 2-joint step after the fuzzy bases, one call per step (Pass2): the ĥ estimates
  /// into H[0..1], then the pass over Θ into est (8 doubles: the 6 estimates, then 2 unspecified).
  void (*pass2)(const Pass2& a, double* est, double* H) noexcept;
  /// The sparse merged pass over the union of two increasing rule lists (p consequents per
  /// rule): a rule listed at t_{k−1} (prev) is adapted (θ_l += ξ'_l g, then settle_rule) before a
  /// rule listed at t_k (next) adds ξ'_l θ_l to est: the order of adapting everything first.
  /// (settle by value: a local copy, so its fields stay in registers across the stores to Θ.)
  void (*sparse_pass)(Eigen::Index p, RuleList prev, RuleList next, const double* g, double* est,
                      RuleSettle settle) noexcept;
};

/// The table for at most SIMD level max_level (clamped to what the CPU runs; level 0 without
/// fma). fma: fused multiply-add where the CPU has it (false: the scalar table).
const Kernels& select_kernels(bool fma, int max_level) noexcept;
/// True when this CPU has FMA3 (and the build has the x86 kernels).
bool cpu_has_fma() noexcept;

// The tables (kernels_*.cpp); the SIMD ones are nullptr where the build or the CPU lacks them.
const Kernels& scalar_kernels() noexcept;
const Kernels* scalar_fma_kernels() noexcept;
const Kernels* avx2_kernels() noexcept;
const Kernels* avx512_kernels() noexcept;

}  // namespace pamctl::detail::eafsmc
