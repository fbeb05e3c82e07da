#include "pamctl/control/eafsmc.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "../cpu_features.hpp"
#include "pamctl/fuzzy/sparse.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define PAMCTL_EAFSMC_AVX 1
#else
#define PAMCTL_EAFSMC_AVX 0
#endif

namespace pamctl {

namespace {
fuzzy::GridBasis make_grid(const fuzzy::InputPartition& p, std::size_t m) {
  return fuzzy::GridBasis(std::vector<fuzzy::InputPartition>(m, p));
}

/// a·b + c: one rounding (fused multiply-add) when Fma, else two. The dense grid's update and
/// estimate use it, with Fma = Eafsmc::fma_enabled() on every path (the library is compiled with
/// -ffp-contract=off, so nothing else is fused behind our back).
template <bool Fma>
[[gnu::always_inline]] inline double madd(double a, double b, double c) noexcept {
  if constexpr (Fma)
    return __builtin_fma(a, b, c);
  else
    return a * b + c;
}

/// Θ += ξ gᵀ on the row-major Θ (R rules × p consequents; θ_l += ξ_l g for every rule) and, with
/// margin != nullptr, μ_l −= ξ_l·step + eta. Returns true when every μ_l is still > 0 (NaN counts
/// as not).
template <bool Fma>
[[gnu::always_inline]] inline bool dense_rank1_impl(double* __restrict th, Eigen::Index R, Eigen::Index p,
                                                    const double* __restrict xi, const double* __restrict g,
                                                    double* __restrict margin, double step, double eta) noexcept {
  for (Eigen::Index l = 0; l < R; ++l) {
    const double x = xi[l];
    double* __restrict const row = th + l * p;
    for (Eigen::Index c = 0; c < p; ++c) row[c] = madd<Fma>(x, g[c], row[c]);
  }
  if (margin == nullptr) return true;
  bool ok = true;
  for (Eigen::Index l = 0; l < R; ++l) {
    margin[l] -= xi[l] * step + eta;
    ok &= margin[l] > 0.0;
  }
  return ok;
}

// Summation order of every dense Θᵀ ξ (general p, and the p = 6 kernels at every SIMD width):
// four chains, rule l into chain l mod 4, combined as (c0 + c1) + (c2 + c3). The fixed and the
// general path, and the 128-, 256- and 512-bit kernels, therefore round identically.

/// out = Θᵀ ξ (general p); ch is scratch of 3p doubles (chains 1..3; chain 0 is out).
template <bool Fma>
[[gnu::always_inline]] inline void dense_gemv_t_impl(const double* __restrict th, Eigen::Index R, Eigen::Index p,
                                                     const double* __restrict xi, double* __restrict out,
                                                     double* __restrict ch) noexcept {
  double* const c1 = ch;
  double* const c2 = ch + p;
  double* const c3 = ch + 2 * p;
  for (Eigen::Index c = 0; c < p; ++c) out[c] = c1[c] = c2[c] = c3[c] = 0.0;
  double* const chains[4] = {out, c1, c2, c3};
  for (Eigen::Index l = 0; l < R; ++l) {
    const double x = xi[l];
    const double* const row = th + l * p;
    double* const acc = chains[l & 3];
    for (Eigen::Index c = 0; c < p; ++c) acc[c] = madd<Fma>(x, row[c], acc[c]);
  }
  for (Eigen::Index c = 0; c < p; ++c) out[c] = (out[c] + c1[c]) + (c2[c] + c3[c]);
}

bool dense_rank1_plain(double* th, Eigen::Index R, Eigen::Index p, const double* xi, const double* g, double* margin,
                       double step, double eta) noexcept {
  return dense_rank1_impl<false>(th, R, p, xi, g, margin, step, eta);
}
__attribute__((target("fma"))) bool dense_rank1_fma(double* th, Eigen::Index R, Eigen::Index p, const double* xi,
                                                    const double* g, double* margin, double step, double eta) noexcept {
  return dense_rank1_impl<true>(th, R, p, xi, g, margin, step, eta);
}
bool dense_rank1(bool fma, double* th, Eigen::Index R, Eigen::Index p, const double* xi, const double* g,
                 double* margin, double step, double eta) noexcept {
  return fma ? dense_rank1_fma(th, R, p, xi, g, margin, step, eta)
             : dense_rank1_plain(th, R, p, xi, g, margin, step, eta);
}

void dense_gemv_t_plain(const double* th, Eigen::Index R, Eigen::Index p, const double* xi, double* out,
                        double* ch) noexcept {
  dense_gemv_t_impl<false>(th, R, p, xi, out, ch);
}
__attribute__((target("fma"))) void dense_gemv_t_fma(const double* th, Eigen::Index R, Eigen::Index p, const double* xi,
                                                     double* out, double* ch) noexcept {
  dense_gemv_t_impl<true>(th, R, p, xi, out, ch);
}
void dense_gemv_t(bool fma, const double* th, Eigen::Index R, Eigen::Index p, const double* xi, double* out,
                  double* ch) noexcept {
  if (fma)
    dense_gemv_t_fma(th, R, p, xi, out, ch);
  else
    dense_gemv_t_plain(th, R, p, xi, out, ch);
}

/// (The Θ and margin pointers of the kernels below are not __restrict: fix() and adapted()
/// rewrite a row and its margin through the controller.)
///
/// The fixed 2-joint step's pass over Θ (p = 6): with Adapt, rule l first moves by ξ_l(t_{k−1}) g
/// and its margin drops by ξ_l·step + eta; a rule whose margin runs out is handed to fix(l) (the
/// projection test), which may rewrite its row; then the row enters est = Θᵀ ξ(t_k). Every
/// element gets exactly the operations of dense_rank1 followed by dense_gemv_t (the same
/// chains), so the results are bitwise those of the two passes: a rule's projection depends on
/// its own row only. One pass touches each row once instead of twice.
/// One rule of fused6_impl into the chain acc.
template <bool Adapt, bool Fma, class Fix>
[[gnu::always_inline]] inline void fused6_rule(double* th, Eigen::Index l, const double* __restrict xo,
                                               const double* __restrict g, double* margin, double step, double eta,
                                               const double* __restrict xn, double* __restrict acc, Fix& fix) noexcept {
  double* const row = th + l * 6;
  if constexpr (Adapt) {
    for (int c = 0; c < 6; ++c) row[c] = madd<Fma>(xo[l], g[c], row[c]);
    if (margin != nullptr) {
      margin[l] -= xo[l] * step + eta;
      if (!(margin[l] > 0.0)) fix(l);
    }
  }
  for (int c = 0; c < 6; ++c) acc[c] = madd<Fma>(xn[l], row[c], acc[c]);
}

template <bool Adapt, bool Fma, class Fix>
[[gnu::always_inline]] inline void fused6_impl(double* th, Eigen::Index R, const double* __restrict xo,
                                               const double* __restrict g, double* margin, double step, double eta,
                                               const double* __restrict xn, double* __restrict est,
                                               Fix&& fix) noexcept {
  // Four rules per iteration, one named chain each (kept in registers), then the leftovers.
  double c0[6] = {}, c1[6] = {}, c2[6] = {}, c3[6] = {};
  Eigen::Index l = 0;
  for (; l + 3 < R; l += 4) {
    fused6_rule<Adapt, Fma>(th, l, xo, g, margin, step, eta, xn, c0, fix);
    fused6_rule<Adapt, Fma>(th, l + 1, xo, g, margin, step, eta, xn, c1, fix);
    fused6_rule<Adapt, Fma>(th, l + 2, xo, g, margin, step, eta, xn, c2, fix);
    fused6_rule<Adapt, Fma>(th, l + 3, xo, g, margin, step, eta, xn, c3, fix);
  }
  double* const ch[4] = {c0, c1, c2, c3};
  for (; l < R; ++l) fused6_rule<Adapt, Fma>(th, l, xo, g, margin, step, eta, xn, ch[l & 3], fix);
  for (int c = 0; c < 6; ++c) est[c] = (c0[c] + c1[c]) + (c2[c] + c3[c]);
}

/// fused6_impl without FMA (the level-0 kernel of CPUs without FMA) and with it.
template <bool Adapt, class Fix>
void fused6(double* th, Eigen::Index R, const double* xo, const double* g, double* margin, double step, double eta,
            const double* xn, double* est, Fix&& fix) noexcept {
  fused6_impl<Adapt, false>(th, R, xo, g, margin, step, eta, xn, est, fix);
}
template <bool Adapt, class Fix>
__attribute__((target("fma"))) void fused6_fma(double* th, Eigen::Index R, const double* xo, const double* g,
                                               double* margin, double step, double eta, const double* xn, double* est,
                                               Fix&& fix) noexcept {
  fused6_impl<Adapt, true>(th, R, xo, g, margin, step, eta, xn, est, fix);
}

/// The leftover rules (l ≥ first) of the SIMD kernels and the final combination, in scalars.
template <bool Adapt, bool Fma, class Fix>
inline __attribute__((always_inline)) void fused6_tail(double* th, Eigen::Index first, Eigen::Index R, const double* xo,
                                                       const double* g, const double* margin, bool exhausted,
                                                       const double* xn, double (&ch)[4][6], double* est,
                                                       Fix&& fix) noexcept {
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

#if PAMCTL_EAFSMC_AVX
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

/// fused6 with 256-bit AVX2 registers and FMA (bitwise fused6_fma: the same fused operations).
/// Two rules are 12 doubles = 3 registers, lanes
/// [c0 c1 c2 c3 | c4 c5 c0' c1' | c2' c3' c4' c5'] (primes: the second rule); rules l..l+3 per
/// iteration, pairs (l, l+1) and (l+2, l+3) in two accumulator sets: the four chains of fused6.
template <bool Adapt, class Fix>
__attribute__((target("avx2,fma"))) void fused6_avx(double* th, Eigen::Index R, const double* __restrict xo,
                                                    const double* __restrict g, double* margin, double step, double eta,
                                                    const double* __restrict xn, double* __restrict est,
                                                    Fix&& fix) noexcept {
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

/// The margins with 512-bit registers, 8 at a time.
__attribute__((target("avx512f"))) bool margins_avx512(double* margin, Eigen::Index R, const double* xo, double step,
                                                       double eta) noexcept {
  const __m512d st = _mm512_set1_pd(step), et = _mm512_set1_pd(eta), zero = _mm512_setzero_pd();
  __mmask8 ok = 0xff;
  Eigen::Index q = 0;
  for (; q + 7 < R; q += 8) {
    const __m512d mq =
        _mm512_sub_pd(_mm512_loadu_pd(margin + q), _mm512_add_pd(_mm512_mul_pd(_mm512_loadu_pd(xo + q), st), et));
    _mm512_storeu_pd(margin + q, mq);
    ok &= _mm512_cmp_pd_mask(mq, zero, _CMP_GT_OQ);
  }
  bool exhausted = ok != 0xff;
  for (; q < R; ++q) {
    margin[q] -= xo[q] * step + eta;
    exhausted |= !(margin[q] > 0.0);
  }
  return exhausted;
}

/// update_two's single-input part (ĥ_1, ĥ_2, k ≤ 8 rules each, θ_h column-major k × 2) with
/// 512-bit registers, lane-wise the scalar loops' operations: θ_h,j += h_j ξ_j(t_{k−1}); true when
/// every θ_h entry is finite.
__attribute__((target("avx512f"))) bool theta_h_step_avx512(double* th, const double* xis, Eigen::Index k, double h1,
                                                            double h2) noexcept {
  const auto mk = static_cast<__mmask8>((1u << k) - 1u);
  const __m512d t1 =
      _mm512_add_pd(_mm512_maskz_loadu_pd(mk, th), _mm512_mul_pd(_mm512_set1_pd(h1), _mm512_maskz_loadu_pd(mk, xis)));
  const __m512d t2 = _mm512_add_pd(_mm512_maskz_loadu_pd(mk, th + k),
                                   _mm512_mul_pd(_mm512_set1_pd(h2), _mm512_maskz_loadu_pd(mk, xis + k)));
  _mm512_mask_storeu_pd(th, mk, t1);
  _mm512_mask_storeu_pd(th + k, mk, t2);
  // |t| ≤ DBL_MAX is false for ±inf and NaN (and true for the zero lanes).
  const __m512i abs = _mm512_set1_epi64(0x7fffffffffffffffLL);
  const __m512d big = _mm512_set1_pd(std::numeric_limits<double>::max());
  const __mmask8 ok1 =
      _mm512_cmp_pd_mask(_mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(t1), abs)), big, _CMP_LE_OQ);
  const __mmask8 ok2 =
      _mm512_cmp_pd_mask(_mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(t2), abs)), big, _CMP_LE_OQ);
  return (ok1 & ok2) == 0xff;
}

