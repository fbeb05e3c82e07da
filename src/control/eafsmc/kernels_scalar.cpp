/// @file kernels_scalar.cpp
/// EAFSMC's kernel tables without intrinsics (kernels.hpp): "scalar" (separate multiply and add,
/// the arithmetic of CPUs without FMA3) and "scalar-fma" (the same loops with fused multiply-add,
/// compiled for FMA3 by a target attribute). The compiler may vectorise them to 128 bits.

#include <cmath>

#include "kernels_common.hpp"

namespace pamctl::detail::eafsmc {
namespace {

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

/// One rule of fused6_impl into the chain acc. Every element gets exactly the operations of
/// dense_rank1 followed by dense_gemv_t (the same chains): a rule's projection depends on its
/// own row only.
template <bool Adapt, bool Fma>
[[gnu::always_inline]] inline void fused6_rule(double* th, Eigen::Index l, const double* __restrict xo,
                                               const double* __restrict g, double* margin, double step, double eta,
                                               const double* __restrict xn, double* __restrict acc,
                                               ProjectHook fix) noexcept {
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

template <bool Adapt, bool Fma>
[[gnu::always_inline]] inline void fused6_impl(double* th, Eigen::Index R, const double* __restrict xo,
                                               const double* __restrict g, double* margin, double step, double eta,
                                               const double* __restrict xn, double* __restrict est,
                                               ProjectHook fix) noexcept {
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

// ---- the entries of the "scalar" table ----------------------------------------------------------

bool rank1_plain(double* th, Eigen::Index R, Eigen::Index p, const double* xi, const double* g, double* margin,
                 double step, double eta) noexcept {
  return dense_rank1_impl<false>(th, R, p, xi, g, margin, step, eta);
}

void gemv_t_plain(const double* th, Eigen::Index R, Eigen::Index p, const double* xi, double* out,
                  double* ch) noexcept {
  dense_gemv_t_impl<false>(th, R, p, xi, out, ch);
}

void pass2_plain(const Pass2& a, double* est, double* H) noexcept {
  single_estimates2(a, H);
  if (a.adapt)
    fused6_impl<true, false>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
  else
    fused6_impl<false, false>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
}

bool theta_h_step2(double* th, const double* xis, Eigen::Index k, double h1, double h2) noexcept {
  bool finite = true;
  for (Eigen::Index a = 0; a < k; ++a) {
    th[a] += h1 * xis[a];
    th[k + a] += h2 * xis[k + a];
    finite &= std::isfinite(th[a]) && std::isfinite(th[k + a]);
  }
  return finite;
}

void sparse_pass(Eigen::Index p, RuleList prev, RuleList next, const double* __restrict g, double* __restrict est,
                 RuleSettle settle) noexcept {
  double* const th = settle.th;
  for (Eigen::Index c = 0; c < p; ++c) est[c] = 0.0;
  constexpr std::uint32_t kEnd = 0xffffffffu;
  std::size_t i = 0, j = 0;
  while (i < prev.count || j < next.count) {
    const std::uint32_t li = i < prev.count ? prev.index[i] : kEnd, lj = j < next.count ? next.index[j] : kEnd;
    const std::uint32_t l = std::min(li, lj);
    double* const row = th + static_cast<Eigen::Index>(l) * p;  // not restrict: settle_rule may rewrite it
    if (li == l) {
      const double v = prev.value[i++];
      for (Eigen::Index c = 0; c < p; ++c) row[c] += v * g[c];
      (void)settle_rule(settle, l, v);
    }
    if (lj == l) {
      const double w = next.value[j++];
      for (Eigen::Index c = 0; c < p; ++c) est[c] += w * row[c];
    }
  }
}

// ---- the FMA entries of the "scalar-fma" table ----------------------------------------------------

#if PAMCTL_EAFSMC_X86
__attribute__((target("fma"))) bool rank1_fma(double* th, Eigen::Index R, Eigen::Index p, const double* xi,
                                              const double* g, double* margin, double step, double eta) noexcept {
  return dense_rank1_impl<true>(th, R, p, xi, g, margin, step, eta);
}

__attribute__((target("fma"))) void gemv_t_fma(const double* th, Eigen::Index R, Eigen::Index p, const double* xi,
                                               double* out, double* ch) noexcept {
  dense_gemv_t_impl<true>(th, R, p, xi, out, ch);
}

__attribute__((target("fma"))) void pass2_fma(const Pass2& a, double* est, double* H) noexcept {
  single_estimates2(a, H);
  if (a.adapt)
    fused6_impl<true, true>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
  else
    fused6_impl<false, true>(a.th, a.R, a.xo, a.g, a.margin, a.step, a.eta, a.xn, est, a.fix);
}
#endif

}  // namespace

const Kernels& scalar_kernels() noexcept {
  static constexpr Kernels k{"scalar", 0, false, rank1_plain, gemv_t_plain, theta_h_step2, pass2_plain, sparse_pass};
  return k;
}

const Kernels* scalar_fma_kernels() noexcept {
#if PAMCTL_EAFSMC_X86
  static constexpr Kernels k{"scalar-fma", 0, true, rank1_fma, gemv_t_fma, theta_h_step2, pass2_fma, sparse_pass};
  return &k;
#else
  return nullptr;
#endif
}

}  // namespace pamctl::detail::eafsmc
