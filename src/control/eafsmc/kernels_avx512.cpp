/// @file kernels_avx512.cpp
/// EAFSMC's "avx512" kernel table (kernels.hpp), 512-bit AVX-512F registers with FMA: the fixed
/// 2-joint step's ĥ update and pass (Kernels::theta_h_step2, pass2), and the sparse merged pass
/// for m + m² ∈ {6, 12, 20, 30, 42}; other sizes and the dense general-m passes take the
/// "scalar-fma" entries.

#include "kernels_common.hpp"

#if PAMCTL_EAFSMC_X86
#include <immintrin.h>

#include <algorithm>
#include <limits>

namespace pamctl::detail::eafsmc {
namespace {

/// The margins with 512-bit registers, 8 at a time; true when one ran out (or is NaN).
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

/// Lanes 0..n−1 (n ≤ 8).
[[gnu::always_inline]] inline __mmask8 first_lanes(Eigen::Index n) noexcept {
  return static_cast<__mmask8>((1u << n) - 1u);
}

/// Kernels::theta_h_step2 (ĥ_1, ĥ_2, k rules each, θ_h column-major k × 2) with 512-bit
/// registers, 8 rules at a time, lane-wise the scalar loops' operations: θ_h,j += h_j ξ_j(t_{k−1});
/// true when every θ_h entry is finite.
__attribute__((target("avx512f"))) bool theta_h_step2(double* th, const double* xis, Eigen::Index k, double h1,
                                                      double h2) noexcept {
  // |t| ≤ DBL_MAX is false for ±inf and NaN (and true for the zero lanes).
  const __m512i abs = _mm512_set1_epi64(0x7fffffffffffffffLL);
  const __m512d big = _mm512_set1_pd(std::numeric_limits<double>::max());
  bool ok = true;
  for (Eigen::Index a = 0; a < k; a += 8) {
    const __mmask8 mk = first_lanes(std::min<Eigen::Index>(8, k - a));
    const __m512d t1 = _mm512_add_pd(_mm512_maskz_loadu_pd(mk, th + a),
                                     _mm512_mul_pd(_mm512_set1_pd(h1), _mm512_maskz_loadu_pd(mk, xis + a)));
    const __m512d t2 = _mm512_add_pd(_mm512_maskz_loadu_pd(mk, th + k + a),
                                     _mm512_mul_pd(_mm512_set1_pd(h2), _mm512_maskz_loadu_pd(mk, xis + k + a)));
    _mm512_mask_storeu_pd(th + a, mk, t1);
    _mm512_mask_storeu_pd(th + k + a, mk, t2);
    const __mmask8 ok1 =
        _mm512_cmp_pd_mask(_mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(t1), abs)), big, _CMP_LE_OQ);
    const __mmask8 ok2 =
        _mm512_cmp_pd_mask(_mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(t2), abs)), big, _CMP_LE_OQ);
    ok &= (ok1 & ok2) == 0xff;
  }
  return ok;
}

/// Pass2's ĥ estimates with 512-bit registers, 8 rules at a time: ξ_j = ν_j into xis, and
/// ĥ_j = Σ_a θ_h(a, j) ξ_j(a) in index order (the products lane-wise, the sum sequential as in the
/// scalar loop). ν_j may be xis' own columns: each chunk is loaded before it is stored.
__attribute__((target("avx512f"), always_inline)) inline void single_estimates_avx512(const double* nu1,
                                                                                      const double* nu2, double* xis,
                                                                                      const double* th, Eigen::Index k,
                                                                                      double* H) noexcept {
  alignas(64) double p1[8], p2[8];
  double a1 = 0.0, a2 = 0.0;
  for (Eigen::Index a = 0; a < k; a += 8) {
    const Eigen::Index n = std::min<Eigen::Index>(8, k - a);
    const __mmask8 mk = first_lanes(n);
    const __m512d x1 = _mm512_maskz_loadu_pd(mk, nu1 + a), x2 = _mm512_maskz_loadu_pd(mk, nu2 + a);
    _mm512_mask_storeu_pd(xis + a, mk, x1);
    _mm512_mask_storeu_pd(xis + k + a, mk, x2);
    _mm512_store_pd(p1, _mm512_mul_pd(_mm512_maskz_loadu_pd(mk, th + a), x1));
    _mm512_store_pd(p2, _mm512_mul_pd(_mm512_maskz_loadu_pd(mk, th + k + a), x2));
    for (Eigen::Index b = 0; b < n; ++b) {
      a1 += p1[b];
      a2 += p2[b];
    }
  }
  H[0] = a1;
  H[1] = a2;
}