/// ξ_j(t_k) = ν_j (the grid's normalised memberships, shared) into xis, and ĥ_j = Σ_a θ_h(a, j)
/// ξ_j(a) in index order (the products lane-wise, the sum sequential as in the scalar loop).
__attribute__((target("avx512f"))) void single_estimates_avx512(const double* nu1, const double* nu2, double* xis,
                                                                const double* th, Eigen::Index k, double& H1,
                                                                double& H2) noexcept {
  const auto mk = static_cast<__mmask8>((1u << k) - 1u);
  const __m512d x1 = _mm512_maskz_loadu_pd(mk, nu1), x2 = _mm512_maskz_loadu_pd(mk, nu2);
  _mm512_mask_storeu_pd(xis, mk, x1);
  _mm512_mask_storeu_pd(xis + k, mk, x2);
  alignas(64) double p1[8], p2[8];
  _mm512_store_pd(p1, _mm512_mul_pd(_mm512_maskz_loadu_pd(mk, th), x1));
  _mm512_store_pd(p2, _mm512_mul_pd(_mm512_maskz_loadu_pd(mk, th + k), x2));
  double a1 = 0.0, a2 = 0.0;
  for (Eigen::Index a = 0; a < k; ++a) {
    a1 += p1[a];
    a2 += p2[a];
  }
  H1 = a1;
  H2 = a2;
}

/// One group of fused6_avx512: rules l..l+n−1 (n ≤ 4; n < 4 only for the last group, whose lanes
/// past 6n are masked off by k0..k2), ξ(t_{k−1}) in x and ξ(t_k) in y (lanes 0..n−1), into the
/// accumulators a0..a2 (masked adds: the lanes of absent rules keep their bits).
template <bool Adapt, class Fix>
__attribute__((target("avx512f"), always_inline)) inline void fused6_group512(
    double* th, Eigen::Index l, Eigen::Index n, __mmask8 k0, __mmask8 k1, __mmask8 k2, __m512d x, __m512d y, __m512d g0,
    __m512d g1, __m512d g2, const double* margin, bool exhausted, Fix& fix, __m512d& a0, __m512d& a1,
    __m512d& a2) noexcept {
  const __m512i i0 = _mm512_setr_epi64(0, 0, 0, 0, 0, 0, 1, 1);
  const __m512i i1 = _mm512_setr_epi64(1, 1, 1, 1, 2, 2, 2, 2);
  const __m512i i2 = _mm512_setr_epi64(2, 2, 3, 3, 3, 3, 3, 3);
  double* const row = th + l * 6;
  __m512d r0 = _mm512_maskz_loadu_pd(k0, row), r1 = _mm512_maskz_loadu_pd(k1, row + 8),
          r2 = _mm512_maskz_loadu_pd(k2, row + 16);
  if constexpr (Adapt) {
    r0 = _mm512_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i0, x), g0, r0);
    r1 = _mm512_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i1, x), g1, r1);
    r2 = _mm512_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i2, x), g2, r2);
    _mm512_mask_storeu_pd(row, k0, r0);
    _mm512_mask_storeu_pd(row + 8, k1, r1);
    _mm512_mask_storeu_pd(row + 16, k2, r2);
    if (exhausted) {
      bool any = false;
      for (Eigen::Index q = l; q < l + n; ++q)
        if (!(margin[q] > 0.0)) {
          fix(q);
          any = true;
        }
      if (any) {
        r0 = _mm512_maskz_loadu_pd(k0, row);
        r1 = _mm512_maskz_loadu_pd(k1, row + 8);
        r2 = _mm512_maskz_loadu_pd(k2, row + 16);
      }
    }
  }
  a0 = _mm512_mask3_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i0, y), r0, a0, k0);
  a1 = _mm512_mask3_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i1, y), r1, a1, k1);
  a2 = _mm512_mask3_fmadd_pd(_mm512_maskz_permutexvar_pd(0xff, i2, y), r2, a2, k2);
}

