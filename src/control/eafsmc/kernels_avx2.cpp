/// @file kernels_avx2.cpp
/// EAFSMC's "avx2" kernel table (kernels.hpp): the fixed 2-joint pass over Θ with 256-bit AVX2
/// registers and FMA (Kernels::pass2); every other entry is the "scalar-fma" one.

#include "kernels_common.hpp"

#if PAMCTL_EAFSMC_X86
#include <immintrin.h>

namespace pamctl::detail::eafsmc {
namespace {

/// Margins of every rule, μ_l −= ξ_l·step + eta, 4 at a time; true when one ran out (or is NaN).
__attribute__((target("avx"))) bool margins_avx(double* margin, Eigen::Index R, const double* xo, double step,
                                                double eta) noexcept {
  const __m256d st = _mm256_set1_pd(step), et = _mm256_set1_pd(eta), zero = _mm256_setzero_pd();
  __m256d ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  Eigen::Index q = 0;
  for (; q + 3 < R; q += 4) {
    const __m256d mq =
        _mm256_sub_pd(_mm256_loadu_pd(margin + q), _mm256_add_pd(_mm256_mul_pd(_mm256_loadu_pd(xo + q), st), et));
    _mm256_storeu_pd(margin + q, mq);
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(mq, zero, _CMP_GT_OQ));
  }
  bool exhausted = _mm256_movemask_pd(ok) != 0xf;
  for (; q < R; ++q) {
    margin[q] -= xo[q] * step + eta;
    exhausted |= !(margin[q] > 0.0);
  }
  return exhausted;
}

/// The pass over Θ of Kernels::pass2 with 256-bit AVX2 registers and FMA (bitwise the scalar-fma pass: the same
/// fused operations). Two rules are 12 doubles = 3 registers, lanes
/// [c0 c1 c2 c3 | c4 c5 c0' c1' | c2' c3' c4' c5'] (primes: the second rule); rules l..l+3 per
/// iteration, pairs (l, l+1) and (l+2, l+3) in two accumulator sets: the four chains.
template <bool Adapt>
__attribute__((target("avx2,fma"), always_inline)) inline void fused6_avx2_impl(
    double* th, Eigen::Index R, const double* __restrict xo, const double* __restrict g, double* margin, double step,
    double eta, const double* __restrict xn, double* __restrict est, ProjectHook fix) noexcept {
  __m256d g0 = _mm256_setzero_pd(), g1 = g0, g2 = g0;
  bool exhausted = false;
  if constexpr (Adapt) {
    g0 = _mm256_loadu_pd(g);                      // g0 g1 g2 g3
    g1 = _mm256_setr_pd(g[4], g[5], g[0], g[1]);  // g4 g5 g0 g1
    g2 = _mm256_loadu_pd(g + 2);                  // g2 g3 g4 g5
    if (margin != nullptr) exhausted = margins_avx(margin, R, xo, step, eta);
  }
  __m256d acc[2][3] = {{_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()},
                       {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()}};
  Eigen::Index l = 0;
  for (; l + 3 < R; l += 4) {
    for (int h = 0; h < 2; ++h) {  // pairs (l, l+1) and (l+2, l+3)
      const Eigen::Index q = l + 2 * h;
      __m256d(&a)[3] = acc[h];
      double* const row = th + q * 6;
      __m256d r0 = _mm256_loadu_pd(row), r1 = _mm256_loadu_pd(row + 4), r2 = _mm256_loadu_pd(row + 8);
      if constexpr (Adapt) {
        const __m256d x0 = _mm256_broadcast_sd(xo + q), x1 = _mm256_broadcast_sd(xo + q + 1);
        const __m256d xm = _mm256_blend_pd(x0, x1, 0b1100);
        r0 = _mm256_fmadd_pd(x0, g0, r0);
        r1 = _mm256_fmadd_pd(xm, g1, r1);
        r2 = _mm256_fmadd_pd(x1, g2, r2);
        _mm256_storeu_pd(row, r0);
        _mm256_storeu_pd(row + 4, r1);
        _mm256_storeu_pd(row + 8, r2);
        if (exhausted) {
          const bool ok0 = margin[q] > 0.0, ok1 = margin[q + 1] > 0.0;
          if (!(ok0 && ok1)) {
            if (!ok0) fix(q);
            if (!ok1) fix(q + 1);
            r0 = _mm256_loadu_pd(row);
            r1 = _mm256_loadu_pd(row + 4);
            r2 = _mm256_loadu_pd(row + 8);
          }
        }
      }
      const __m256d y0 = _mm256_broadcast_sd(xn + q), y1 = _mm256_broadcast_sd(xn + q + 1);
      const __m256d ym = _mm256_blend_pd(y0, y1, 0b1100);
      a[0] = _mm256_fmadd_pd(y0, r0, a[0]);
      a[1] = _mm256_fmadd_pd(ym, r1, a[1]);
      a[2] = _mm256_fmadd_pd(y1, r2, a[2]);
    }
  }
  alignas(32) double v[2][3][4];
  for (int h = 0; h < 2; ++h)
    for (int i = 0; i < 3; ++i) _mm256_store_pd(v[h][i], acc[h][i]);
  double ch[4][6];
  for (int h = 0; h < 2; ++h) {
    double* const e = ch[2 * h];
    double* const o = ch[2 * h + 1];
    for (int c = 0; c < 4; ++c) e[c] = v[h][0][c];
    e[4] = v[h][1][0];
    e[5] = v[h][1][1];
    o[0] = v[h][1][2];
    o[1] = v[h][1][3];
    for (int c = 0; c < 4; ++c) o[2 + c] = v[h][2][c];
  }
  fused6_tail<Adapt, true>(th, l, R, xo, g, margin, exhausted, xn, ch, est, fix);
}

/// Kernels::pass2: the ĥ estimates in scalars, the pass over Θ with 256-bit registers.
__attribute__((target("avx2,fma"))) void pass2_avx2(const Pass2& a, double* est, double* H) noexcept {
  single_estimates2(a, H);
  if (a.adapt)
    fused6_avx2_impl<true>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
  else
    fused6_avx2_impl<false>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
}

}  // namespace

const Kernels* avx2_kernels() noexcept {
  static const Kernels k = [] {
    Kernels t = derived_table("avx2", 1);
    t.pass2 = pass2_avx2;
    return t;
  }();
  return &k;
}

}  // namespace pamctl::detail::eafsmc

#endif  // PAMCTL_EAFSMC_X86 (elsewhere kernels.cpp defines the table as absent)
