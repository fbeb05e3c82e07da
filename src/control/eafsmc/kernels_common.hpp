#pragma once
/// @file kernels_common.hpp
/// Pieces shared by the kernel files (kernels_*.cpp) of EAFSMC: the multiply-add and the scalar
/// tail of the fixed 2-joint pass. Not for the law.

#include <Eigen/Core>

#include "kernels.hpp"

// The x86-64 kernel tables (FMA, AVX2, AVX-512F) need GCC's or clang's target attributes.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PAMCTL_EAFSMC_X86 1
#else
#define PAMCTL_EAFSMC_X86 0
#endif

namespace pamctl::detail::eafsmc {

/// a·b + c: one rounding (fused multiply-add) when Fma, else two. The dense grid's update and
/// estimate use it on every path (the library is compiled with -ffp-contract=off, so nothing else
/// is fused behind our back).
template <bool Fma>
[[gnu::always_inline]] inline double madd(double a, double b, double c) noexcept {
  if constexpr (Fma)
    return __builtin_fma(a, b, c);
  else
    return a * b + c;
}

/// Pass2's ĥ estimates in scalars.
[[gnu::always_inline]] inline void single_estimates2(const Pass2& a, double* H) noexcept {
  const Eigen::Index k = a.k;
  for (Eigen::Index i = 0; i < k; ++i) {
    a.xis[i] = a.nu1[i];
    a.xis[k + i] = a.nu2[i];
  }
  double a1 = 0.0, a2 = 0.0;
  for (Eigen::Index i = 0; i < k; ++i) {
    a1 += a.theta_h[i] * a.xis[i];
    a2 += a.theta_h[k + i] * a.xis[k + i];
  }
  H[0] = a1;
  H[1] = a2;
}

/// A SIMD table's start: the "scalar-fma" entries under its own name and level (the table then
/// overrides the entries it has kernels for).
inline Kernels derived_table(const char* name, int level) noexcept {
  Kernels t = *scalar_fma_kernels();
  t.name = name;
  t.level = level;
  return t;
}

/// The leftover rules (l ≥ first) of the SIMD fused6 kernels and the final combination of the
/// four chains, in scalars (with the margins already updated: exhausted says whether one ran out).
template <bool Adapt, bool Fma>
[[gnu::always_inline]] inline void fused6_tail(double* th, Eigen::Index first, Eigen::Index R, const double* xo,
                                               const double* g, const double* margin, bool exhausted, const double* xn,
                                               double (&ch)[4][6], double* est, ProjectHook fix) noexcept {
  for (Eigen::Index l = first; l < R; ++l) {
    double* const row = th + l * 6;
    if constexpr (Adapt) {
      for (int c = 0; c < 6; ++c) row[c] = madd<Fma>(xo[l], g[c], row[c]);
      if (exhausted && !(margin[l] > 0.0)) fix(l);
    }
    for (int c = 0; c < 6; ++c) ch[l & 3][c] = madd<Fma>(xn[l], row[c], ch[l & 3][c]);
  }
  for (int c = 0; c < 6; ++c) est[c] = (ch[0][c] + ch[1][c]) + (ch[2][c] + ch[3][c]);
}

}  // namespace pamctl::detail::eafsmc