/// fused6 with 512-bit AVX-512F registers and FMA (bitwise fused6_fma). Four rules are 24 doubles =
/// 3 registers, lanes [r0: c0..c5, r1: c0 c1 | r1: c2..c5, r2: c0..c3 | r2: c4 c5, r3: c0..c5]:
/// the four chains of fused6 are lane ranges of three accumulators; ξ_l and g are spread over
/// the lanes by permutes. The last 1–3 rules are a masked group, and the chains are combined in
/// registers: est gets 8 doubles (the 6 estimates, then 2 unspecified).
template <bool Adapt, class Fix>
__attribute__((target("avx512f"))) void fused6_avx512(double* th, Eigen::Index R, const double* __restrict xo,
                                                      const double* __restrict g, double* margin, double step,
                                                      double eta, const double* __restrict xn, double* __restrict est,
                                                      Fix&& fix) noexcept {
  __m512d g0 = _mm512_setzero_pd(), g1 = g0, g2 = g0;
  bool exhausted = false;
  if constexpr (Adapt) {
    g0 = _mm512_setr_pd(g[0], g[1], g[2], g[3], g[4], g[5], g[0], g[1]);
    g1 = _mm512_setr_pd(g[2], g[3], g[4], g[5], g[0], g[1], g[2], g[3]);
    g2 = _mm512_setr_pd(g[4], g[5], g[0], g[1], g[2], g[3], g[4], g[5]);
    if (margin != nullptr) exhausted = margins_avx512(margin, R, xo, step, eta);
  }
  __m512d a0 = _mm512_setzero_pd(), a1 = a0, a2 = a0;
  Eigen::Index l = 0;
  for (; l + 3 < R; l += 4) {
    // ξ_l..ξ_{l+3} in lanes 0–3 (a broadcast load: no ALU operation, forwarded from a wider store).
    const __m512d x = _mm512_maskz_broadcast_f64x4(0xff, _mm256_loadu_pd(xo + l));
    const __m512d y = _mm512_maskz_broadcast_f64x4(0xff, _mm256_loadu_pd(xn + l));
    fused6_group512<Adapt>(th, l, 4, 0xff, 0xff, 0xff, x, y, g0, g1, g2, margin, exhausted, fix, a0, a1, a2);
  }
  if (l < R) {
    const Eigen::Index n = R - l;  // 1..3
    const auto lanes = [](Eigen::Index c) {
      return static_cast<__mmask8>(c <= 0 ? 0u : (c >= 8 ? 0xffu : (1u << c) - 1u));
    };
    const auto kn = static_cast<__mmask8>((1u << n) - 1u);
    fused6_group512<Adapt>(th, l, n, lanes(6 * n), lanes(6 * n - 8), lanes(6 * n - 16),
                           _mm512_maskz_loadu_pd(kn, xo + l), _mm512_maskz_loadu_pd(kn, xn + l), g0, g1, g2, margin,
                           exhausted, fix, a0, a1, a2);
  }
  // Chain q = lanes 6q..6q+5 of [a0 a1 a2]; est = (ch0 + ch1) + (ch2 + ch3) lane-wise.
  const __m512d c0 = a0;
  const __m512d c1 = _mm512_maskz_permutex2var_pd(0xff, a0, _mm512_setr_epi64(6, 7, 8, 9, 10, 11, 0, 0), a1);
  const __m512d c2 = _mm512_maskz_permutex2var_pd(0xff, a1, _mm512_setr_epi64(4, 5, 6, 7, 8, 9, 0, 0), a2);
  const __m512d c3 = _mm512_maskz_permutexvar_pd(0xff, _mm512_setr_epi64(2, 3, 4, 5, 6, 7, 0, 0), a2);
  _mm512_storeu_pd(est, _mm512_add_pd(_mm512_add_pd(c0, c1), _mm512_add_pd(c2, c3)));
}

/// The sparse merged pass (Eafsmc::sparse_adapt_and_estimate) for P = m + m² consequents known
/// at compile time, with 512-bit registers: a row is ⌈P/8⌉ registers (the last one masked) and
/// the P estimate sums stay in registers for the whole pass (the 128-bit loop keeps them in
/// memory). adapted(l, v) does the scalar rest of a rule's update (margin, projection, box) and
/// returns true when it may have rewritten the row. Same operations per element, same order of
/// the rules: bitwise the scalar pass.
template <int P, class Adapted>
__attribute__((target("avx512f"))) void sparse_pass_avx512(double* th, const std::uint32_t* pi, const double* pv,
                                                           std::size_t np, const std::uint32_t* ni, const double* nv,
                                                           std::size_t nn, const double* __restrict g,
                                                           double* __restrict est, Adapted&& adapted) noexcept {
  constexpr int V = (P + 7) / 8;
  constexpr auto kTail = static_cast<__mmask8>(P % 8 == 0 ? 0xffu : (1u << (P % 8)) - 1u);
  __m512d gv[V], acc[V], r[V];
  for (int v = 0; v < V; ++v) {
    const __mmask8 mk = v == V - 1 ? kTail : static_cast<__mmask8>(0xff);
    gv[v] = _mm512_maskz_loadu_pd(mk, g + 8 * v);
    acc[v] = _mm512_setzero_pd();
    r[v] = acc[v];
  }
  constexpr std::uint32_t kEnd = 0xffffffffu;
  std::size_t i = 0, j = 0;
  while (i < np || j < nn) {
    const std::uint32_t li = i < np ? pi[i] : kEnd, lj = j < nn ? ni[j] : kEnd;
    const std::uint32_t l = std::min(li, lj);
    double* const row = th + static_cast<std::size_t>(l) * P;
    bool loaded = false;
    if (li == l) {
      const double x = pv[i++];
      const __m512d xv = _mm512_set1_pd(x);
      for (int v = 0; v < V; ++v) {
        const __mmask8 mk = v == V - 1 ? kTail : static_cast<__mmask8>(0xff);
        r[v] = _mm512_add_pd(_mm512_maskz_loadu_pd(mk, row + 8 * v), _mm512_mul_pd(xv, gv[v]));
        _mm512_mask_storeu_pd(row + 8 * v, mk, r[v]);
      }
      loaded = !adapted(l, x);
    }
    if (lj == l) {
      const __m512d wv = _mm512_set1_pd(nv[j++]);
      for (int v = 0; v < V; ++v) {
        const __mmask8 mk = v == V - 1 ? kTail : static_cast<__mmask8>(0xff);
        if (!loaded) r[v] = _mm512_maskz_loadu_pd(mk, row + 8 * v);
        acc[v] = _mm512_add_pd(acc[v], _mm512_mul_pd(wv, r[v]));
      }
    }
  }
  for (int v = 0; v < V; ++v)
    _mm512_mask_storeu_pd(est + 8 * v, v == V - 1 ? kTail : static_cast<__mmask8>(0xff), acc[v]);
}