/// One group of fused6_avx512: rules l..l+n−1 (n ≤ 4; n < 4 only for the last group, whose lanes
/// past 6n are masked off by k0..k2), ξ(t_{k−1}) in x and ξ(t_k) in y (lanes 0..n−1), into the
/// accumulators a0..a2 (masked adds: the lanes of absent rules keep their bits).
template <bool Adapt>
__attribute__((target("avx512f"), always_inline)) inline void fused6_group512(
    double* th, Eigen::Index l, Eigen::Index n, __mmask8 k0, __mmask8 k1, __mmask8 k2, __m512d x, __m512d y, __m512d g0,
    __m512d g1, __m512d g2, const double* margin, bool exhausted, ProjectHook fix, __m512d& a0, __m512d& a1,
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

/// The pass over Θ of Kernels::pass2 with 512-bit AVX-512F registers and FMA (bitwise the scalar-fma pass). Four
/// rules are 24 doubles = 3 registers, lanes [r0: c0..c5, r1: c0 c1 | r1: c2..c5, r2: c0..c3 |
/// r2: c4 c5, r3: c0..c5]: the four chains are lane ranges of three accumulators; ξ_l and g are
/// spread over the lanes by permutes. The last 1–3 rules are a masked group, and the chains are
/// combined in registers: est gets 8 doubles (the 6 estimates, then 2 unspecified).
template <bool Adapt>
__attribute__((target("avx512f"), always_inline)) inline void fused6_avx512_impl(
    double* th, Eigen::Index R, const double* __restrict xo, const double* __restrict g, double* margin, double step,
    double eta, const double* __restrict xn, double* __restrict est, ProjectHook fix) noexcept {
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

/// Kernels::pass2 with 512-bit registers.
__attribute__((target("avx512f"))) void pass2_avx512(const Pass2& a, double* est, double* H) noexcept {
  single_estimates_avx512(a.nu1, a.nu2, a.xis, a.theta_h, a.k, H);
  if (a.adapt)
    fused6_avx512_impl<true>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
  else
    fused6_avx512_impl<false>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
}

/// Kernels::sparse_pass for P = m + m² consequents known at compile time, with 512-bit registers:
/// a row is ⌈P/8⌉ registers (the last one masked) and the P estimate sums stay in registers for
/// the whole pass (the scalar pass keeps them in memory). settle_rule does the scalar rest of a
/// rule's update (margin, projection, box); when it may have rewritten the row, the row is
/// reloaded. Same operations per element, same order of the rules: bitwise the scalar pass.
template <int P>
__attribute__((target("avx512f"))) void sparse_pass_avx512(RuleList prev, RuleList next, const double* __restrict g,
                                                           double* __restrict est, RuleSettle settle) noexcept {
  constexpr int V = (P + 7) / 8;
  constexpr auto kTail = static_cast<__mmask8>(P % 8 == 0 ? 0xffu : (1u << (P % 8)) - 1u);
  double* const th = settle.th;
  __m512d gv[V], acc[V], r[V];
  for (int v = 0; v < V; ++v) {
    const __mmask8 mk = v == V - 1 ? kTail : static_cast<__mmask8>(0xff);
    gv[v] = _mm512_maskz_loadu_pd(mk, g + 8 * v);
    acc[v] = _mm512_setzero_pd();
    r[v] = acc[v];
  }
  constexpr std::uint32_t kEnd = 0xffffffffu;
  const std::size_t np = prev.count, nn = next.count;
  std::size_t i = 0, j = 0;
  while (i < np || j < nn) {
    const std::uint32_t li = i < np ? prev.index[i] : kEnd, lj = j < nn ? next.index[j] : kEnd;
    const std::uint32_t l = std::min(li, lj);
    double* const row = th + static_cast<std::size_t>(l) * P;
    bool loaded = false;
    if (li == l) {
      const double x = prev.value[i++];
      const __m512d xv = _mm512_set1_pd(x);
      for (int v = 0; v < V; ++v) {
        const __mmask8 mk = v == V - 1 ? kTail : static_cast<__mmask8>(0xff);
        r[v] = _mm512_add_pd(_mm512_maskz_loadu_pd(mk, row + 8 * v), _mm512_mul_pd(xv, gv[v]));
        _mm512_mask_storeu_pd(row + 8 * v, mk, r[v]);
      }
      loaded = !settle_rule(settle, l, x);
    }
    if (lj == l) {
      const __m512d wv = _mm512_set1_pd(next.value[j++]);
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

__attribute__((target("avx512f"))) void sparse_pass(Eigen::Index p, RuleList prev, RuleList next, const double* g,
                                                    double* est, RuleSettle settle) noexcept {
  switch (p) {
    case 6:
      return sparse_pass_avx512<6>(prev, next, g, est, settle);
    case 12:
      return sparse_pass_avx512<12>(prev, next, g, est, settle);
    case 20:
      return sparse_pass_avx512<20>(prev, next, g, est, settle);
    case 30:
      return sparse_pass_avx512<30>(prev, next, g, est, settle);
    case 42:
      return sparse_pass_avx512<42>(prev, next, g, est, settle);
    default:
      return scalar_kernels().sparse_pass(p, prev, next, g, est, settle);
  }
}

}  // namespace

const Kernels* avx512_kernels() noexcept {
  static const Kernels k = [] {
    Kernels t = derived_table("avx512", 2);
    t.pass2 = pass2_avx512;
    t.theta_h_step2 = theta_h_step2;
    t.sparse_pass = sparse_pass;
    return t;
  }();
  return &k;
}

}  // namespace pamctl::detail::eafsmc

#endif  // PAMCTL_EAFSMC_X86 (elsewhere kernels.cpp defines the table as absent)