#endif

/// True when this CPU has fused multiply-add (FMA3).
bool cpu_fma() noexcept {
  const detail::CpuFeatures& f = detail::cpu_features();
  return PAMCTL_EAFSMC_AVX && f.fma;
}

/// The widest kernel this CPU runs: 2 = AVX-512F, 1 = AVX2 (both with FMA), 0 = scalar/128-bit.
int cpu_simd_level() noexcept {
  const detail::CpuFeatures& f = detail::cpu_features();
  if (!cpu_fma()) return 0;
  return f.avx512f ? 2 : (f.avx2 ? 1 : 0);
}
}  // namespace

Eafsmc::Eafsmc(const EafsmcConfig& c)
    : Controller(c.lambda),
      c_(c),
      grid_(make_grid(c.mf_grid, static_cast<std::size_t>(c.lambda.size()))),
      single_(make_grid(c.mf_single, 1)),
      ws_grid_(grid_.make_workspace()),
      ws_single_(single_.make_workspace()) {
  const Eigen::Index m = c_.lambda.size();
  const auto R = static_cast<Eigen::Index>(grid_.rule_count());
  const auto k = static_cast<Eigen::Index>(single_.rule_count());
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("eafsmc: " + what);
  };
  need(m >= 1, "needs at least one joint");
  need((c_.lambda.array() > 0).all(), "lambda must be > 0");
  need(c_.chi_f.size() == m && c_.chi_h.size() == m, "chi_f and chi_h need one entry per joint");
  need(c_.chi_b.rows() == m && c_.chi_b.cols() == m, "chi_b must be m x m");
  need(c_.B0.rows() == m && c_.B0.cols() == m, "B0 must be m x m");
  need((c_.chi_f.array() >= 0).all() && (c_.chi_b.array() >= 0).all() && (c_.chi_h.array() >= 0).all(),
       "adaptation gains must be >= 0");
  need(c_.robust_K.size() == m && c_.robust_phi.size() == m, "robust K and boundary layer need one entry per joint");
  need((c_.robust_K.array() >= 0).all() && (c_.robust_phi.array() > 0).all(), "robust K >= 0, boundary layer > 0");
  need(std::isfinite(c_.theta_f_max) && std::isfinite(c_.theta_h_max) && c_.theta_f_max >= 0 && c_.theta_h_max >= 0,
       "theta_f_max and theta_h_max must be >= 0 (0 = no box)");
  need(c_.theta_f_max == 0 || std::abs(c_.theta_f0) <= c_.theta_f_max,
       "theta_f0 must lie inside [-theta_f_max, theta_f_max]");
  need(c_.theta_h_max == 0 || std::abs(c_.theta_h0) <= c_.theta_h_max,
       "theta_h0 must lie inside [-theta_h_max, theta_h_max]");
  box_ = c_.theta_f_max > 0 || c_.theta_h_max > 0;
  if (c_.projection) {
    need(c_.sigma_min > 0 && c_.sigma_max > c_.sigma_min && c_.skew_max >= 0,
         "projection needs 0 < sigma_min < sigma_max and skew_max >= 0");
    const Eigen::MatrixXd S0 = 0.5 * (c_.B0 + c_.B0.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S0);
    need(es.eigenvalues().minCoeff() >= c_.sigma_min - 1e-12 && es.eigenvalues().maxCoeff() <= c_.sigma_max + 1e-12,
         "B0's symmetric part must have eigenvalues in [sigma_min, sigma_max]");
  }
  st_.grid = ThetaMatrix::Zero(R, m + m * m);
  st_.theta_h = Eigen::MatrixXd::Zero(k, m);
  margin_ = Eigen::VectorXd::Zero(R);
  lyap_acc_ = Eigen::VectorXd::Zero(m + m * m);
  // Rounding allowances of the margin bookkeeping (see the @system block): inside P every entry
  // of B_l is at most σ_max + κ in magnitude, so one update's rounding error has Frobenius norm
  // ≤ m · 2⁻⁵³ (σ_max + κ) (taken ×4); an exact d(B_l) is trusted to 1e-12 of the same scale.
  const double scale = static_cast<double>(m) * (1.0 + std::abs(c_.sigma_max) + std::abs(c_.skew_max));
  margin_eta_ = 4.0 * 1.1102230246251565e-16 * scale;
  margin_slack_ = 1e-12 * scale;
  pB_ = Eigen::MatrixXd::Zero(m, m);
  pS_ = pB_;
  pA_ = pB_;
  pmu_ = Eigen::VectorXd::Zero(m);
  pV_ = pB_;
  pT_ = pB_;
  pLU_ = pB_;
  chi_grid_ = Eigen::VectorXd::Zero(m + m * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    chi_grid_[j] = c_.chi_f[j];
    for (Eigen::Index q = 0; q < m; ++q) chi_grid_[m + j * m + q] = c_.chi_b(j, q);
  }
  est_ = Eigen::VectorXd::Zero(m + m * m);
  est_chains_ = Eigen::VectorXd::Zero(3 * (m + m * m));
  gain_ = Eigen::VectorXd::Zero(m + m * m);
  reset_state();
  ref_ = st_;
  for (auto* v : {&e_, &de_, &F_, &H_, &rhs_, &tau_, &s_prev_}) *v = Eigen::VectorXd::Zero(m);
  xi_ = Eigen::VectorXd::Zero(R);
  xi_next_ = xi_;
  fma_ = cpu_fma();
  simd_ = cpu_simd_level();
  B_ = Eigen::MatrixXd::Zero(m, m);
  xis_ = Eigen::MatrixXd::Zero(k, m);
  share_single_ = c_.mf_single == c_.mf_grid;
  need(c_.sparse_threshold >= 0.0 && c_.sparse_threshold < 1.0, "sparse_threshold must be in [0, 1)");
  need(c_.sparse_rule_threshold >= 0.0 && c_.sparse_rule_threshold < 1.0, "sparse_rule_threshold must be in [0, 1)");
  sparse_ = c_.sparse_threshold > 0.0;
  if (sparse_) {
    sxi_ = fuzzy::make_sparse_basis(grid_);
    sxi_next_ = fuzzy::make_sparse_basis(grid_);
  }
  fixed_two_ = m == 2 && !sparse_;
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("F" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("H" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) internal_names_.push_back("B" + std::to_string(j + 1) + std::to_string(q + 1));
  internal_names_.push_back("detB");
  if (c_.log_lyapunov)
    for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("V" + std::to_string(j + 1));
}

void Eafsmc::limit_simd(int level) noexcept { simd_ = fma_ ? std::clamp(std::min(level, cpu_simd_level()), 0, 2) : 0; }

void Eafsmc::use_fma(bool on) noexcept {
  fma_ = on && cpu_fma();
  if (!fma_) simd_ = 0;
}

std::size_t Eafsmc::rule_count() const noexcept {
  const std::size_t m = static_cast<std::size_t>(lambda_.size());
  return (m + 1) * grid_.rule_count() + single_.rule_count();
}

void Eafsmc::set_lyapunov_reference(const EafsmcState& theta_star) {
  if (theta_star.grid.rows() != st_.grid.rows() || theta_star.grid.cols() != st_.grid.cols() ||
      theta_star.theta_h.rows() != st_.theta_h.rows() || theta_star.theta_h.cols() != st_.theta_h.cols())
    throw std::invalid_argument("eafsmc: Lyapunov reference has the wrong shape");
  ref_ = theta_star;
}

void Eafsmc::reset_state() {
  const Eigen::Index n = lambda_.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    st_.grid.col(j).setConstant(c_.theta_f0);
    for (Eigen::Index q = 0; q < n; ++q) st_.grid.col(n + j * n + q).setConstant(c_.B0(j, q));
  }
  st_.theta_h.setConstant(c_.theta_h0);
  // Every rule starts at B0: one exact margin for all.
  if (c_.projection && st_.grid.rows() > 0) margin_.setConstant(rule_margin(0));
}

void Eafsmc::reset(const Measurement& m, const ReferenceSample& r) {
  reset_state();
  compute_surface(m, r, e_, de_);
  tau_.setZero();
  projections_ = 0;
  started_ = false;
}

double Eafsmc::rule_margin(Eigen::Index l) noexcept {
  // d(B_l) = min(λ_min(S) − σ_min, σ_max − λ_max(S), κ − ‖A‖_F), S = sym(B_l), A = skew(B_l).
  const Eigen::Index m = lambda_.size();
  const auto& G = st_.grid;
  const double lo = c_.sigma_min, hi = c_.sigma_max;
  double lmin, lmax, an;
  if (m == 2) {
    const double a = G(l, 2), d = G(l, 5), b = 0.5 * (G(l, 3) + G(l, 4)), w = 0.5 * (G(l, 3) - G(l, 4));
    const double mean = 0.5 * (a + d), h = 0.5 * (a - d), rad = std::sqrt(h * h + b * b);
    lmin = mean - rad;
    lmax = mean + rad;
    an = std::sqrt(2.0) * std::abs(w);
  } else {
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index q = 0; q < m; ++q) pB_(j, q) = G(l, m + j * m + q);
    pS_ = 0.5 * (pB_ + pB_.transpose());
    pA_ = 0.5 * (pB_ - pB_.transpose());
    an = pA_.norm();
    symmetric_eigen(pS_, pmu_, pV_);
    lmin = pmu_.minCoeff();
    lmax = pmu_.maxCoeff();
  }
  return std::min({lmin - lo, hi - lmax, c_.skew_max - an}) - margin_slack_;
}

// Inlined into update() and update_two() (a call per step costs more than the loop).
[[gnu::always_inline]] inline void Eafsmc::prepare_margin_step() noexcept {
  const Eigen::Index m = lambda_.size();
  // ‖G_b‖_F rounded up (the relative 1e-12 covers the rounding of the norm and of ξ_l · it).
  // A plain loop in index order: update_two computes the same sum for m = 2.
  double ss = 0.0;
  for (Eigen::Index c = m; c < m + m * m; ++c) ss += gain_[c] * gain_[c];
  margin_step_ = std::sqrt(ss) * (1.0 + 1e-12);
}

void Eafsmc::dense_adapt() noexcept {
  // θ_l += ξ_l(t_{k−1}) · [χ s (τ)] for every rule l (ξ in xi_), the margins of the projection
  // test, the projection of the rules whose margin ran out, the box clamp.
  double* const mg = c_.projection ? margin_.data() : nullptr;
  if (!dense_rank1(fma_, st_.grid.data(), st_.grid.rows(), st_.grid.cols(), xi_.data(), gain_.data(), mg, margin_step_,
                   margin_eta_))
    for (Eigen::Index l = 0; l < margin_.size(); ++l)
      if (!(margin_[l] > 0.0)) project_rule(l);
  if (box_) clamp_box();
}

void Eafsmc::clamp_box() noexcept {
  const Eigen::Index m = lambda_.size();
  if (c_.theta_f_max > 0.0) {
    const double b = c_.theta_f_max;
    for (Eigen::Index l = 0; l < st_.grid.rows(); ++l)
      for (Eigen::Index j = 0; j < m; ++j) st_.grid(l, j) = std::clamp(st_.grid(l, j), -b, b);
  }
  if (c_.theta_h_max > 0.0) st_.theta_h = st_.theta_h.cwiseMax(-c_.theta_h_max).cwiseMin(c_.theta_h_max);
}

void Eafsmc::project_rule(Eigen::Index l) noexcept {
  const Eigen::Index m = lambda_.size();
  auto& G = st_.grid;
  if (m == 2) {
    const double b11 = G(l, 2), b12 = G(l, 3), b21 = G(l, 4), b22 = G(l, 5);
    const double a = b11, d = b22, b = 0.5 * (b12 + b21);
    double w = 0.5 * (b12 - b21);
    const double lo = c_.sigma_min, hi = c_.sigma_max;
    const double wmax = c_.skew_max / std::sqrt(2.0);  // ‖[[0, w], [−w, 0]]‖_F = √2 |w|
    const bool sym_ok =
        a >= lo && d >= lo && (a - lo) * (d - lo) >= b * b && a <= hi && d <= hi && (hi - a) * (hi - d) >= b * b;
    const bool skew_ok = std::abs(w) <= wmax;
    if (sym_ok && skew_ok) {
      margin_[l] = rule_margin(l);
      return;
    }
    ++projections_;
    double na = a, nb = b, nd = d;
    if (!sym_ok) {
      const double mean = 0.5 * (a + d), rad = std::hypot(0.5 * (a - d), b);
      const double mu1 = mean + rad, mu2 = mean - rad;
      const double c1 = std::clamp(mu1, lo, hi), c2 = std::clamp(mu2, lo, hi);
      if (!(rad > 0.0)) {
        na = nd = c1;
        nb = 0.0;
      } else {
        // S = μ1 P1 + μ2 P2 with the spectral projector P1 = (S − μ2 I)/(μ1 − μ2), written with
        // μ1 − μ2 = 2 rad so that every entry stays in [−1, 1] (no cancellation when rad ≪ mean).
        const double p11 = 0.5 + (a - d) / (4.0 * rad), p22 = 0.5 - (a - d) / (4.0 * rad), p12 = b / (2.0 * rad);
        na = c2 + (c1 - c2) * p11;
        nb = (c1 - c2) * p12;
        nd = c2 + (c1 - c2) * p22;
      }
    }
    if (!skew_ok) w = std::copysign(wmax, w);
    G(l, 2) = na;
    G(l, 3) = nb + w;
    G(l, 4) = nb - w;
    G(l, 5) = nd;
    margin_[l] = -margin_slack_;  // on the boundary of P now: test exactly at its next update
    return;
  }
  // General m: eigen-decompose the symmetric part (cyclic Jacobi on preallocated matrices).
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) pB_(j, q) = G(l, m + j * m + q);
  pS_ = 0.5 * (pB_ + pB_.transpose());
  pA_ = 0.5 * (pB_ - pB_.transpose());
  // Fast test first (Cholesky of S − σ_min I and σ_max I − S): most rules are inside P.
  if (pA_.norm() <= c_.skew_max && positive_definite_shift(pS_, c_.sigma_min, 1.0) &&
      positive_definite_shift(pS_, c_.sigma_max, -1.0)) {
    margin_[l] = rule_margin(l);
    return;
  }
  symmetric_eigen(pS_, pmu_, pV_);
  pT_.col(0) = pmu_;  // eigenvalues before clipping
  pmu_ = pmu_.cwiseMax(c_.sigma_min).cwiseMin(c_.sigma_max);
  const double an = pA_.norm();
  if ((pT_.col(0) - pmu_).cwiseAbs().maxCoeff() == 0.0 && an <= c_.skew_max) {
    margin_[l] =
        std::min({pmu_.minCoeff() - c_.sigma_min, c_.sigma_max - pmu_.maxCoeff(), c_.skew_max - an}) - margin_slack_;
    return;
  }
  ++projections_;
  pT_.noalias() = pV_ * pmu_.asDiagonal();
  pS_.noalias() = pT_.lazyProduct(pV_.transpose());
  if (an > c_.skew_max) pA_ *= c_.skew_max / an;
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) G(l, m + j * m + q) = pS_(j, q) + pA_(j, q);
  margin_[l] = -margin_slack_;  // on the boundary of P now: test exactly at its next update
}

bool Eafsmc::positive_definite_shift(const Eigen::MatrixXd& S, double shift, double sign) noexcept {
  // Cholesky of sign·(S − shift I) in pLU_ (semidefinite accepted: eigenvalues on the bound are
  // inside P); no allocation.
  const Eigen::Index m = S.rows();
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) pLU_(i, j) = sign * (S(i, j) - (i == j ? shift : 0.0));
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = pLU_(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= pLU_(j, k) * pLU_(j, k);
    if (!(d > 1e-14 * (1.0 + std::abs(shift)))) return false;
    const double r = std::sqrt(d);
    pLU_(j, j) = r;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = pLU_(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= pLU_(i, k) * pLU_(j, k);
      pLU_(i, j) = v / r;
    }
  }
  return true;
}

void Eafsmc::symmetric_eigen(Eigen::MatrixXd& A, Eigen::VectorXd& w, Eigen::MatrixXd& V) noexcept {
  // Cyclic Jacobi rotations (A is destroyed): allocation-free and accurate for small m.
  const Eigen::Index m = A.rows();
  V.setIdentity();
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0.0;
    for (Eigen::Index p = 0; p < m; ++p)
      for (Eigen::Index q = p + 1; q < m; ++q) off += A(p, q) * A(p, q);
    if (off <= 1e-30 * (A.squaredNorm() + 1e-300)) break;
    for (Eigen::Index p = 0; p < m; ++p) {
      for (Eigen::Index q = p + 1; q < m; ++q) {
        if (A(p, q) == 0.0) continue;
        const double theta = (A(q, q) - A(p, p)) / (2.0 * A(p, q));
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (Eigen::Index k = 0; k < m; ++k) {  // A ← Jᵀ A J
          const double akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - s * akq;
          A(k, q) = s * akp + c * akq;
        }
        for (Eigen::Index k = 0; k < m; ++k) {
          const double apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - s * aqk;
          A(q, k) = s * apk + c * aqk;
        }
        for (Eigen::Index k = 0; k < m; ++k) {
          const double vkp = V(k, p), vkq = V(k, q);
          V(k, p) = c * vkp - s * vkq;
          V(k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  w = A.diagonal();
}

double Eafsmc::solve_in_place(const Eigen::MatrixXd& B, const Eigen::VectorXd& rhs, Eigen::VectorXd& x) noexcept {
  // Gaussian elimination with partial pivoting on preallocated copies; returns det(B).
  const Eigen::Index m = B.rows();
  pLU_ = B;
  x = rhs;
  double det = 1.0;
  for (Eigen::Index k = 0; k < m; ++k) {
    Eigen::Index piv = k;
    for (Eigen::Index i = k + 1; i < m; ++i)
      if (std::abs(pLU_(i, k)) > std::abs(pLU_(piv, k))) piv = i;
    if (pLU_(piv, k) == 0.0) return 0.0;
    if (piv != k) {
      pLU_.row(k).swap(pLU_.row(piv));
      std::swap(x[k], x[piv]);
      det = -det;
    }
    det *= pLU_(k, k);
    for (Eigen::Index i = k + 1; i < m; ++i) {
      const double f = pLU_(i, k) / pLU_(k, k);
      for (Eigen::Index c = k; c < m; ++c) pLU_(i, c) -= f * pLU_(k, c);
      x[i] -= f * x[k];
    }
  }
  for (Eigen::Index k = m - 1; k >= 0; --k) {
    double v = x[k];
    for (Eigen::Index c = k + 1; c < m; ++c) v -= pLU_(k, c) * x[c];
    x[k] = v / pLU_(k, k);
  }
  return det;
}

ControlStatus Eafsmc::update_two(double t, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  // The general update below for m = 2 joints and the dense grid, written out in scalars and
  // fixed-size kernels (p = 6 consequents per rule); same operations, same order of the steps.
  // The grid adaptation (step 1) is deferred into the estimate pass of step 3 (fused6: one pass
  // over Θ, bitwise the same result); on an early return after step 1 it is applied alone.
  const Eigen::Index k = xis_.rows();
  double* const xis = xis_.data();  // k × 2, column-major: ξ_1 then ξ_2
  double* const th = st_.theta_h.data();
  // 1. Adaptation over the last period (θ_h now, the grid below).
  bool adapt = false;
  if (started_ && !adaptation_frozen()) {
    const double dt = t - t_prev_;
    const double g = (c_.printed_sign ? -1.0 : 1.0) * dt;
    const double s1 = s_prev_[0], s2 = s_prev_[1];
    const double t1 = c_.tau_in_b_law ? tau_[0] : 1.0, t2 = c_.tau_in_b_law ? tau_[1] : 1.0;
    const double* const chi = chi_grid_.data();
    double* const gn = gain_.data();
    gn[0] = g * chi[0] * s1;
    gn[1] = g * chi[1] * s2;
    gn[2] = g * chi[2] * s1 * t1;
    gn[3] = g * chi[3] * s1 * t2;
    gn[4] = g * chi[4] * s2 * t1;
    gn[5] = g * chi[5] * s2 * t2;
    const double h1 = g * c_.chi_h[0] * s1, h2 = g * c_.chi_h[1] * s2;
    bool finite = true;
#if PAMCTL_EAFSMC_AVX
    if (simd_ == 2 && k <= 8) {
      finite = theta_h_step_avx512(th, xis, k, h1, h2);
    } else
#endif
    {
      for (Eigen::Index a = 0; a < k; ++a) {
        th[a] += h1 * xis[a];
        th[k + a] += h2 * xis[k + a];
        finite &= std::isfinite(th[a]) && std::isfinite(th[k + a]);
      }
    }
    for (int c = 0; c < 6; ++c) finite &= std::isfinite(gn[c]);
    if (!finite) return ControlStatus::NonFinite;
    if (c_.projection) prepare_margin_step();
    adapt = true;
  }
  // The grid update alone (dense_adapt) with the box clamp, or on an early return below.
  if (adapt && box_) {
    dense_adapt();
    adapt = false;
  }

  // 2. Surface and fuzzy bases at t_k (ξ(t_k) into xi_next_: xi_ still holds ξ(t_{k−1})).
  const double l1 = lambda_[0], l2 = lambda_[1];
  const double e1 = m.q[0] - r.q[0], e2 = m.q[1] - r.q[1];
  const double de1 = m.dq[0] - r.dq[0], de2 = m.dq[1] - r.dq[1];
  const double s1 = de1 + l1 * e1, s2 = de2 + l2 * e2;
  s_[0] = s1;
  s_[1] = s2;
  const double sv[2] = {s1, s2};
  const double fired =
      grid_.eval(std::span<const double>(sv, 2),
                 std::span<double>(xi_next_.data(), static_cast<std::size_t>(xi_next_.size())), ws_grid_);
  auto out_of_range = [&] {
    if (adapt) dense_adapt();
    xi_.swap(xi_next_);
    return ControlStatus::InputOutOfRange;
  };
  if (!(fired > 0.0)) return out_of_range();
  double H1 = 0.0, H2 = 0.0;
  bool have_h = false;
  if (share_single_) {
    const double* const mu1 = grid_.normalized_memberships(ws_grid_, 0).data();
    const double* const mu2 = grid_.normalized_memberships(ws_grid_, 1).data();
#if PAMCTL_EAFSMC_AVX
    if (simd_ == 2 && k <= 8) {
      single_estimates_avx512(mu1, mu2, xis, th, k, H1, H2);
      have_h = true;
    } else
#endif
    {
      for (Eigen::Index a = 0; a < k; ++a) {
        xis[a] = mu1[a];
        xis[k + a] = mu2[a];
      }
    }
  } else {
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double f1 = single_.eval(std::span<const double>(sv + j, 1),
                                     std::span<double>(xis + j * k, static_cast<std::size_t>(k)), ws_single_);
      if (!(f1 > 0.0)) return out_of_range();
    }
  }

  // 3. Estimates and the control law.
  alignas(64) double est[8];  // the SIMD kernels store 8
  {
    double* const mg = c_.projection ? margin_.data() : nullptr;
    auto fix = [this](Eigen::Index l) { project_rule(l); };
    const Eigen::Index R = st_.grid.rows();
    const double* const xo = xi_.data();
    const double* const xn = xi_next_.data();
    double* const G = st_.grid.data();
#if PAMCTL_EAFSMC_AVX
    if (simd_ == 2) {
      if (adapt)
        fused6_avx512<true>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
      else
        fused6_avx512<false>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
    } else if (simd_ == 1) {
      if (adapt)
        fused6_avx<true>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
      else
        fused6_avx<false>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
    } else
#endif
        if (fma_) {
      if (adapt)
        fused6_fma<true>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
      else
        fused6_fma<false>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
    } else if (adapt) {
      fused6<true>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
    } else {
      fused6<false>(G, R, xo, gain_.data(), mg, margin_step_, margin_eta_, xn, est, fix);
    }
    xi_.swap(xi_next_);
  }
  // 3. Estimates and the control law.
  if (!have_h)
    for (Eigen::Index a = 0; a < k; ++a) {
      H1 += th[a] * xis[a];
      H2 += th[k + a] * xis[k + a];
    }
  for (int c = 0; c < 6; ++c) est_[c] = est[c];
  F_[0] = est[0];
  F_[1] = est[1];
  H_[0] = H1;
  H_[1] = H2;
  const double b11 = est[2], b12 = est[3], b21 = est[4], b22 = est[5];
  B_(0, 0) = b11;
  B_(0, 1) = b12;
  B_(1, 0) = b21;
  B_(1, 1) = b22;
  const double r1 = r.ddq[0] - est[0] - l1 * de1 - H1, r2 = r.ddq[1] - est[1] - l2 * de2 - H2;
  rhs_[0] = r1;
  rhs_[1] = r2;
  det_ = b11 * b22 - b12 * b21;
  const double scale = std::max(std::max(std::abs(b11), std::abs(b12)), std::max(std::abs(b21), std::abs(b22)));
  if (!(std::abs(det_) > 1e-12 * scale * scale)) return ControlStatus::EstimateSingular;
  const double inv_det = 1.0 / det_;  // as the general path: one division
  double u1 = (b22 * r1 - b12 * r2) * inv_det;
  double u2 = (-b21 * r1 + b11 * r2) * inv_det;
  if (c_.robust_K[0] > 0.0) {
    const double x = s1 / c_.robust_phi[0];
    u1 -= c_.robust_K[0] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
  }
  if (c_.robust_K[1] > 0.0) {
    const double x = s2 / c_.robust_phi[1];
    u2 -= c_.robust_K[1] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
  }
  tau_[0] = u1;
  tau_[1] = u2;
  bool finite = std::isfinite(u1) && std::isfinite(u2);
  for (int c = 0; c < 6; ++c) finite &= std::isfinite(est[c]);
  if (!finite) return ControlStatus::NonFinite;
  u[0] = u1;
  u[1] = u2;
  s_prev_[0] = s1;
  s_prev_[1] = s2;
  t_prev_ = t;
  started_ = true;
  return ControlStatus::Ok;
}

// Inlined into the passes (it runs once per listed rule; the sparse SIMD kernel calls it too).
[[gnu::always_inline]] inline bool Eafsmc::settle_rule(std::uint32_t l, double v) noexcept {
  bool changed = false;
  if (c_.projection) {
    margin_[l] -= v * margin_step_ + margin_eta_;
    if (!(margin_[l] > 0.0)) {
      project_rule(static_cast<Eigen::Index>(l));
      changed = true;
    }
  }
  if (c_.theta_f_max > 0.0) {
    for (Eigen::Index c = 0; c < lambda_.size(); ++c)
      st_.grid(l, c) = std::clamp(st_.grid(l, c), -c_.theta_f_max, c_.theta_f_max);
    changed = true;
  }
  return changed;
}

void Eafsmc::sparse_adapt(const fuzzy::SparseBasis& prev) noexcept {
  fuzzy::sparse_rank1(st_.grid, prev, gain_);
  for (std::size_t t = 0; t < prev.count; ++t) (void)settle_rule(prev.index[t], prev.value[t]);
}

void Eafsmc::sparse_adapt_and_estimate(const fuzzy::SparseBasis& prev, bool adapt,
                                       const fuzzy::SparseBasis& next) noexcept {
  // One pass over the union of the two (increasing) rule lists: a rule listed at t_{k−1} is
  // adapted (θ_l += ξ'_l(t_{k−1}) g, margin, projection if needed) before a rule listed at t_k
  // adds ξ'_l(t_k) θ_l to the estimates, exactly the order of adapting everything first. Each
  // row is touched once although the two lists mostly coincide.
  const std::size_t p = static_cast<std::size_t>(st_.grid.cols());
  double* const th = st_.grid.data();
  double* __restrict const est = est_.data();
  const double* __restrict const g = gain_.data();
  const std::size_t np = adapt ? prev.count : 0, nn = next.count;
  auto adapted = [this](std::uint32_t l, double v) { return settle_rule(l, v); };
#if PAMCTL_EAFSMC_AVX
  if (simd_ == 2) {
    const auto run = [&](auto P) {
      sparse_pass_avx512<decltype(P)::value>(th, prev.index.data(), prev.value.data(), np, next.index.data(),
                                             next.value.data(), nn, g, est, adapted);
    };
    switch (p) {
      case 6:
        return run(std::integral_constant<int, 6>{});
      case 12:
        return run(std::integral_constant<int, 12>{});
      case 20:
        return run(std::integral_constant<int, 20>{});
      case 30:
        return run(std::integral_constant<int, 30>{});
      case 42:
        return run(std::integral_constant<int, 42>{});
      default:
        break;
    }
  }
#endif
  for (std::size_t c = 0; c < p; ++c) est[c] = 0.0;
  constexpr std::uint32_t kEnd = 0xffffffffu;
  std::size_t i = 0, j = 0;
  while (i < np || j < nn) {
    const std::uint32_t li = i < np ? prev.index[i] : kEnd, lj = j < nn ? next.index[j] : kEnd;
    const std::uint32_t l = std::min(li, lj);
    double* const row = th + static_cast<std::size_t>(l) * p;  // not restrict: adapted() may rewrite it
    if (li == l) {
      const double v = prev.value[i++];
      for (std::size_t c = 0; c < p; ++c) row[c] += v * g[c];
      (void)adapted(l, v);
    }
    if (lj == l) {
      const double w = next.value[j++];
      for (std::size_t c = 0; c < p; ++c) est[c] += w * row[c];
    }
  }
}

ControlStatus Eafsmc::update(double t, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  if (fixed_two_) return update_two(t, m, r, u);
  const Eigen::Index n = lambda_.size();
  bool sparse_pending = false;  // sparse: the grid update of this step is still to be applied
  // 1. Adaptation over the last period with the rates sampled at the previous step (forward
  //    Euler, dt = elapsed time): θ_k = θ_{k−1} + dt · θ̇(t_{k−1}).
  if (started_ && !adaptation_frozen()) {
    const double dt = t - t_prev_;
    const double g = (c_.printed_sign ? -1.0 : 1.0) * dt;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double sj = s_prev_[j];
      gain_[j] = g * chi_grid_[j] * sj;
      for (Eigen::Index q = 0; q < n; ++q)
        gain_[n + j * n + q] = g * chi_grid_[n + j * n + q] * sj * (c_.tau_in_b_law ? tau_[q] : 1.0);
      st_.theta_h.col(j) += (g * c_.chi_h[j] * sj) * xis_.col(j);
    }
    if (c_.theta_h_max > 0.0) st_.theta_h = st_.theta_h.cwiseMax(-c_.theta_h_max).cwiseMin(c_.theta_h_max);
    if (!gain_.allFinite() || !st_.theta_h.allFinite()) return ControlStatus::NonFinite;
    if (sparse_) {
      // Only the rules listed at t_{k−1} change; done below in one pass with the estimates.
      if (c_.projection) prepare_margin_step();
      sparse_pending = true;
    } else {
      if (c_.projection) prepare_margin_step();
      dense_adapt();
    }
  }

  // 2. Surface and fuzzy bases at t_k.
  compute_surface(m, r, e_, de_);
  const std::span<const double> sspan(s_.data(), static_cast<std::size_t>(n));
  // Sparse: ξ'(t_k) goes to sxi_next_ while sxi_ still holds ξ'(t_{k−1}) for the pending update.
  const double fired =
      sparse_ ? (c_.sparse_rule_threshold > 0.0
                     ? fuzzy::eval_sparse_pruned(grid_, sspan, c_.sparse_threshold, c_.sparse_rule_threshold, sxi_next_,
                                                 ws_grid_)
                     : fuzzy::eval_sparse(grid_, sspan, c_.sparse_threshold, sxi_next_, ws_grid_))
              : grid_.eval(sspan, std::span<double>(xi_.data(), static_cast<std::size_t>(xi_.size())), ws_grid_);
  // On an early return the pending sparse update is applied alone and ξ'(t_k) becomes the basis
  // of the next step's update, as without the merged pass.
  auto finish_sparse = [&] {
    if (sparse_pending) sparse_adapt(sxi_);
    std::swap(sxi_, sxi_next_);
  };
  if (!(fired > 0.0)) {
    if (sparse_) finish_sparse();
    return ControlStatus::InputOutOfRange;
  }
  if (share_single_) {
    // Same partition for ĥ_j as for the grid: ξ_j(s_j) is input j's normalised membership
    // vector, already computed by the grid evaluation.
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto mu = grid_.normalized_memberships(ws_grid_, static_cast<std::size_t>(j));
      for (std::size_t a = 0; a < mu.size(); ++a) xis_(static_cast<Eigen::Index>(a), j) = mu[a];
    }
  } else {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double sj = s_[j];
      const double f1 =
          single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xis_.col(j).data(), static_cast<std::size_t>(xis_.rows())), ws_single_);
      if (!(f1 > 0.0)) {
        if (sparse_) finish_sparse();
        return ControlStatus::InputOutOfRange;
      }
    }
  }

  // 3. Estimates (eq 27–30) and the control law (eq 26).
  if (sparse_) {
    sparse_adapt_and_estimate(sxi_, sparse_pending, sxi_next_);
    std::swap(sxi_, sxi_next_);
  } else {
    dense_gemv_t(fma_, st_.grid.data(), st_.grid.rows(), st_.grid.cols(), xi_.data(), est_.data(), est_chains_.data());
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    F_[j] = est_[j];
    double h = 0.0;  // in index order, as update_two
    for (Eigen::Index a = 0; a < xis_.rows(); ++a) h += st_.theta_h(a, j) * xis_(a, j);
    H_[j] = h;
    for (Eigen::Index q = 0; q < n; ++q) B_(j, q) = est_[n + j * n + q];
  }
  rhs_ = r.ddq - F_ - lambda_.cwiseProduct(de_) - H_;
  if (n == 2) {
    det_ = B_(0, 0) * B_(1, 1) - B_(0, 1) * B_(1, 0);
    const double scale = B_.cwiseAbs().maxCoeff();
    if (!(std::abs(det_) > 1e-12 * scale * scale)) return ControlStatus::EstimateSingular;
    const double inv_det = 1.0 / det_;
    tau_[0] = (B_(1, 1) * rhs_[0] - B_(0, 1) * rhs_[1]) * inv_det;
    tau_[1] = (-B_(1, 0) * rhs_[0] + B_(0, 0) * rhs_[1]) * inv_det;
  } else {
    const double scale = B_.cwiseAbs().maxCoeff();
    det_ = solve_in_place(B_, rhs_, tau_);
    if (!(std::abs(det_) > 1e-12 * std::pow(scale, static_cast<double>(n)))) return ControlStatus::EstimateSingular;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (c_.robust_K[j] > 0.0) {
      const double x = s_[j] / c_.robust_phi[j];
      tau_[j] -= c_.robust_K[j] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
    }
  }
  if (!tau_.allFinite() || !est_.allFinite()) return ControlStatus::NonFinite;
  u = tau_;
  s_prev_ = s_;
  t_prev_ = t;
  started_ = true;
  return ControlStatus::Ok;
}

void Eafsmc::lyapunov_all(double* out) const noexcept {
  // V_j = ½ (s_j² + Σ_{c of joint j} ‖θ*_c − θ_c‖² / χ_c + ‖θ*_hj − θ_hj‖² / χ_hj): the squared
  // distances of all m + m² grid columns in one pass over the (row-major) rules.
  const Eigen::Index n = lambda_.size();
  const Eigen::Index p = st_.grid.cols(), R = st_.grid.rows();
  double* const acc = lyap_acc_.data();
  for (Eigen::Index c = 0; c < p; ++c) acc[c] = 0.0;
  const double* a = ref_.grid.data();
  const double* b = st_.grid.data();
  for (Eigen::Index l = 0; l < R; ++l, a += p, b += p)
    for (Eigen::Index c = 0; c < p; ++c) {
      const double d = a[c] - b[c];
      acc[c] += d * d;
    }
  auto term = [&](Eigen::Index col) {
    const double chi = chi_grid_[col];
    return chi > 0 ? acc[col] / chi : 0.0;
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    double v = s_[j] * s_[j];
    v += term(j);
    for (Eigen::Index q = 0; q < n; ++q) v += term(n + j * n + q);
    if (c_.chi_h[j] > 0) v += (ref_.theta_h.col(j) - st_.theta_h.col(j)).squaredNorm() / c_.chi_h[j];
    out[j] = 0.5 * v;
  }
}

void Eafsmc::internals(double* out) const noexcept {
  const Eigen::Index n = lambda_.size();
  Eigen::Index c = 0;
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = F_[j];
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = H_[j];
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index q = 0; q < n; ++q) out[c++] = B_(j, q);
  out[c++] = det_;
  if (c_.log_lyapunov) lyapunov_all(out + c);
}

void Eafsmc::evaluate(const Eigen::VectorXd& s, Eigen::VectorXd& F, Eigen::MatrixXd& B, Eigen::VectorXd& H) const {
  const Eigen::Index n = lambda_.size();
  Eigen::VectorXd xi(xi_.size()), xs(xis_.rows());
  (void)grid_.eval(std::span<const double>(s.data(), static_cast<std::size_t>(n)),
                   std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws_grid_);
  const Eigen::VectorXd est = st_.grid.transpose() * xi;
  F = est.head(n);
  B.resize(n, n);
  H.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index q = 0; q < n; ++q) B(j, q) = est[n + j * n + q];
    const double sj = s[j];
    (void)single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xs.data(), static_cast<std::size_t>(xs.size())), ws_single_);
    H[j] = st_.theta_h.col(j).dot(xs);
  }
}

double Eafsmc::min_rule_sym_eigenvalue() const {
  const Eigen::Index n = lambda_.size();
  double worst = 1e300;
  Eigen::MatrixXd Bl(n, n);
  for (Eigen::Index l = 0; l < st_.grid.rows(); ++l) {
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index q = 0; q < n; ++q) Bl(j, q) = st_.grid(l, n + j * n + q);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Bl + Bl.transpose()));
    worst = std::min(worst, es.eigenvalues().minCoeff());
  }
  return worst;
}

}  // namespace pamctl
