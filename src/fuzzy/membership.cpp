#include "pamctl/fuzzy/membership.hpp"

#include <cassert>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "../cpu_features.hpp"
#include "pair_kernel.hpp"
#include "pamctl/fuzzy/basis.hpp"

#if defined(PAMCTL_HAVE_MVEC) && defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define PAMCTL_VECTOR_EXP 1
// glibc's vector exp (libmvec, part of libc6-dev): 8 lanes with AVX-512F, 4 with AVX2.
extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_exp(__m512d);
extern "C" __attribute__((target("avx2"))) __m256d _ZGVdN4v_exp(__m256d);
#else
#define PAMCTL_VECTOR_EXP 0
#endif

namespace pamctl::fuzzy {

namespace {

/// exp(−e) is exactly 0 in double precision for e above ≈ 745.13; skipping the call there avoids
/// glibc's underflow slow path (errno / FE_UNDERFLOW) without changing any result.
constexpr double kExpZeroBeyond = 746.0;

/// 1 / (1 + exp(t)), evaluated without overflow: for t > 0 as e/(1+e) with e = exp(−t) ≤ 1, so a
/// large t underflows cleanly to 0 and a large negative t gives exactly 1. t = ±inf is fine too.
inline double logistic_falling(double t) noexcept {
  if (t > 0.0) {
    if (t > kExpZeroBeyond) return 0.0;
    const double e = std::exp(-t);
    return e / (1.0 + e);
  }
  if (t < -kExpZeroBeyond) return 1.0;
  return 1.0 / (1.0 + std::exp(t));
}

const char* shape_name(MfShape s) noexcept {
  switch (s) {
    case MfShape::Gaussian:
      return "Gaussian";
    case MfShape::Triangular:
      return "Triangular";
    case MfShape::SigmoidLeft:
      return "SigmoidLeft";
    case MfShape::SigmoidRight:
      return "SigmoidRight";
  }
  return "unknown";
}

[[noreturn]] void fail(const MembershipFunction& mf, const std::string& what) {
  std::ostringstream os;
  os.precision(17);
  os << "membership function '" << mf.name << "' (" << shape_name(mf.shape) << ", p = {" << mf.p[0] << ", " << mf.p[1]
     << ", " << mf.p[2] << "}): " << what;
  throw std::invalid_argument(os.str());
}

}  // namespace

double MembershipFunction::eval(double x) const noexcept {
  switch (shape) {
    case MfShape::Gaussian: {
      // exp(−z²); z = ±inf (huge |x| or a tiny width) gives exp(−inf) = 0, never NaN.
      const double z = (x - p[0]) / p[1];
      const double e = z * z;
      if (e > kExpZeroBeyond) return 0.0;
      return std::exp(-e);
    }
    case MfShape::SigmoidLeft:
      // 1 / (1 + exp((x − c)/w)²) = 1 / (1 + exp(2 (x − c)/w))
      return logistic_falling(2.0 * ((x - p[0]) / p[1]));
    case MfShape::SigmoidRight:
      // 1 / (1 + exp(−(x − c)/w)²) = 1 / (1 + exp(−2 (x − c)/w))
      return logistic_falling(-2.0 * ((x - p[0]) / p[1]));
    case MfShape::Triangular: {
      const double a = p[0], b = p[1], c = p[2];
      if (x <= b) {
        if (a == b) return 1.0;  // left shoulder
        if (x <= a) return 0.0;
        return (x - a) / (b - a);  // a < x ≤ b, so 0 < x − a ≤ b − a (finite by validate)
      }
      if (b == c) return 1.0;  // right shoulder
      if (x >= c) return 0.0;
      return (c - x) / (c - b);  // b < x < c
    }
  }
  return 0.0;
}

void MembershipFunction::validate() const {
  for (const double v : p)
    if (!std::isfinite(v)) fail(*this, "parameters must be finite");
  switch (shape) {
    case MfShape::Gaussian:
    case MfShape::SigmoidLeft:
    case MfShape::SigmoidRight:
      if (!(p[1] > 0.0)) fail(*this, "width p[1] must be > 0");
      return;
    case MfShape::Triangular:
      if (!(p[0] <= p[1])) fail(*this, "triangular needs a <= b (p[0] <= p[1])");
      if (!(p[1] <= p[2])) fail(*this, "triangular needs b <= c (p[1] <= p[2])");
      if (!(p[0] < p[2])) fail(*this, "triangular needs a support of positive width (a < c)");
      if (!std::isfinite(p[2] - p[0])) fail(*this, "triangular support c - a overflows");
      return;
  }
  fail(*this, "unknown shape");
}

#if PAMCTL_VECTOR_EXP
// Memberships of k Gaussians/sigmoids from one vector exp per 8 (or 4) MFs, without branches:
// t = (x − c)·sc; Gaussian μ = exp(−t²); sigmoid (sc = ±2/w) μ = 1/(1 + e^t), as
// e = exp(−|t|), μ = (t > 0 ? e : 1)/(1 + e) — logistic_falling's two branches as a select.
// c, sc and gauss (1 = Gaussian, 0 = sigmoid) are padded to a multiple of 8 lanes (padding
// lanes are zeroed). With normalise, S = membership_sum over a full-width copy on the stack and
// μ/S is computed in registers with Normaliser's operations and stored once: bitwise eval_fast +
// membership_sum + Normaliser, without reading μ back from a masked store (which does not
// forward to later loads: the stall that dominated the first version).

__attribute__((target("avx512f"))) inline __m512d memberships8(__m512d xv, const double* c, const double* sc,
                                                               const double* gauss, __mmask8 mk) noexcept {
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
  const __m512d t = _mm512_mul_pd(_mm512_sub_pd(xv, _mm512_loadu_pd(c)), _mm512_loadu_pd(sc));
  const __mmask8 g = _mm512_cmp_pd_mask(_mm512_loadu_pd(gauss), zero, _CMP_NEQ_OQ);
  const __m512d abs_t =
      _mm512_castsi512_pd(_mm512_and_epi64(_mm512_castpd_si512(t), _mm512_set1_epi64(0x7fffffffffffffffLL)));
  const __m512d arg = _mm512_mask_blend_pd(g, _mm512_sub_pd(zero, abs_t), _mm512_sub_pd(zero, _mm512_mul_pd(t, t)));
  const __m512d e = _ZGVeN8v_exp(arg);
  const __m512d num = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(t, zero, _CMP_GT_OQ), one, e);
  const __m512d sig = _mm512_div_pd(num, _mm512_add_pd(one, e));
  return _mm512_maskz_mov_pd(mk, _mm512_mask_blend_pd(g, sig, e));
}

/// The mask of the first min(k, 8) lanes.
inline __mmask8 lanes8(std::size_t k) noexcept { return static_cast<__mmask8>(k >= 8 ? 0xffu : (1u << k) - 1u); }

/// ν = Normaliser(S)(μ) lane-wise (μ itself when S = 0).
__attribute__((target("avx512f"))) inline __m512d normalise8(__m512d v, double s) noexcept {
  if (!(s > 0.0)) return v;
  if (s >= 1e-300) return _mm512_mul_pd(v, _mm512_set1_pd(1.0 / s));
  return _mm512_div_pd(v, _mm512_set1_pd(s));
}

__attribute__((target("avx512f"))) double batch_memberships_avx512(double x, const double* c, const double* sc,
                                                                   const double* gauss, std::size_t k, double* mu,
                                                                   bool normalise) noexcept {
  const __m512d xv = _mm512_set1_pd(x);
  constexpr std::size_t kMaxChunks = 4;  // k ≤ 32 (InputPartition: batch_c_ only then)
  __m512d v[kMaxChunks];
  __mmask8 mks[kMaxChunks];
  const std::size_t n = (k + 7) / 8;
  alignas(64) double raw[8 * kMaxChunks];  // full-width stores: these loads are forwarded
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = 8 * i;
    mks[i] = lanes8(k - a);
    v[i] = memberships8(xv, c + a, sc + a, gauss + a, mks[i]);
    _mm512_store_pd(raw + a, v[i]);
  }
  const double s = membership_sum(raw, k);
  if (normalise)
    for (std::size_t i = 0; i < n; ++i) v[i] = normalise8(v[i], s);
  for (std::size_t i = 0; i < n; ++i) _mm512_mask_storeu_pd(mu + 8 * i, mks[i], v[i]);
  return s;
}

__attribute__((target("avx2"))) inline __m256d memberships4(__m256d xv, const double* c, const double* sc,
                                                            const double* gauss, std::size_t valid) noexcept {
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d t = _mm256_mul_pd(_mm256_sub_pd(xv, _mm256_loadu_pd(c)), _mm256_loadu_pd(sc));
  const __m256d g = _mm256_cmp_pd(_mm256_loadu_pd(gauss), zero, _CMP_NEQ_OQ);
  const __m256d arg =
      _mm256_blendv_pd(_mm256_sub_pd(zero, _mm256_and_pd(t, abs_mask)), _mm256_sub_pd(zero, _mm256_mul_pd(t, t)), g);
  const __m256d e = _ZGVdN4v_exp(arg);
  const __m256d num = _mm256_blendv_pd(one, e, _mm256_cmp_pd(t, zero, _CMP_GT_OQ));
  const __m256d mu = _mm256_blendv_pd(_mm256_div_pd(num, _mm256_add_pd(one, e)), e, g);
  const __m256i lane = _mm256_setr_epi64x(0, 1, 2, 3);
  const __m256d keep = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(static_cast<long long>(valid)), lane));
  return _mm256_and_pd(mu, keep);
}

__attribute__((target("avx2"))) double batch_memberships_avx2(double x, const double* c, const double* sc,
                                                              const double* gauss, std::size_t k, double* mu,
                                                              bool normalise) noexcept {
  const __m256d xv = _mm256_set1_pd(x);
  constexpr std::size_t kMaxChunks = 8;
  __m256d v[kMaxChunks];
  const std::size_t n = (k + 3) / 4;
  alignas(32) double raw[4 * kMaxChunks];
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = memberships4(xv, c + 4 * i, sc + 4 * i, gauss + 4 * i, k - 4 * i);
    _mm256_store_pd(raw + 4 * i, v[i]);
  }
  const double s = membership_sum(raw, k);
  if (normalise && s > 0.0) {
    if (s >= 1e-300) {
      const __m256d inv = _mm256_set1_pd(1.0 / s);
      for (std::size_t i = 0; i < n; ++i) v[i] = _mm256_mul_pd(v[i], inv);
    } else {
      const __m256d sv = _mm256_set1_pd(s);
      for (std::size_t i = 0; i < n; ++i) v[i] = _mm256_div_pd(v[i], sv);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (k - 4 * i >= 4) {
      _mm256_storeu_pd(mu + 4 * i, v[i]);
    } else {
      alignas(32) double out[4];
      _mm256_store_pd(out, v[i]);
      for (std::size_t q = 0; q < k - 4 * i; ++q) mu[4 * i + q] = out[q];
    }
  }
  return s;
}

/// 2 = AVX-512F, 1 = AVX2, 0 = neither (the scalar path).
int vector_exp_level() noexcept {
  const ::pamctl::detail::CpuFeatures& f = ::pamctl::detail::cpu_features();
  return f.avx512f ? 2 : (f.avx2 ? 1 : 0);
}

/// S = membership_sum(μ) for k ≤ 8 lanes (lanes ≥ k zero) in registers, with the same roundings:
/// s_j = μ_j + μ_{j+4} (adding +0 for an absent lane is exact, μ ≥ +0), then (s0 + s1) + (s2 + s3).
__attribute__((target("avx512f"))) inline double lane_sum8(__m512d v) noexcept {
  const __m256d c = _mm256_add_pd(_mm512_maskz_extractf64x4_pd(0xf, v, 0), _mm512_maskz_extractf64x4_pd(0xf, v, 1));
  const __m256d d = _mm256_add_pd(c, _mm256_permute_pd(c, 0b0101));  // s0+s1, ·, s2+s3, ·
  return _mm_cvtsd_f64(_mm_add_sd(_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1)));
}

__attribute__((target("avx512f"))) double pair_eval_avx512(const double* c0, const double* sc0, const double* g0,
                                                           std::size_t k0, const double* c1, const double* sc1,
                                                           const double* g1, std::size_t k1, double x0, double x1,
                                                           double* mu, double* xi, const std::int64_t* idx,
                                                           double no_firing) noexcept {
  const __mmask8 m0 = lanes8(k0), m1 = lanes8(k1);
  // The two inputs' chains are independent: written side by side so that they overlap.
  __m512d v0 = memberships8(_mm512_set1_pd(x0), c0, sc0, g0, m0);
  __m512d v1 = memberships8(_mm512_set1_pd(x1), c1, sc1, g1, m1);
  const double s0 = lane_sum8(v0), s1 = lane_sum8(v1);
  v0 = normalise8(v0, s0);
  v1 = normalise8(v1, s1);
  _mm512_mask_storeu_pd(mu, m0, v0);
  _mm512_mask_storeu_pd(mu + k0, m1, v1);
  const std::size_t rules = k0 * k1;
  const double total = s0 * s1;  // GridBasis::eval: 1 · S_0 · S_1
  if (!(total >= no_firing)) {
    for (std::size_t l = 0; l < rules; ++l) xi[l] = 0.0;
    return 0.0;
  }
  // ξ_l = ν_0(p) ν_1(q), l = p k_1 + q: expand()'s product, eight rules per register.
  for (std::size_t a = 0; a < rules; a += 8) {
    const __m512i ip = _mm512_loadu_si512(idx + 2 * a), iq = _mm512_loadu_si512(idx + 2 * a + 8);
    const __m512d x =
        _mm512_mul_pd(_mm512_maskz_permutexvar_pd(0xff, ip, v0), _mm512_maskz_permutexvar_pd(0xff, iq, v1));
    if (rules - a >= 8)
      _mm512_storeu_pd(xi + a, x);
    else
      _mm512_mask_storeu_pd(xi + a, lanes8(rules - a), x);
  }
  return total;
}
#endif

InputPartition::InputPartition(std::vector<MembershipFunction> mfs) : mfs_(std::move(mfs)) {
  if (mfs_.empty()) throw std::invalid_argument("input partition: needs at least one membership function");
  for (const auto& mf : mfs_) mf.validate();
  // Runs of ≥ 3 consecutive Gaussians with the same width and the same centre spacing d > 0
  // (compared exactly, as stored), δ = d/w ≤ 8 so that every ratio E± q^i stays far from underflow.
  const std::size_t k = mfs_.size();
  for (std::size_t i = 0; i < k;) {
    const auto gauss = [&](std::size_t a) { return mfs_[a].shape == MfShape::Gaussian; };
    if (!gauss(i) || i + 1 >= k || !gauss(i + 1) || mfs_[i + 1].p[1] != mfs_[i].p[1]) {
      ++i;
      continue;
    }
    const double w = mfs_[i].p[1], d = mfs_[i + 1].p[0] - mfs_[i].p[0];
    std::size_t n = 2;
    while (i + n < k && gauss(i + n) && mfs_[i + n].p[1] == w && mfs_[i + n].p[0] - mfs_[i + n - 1].p[0] == d) ++n;
    const double delta = d / w;
    if (n >= 3 && d > 0.0 && std::isfinite(delta) && delta <= 8.0 && std::isnormal(1.0 / w) && std::isnormal(1.0 / d)) {
      GaussianRun r;
      r.first = i;
      r.count = n;
      r.c0 = mfs_[i].p[0];
      r.d = d;
      r.w = w;
      r.inv_w = 1.0 / w;
      r.inv_d = 1.0 / d;
      r.two_delta = 2.0 * delta;
      r.delta_sq = delta * delta;
      r.q = std::exp(-2.0 * r.delta_sq);
      for (std::size_t a = 0; a + 1 < n; ++a) r.qpow.push_back(std::exp(-2.0 * r.delta_sq * static_cast<double>(a)));
      runs_.push_back(std::move(r));
      i += n;
    } else {
      ++i;
    }
  }
  // Per-MF reciprocal scales for eval_fast (a multiplication instead of a division); an MF whose
  // scale is not a finite normal number (subnormal width) keeps eval().
  scale_.assign(k, 0.0);
  for (std::size_t a = 0; a < k; ++a) {
    const MembershipFunction& mf = mfs_[a];
    double sc = 0.0;
    if (mf.shape == MfShape::Gaussian) sc = 1.0 / mf.p[1];
    if (mf.shape == MfShape::SigmoidLeft) sc = 2.0 / mf.p[1];
    if (mf.shape == MfShape::SigmoidRight) sc = -2.0 / mf.p[1];
    scale_[a] = std::isnormal(sc) ? sc : 0.0;
  }
#if PAMCTL_VECTOR_EXP
  // The vector path takes partitions of Gaussians and sigmoids only, every scale normal.
  bool batch = vector_exp_level() > 0 && k <= 32;
  for (std::size_t a = 0; a < k; ++a) batch = batch && mfs_[a].shape != MfShape::Triangular && scale_[a] != 0.0;
  if (batch) {
    const std::size_t padded = (k + 7) / 8 * 8;
    batch_c_.assign(padded, 0.0);
    batch_sc_.assign(padded, 0.0);
    batch_gauss_.assign(padded, 1.0);
    for (std::size_t a = 0; a < k; ++a) {
      batch_c_[a] = mfs_[a].p[0];
      batch_sc_[a] = scale_[a];
      batch_gauss_[a] = mfs_[a].shape == MfShape::Gaussian ? 1.0 : 0.0;
    }
  }
#endif
}

double InputPartition::eval_one_fast(std::size_t a, double x) const noexcept {
  const MembershipFunction& mf = mfs_[a];
  const double sc = scale_[a];
  if (sc == 0.0) return mf.eval(x);
  const double t = (x - mf.p[0]) * sc;
  if (mf.shape == MfShape::Gaussian) {
    const double e = t * t;
    return e > kExpZeroBeyond ? 0.0 : std::exp(-e);
  }
  return logistic_falling(t);
}

double InputPartition::batch_eval(double x, std::span<double> mu, bool normalise) const noexcept {
#if PAMCTL_VECTOR_EXP
  if (vector_exp_level() == 2)
    return batch_memberships_avx512(x, batch_c_.data(), batch_sc_.data(), batch_gauss_.data(), mu.size(), mu.data(),
                                    normalise);
  return batch_memberships_avx2(x, batch_c_.data(), batch_sc_.data(), batch_gauss_.data(), mu.size(), mu.data(),
                                normalise);
#else
  (void)x;
  (void)mu;
  (void)normalise;
  return 0.0;
#endif
}

double InputPartition::eval_normalized(double x, std::span<double> nu) const noexcept {
  assert(nu.size() == mfs_.size());
  if (!batch_c_.empty() && std::isfinite(x)) return batch_eval(x, nu, true);
  eval_fast(x, nu);
  const double s = membership_sum(nu.data(), nu.size());
  if (s > 0.0) {
    const Normaliser norm(s);
    for (double& v : nu) v = norm(v);
  }
  return s;
}

void InputPartition::eval(double x, std::span<double> mu) const noexcept {
  assert(mu.size() == mfs_.size());
  const std::size_t k = mfs_.size();
  for (std::size_t i = 0; i < k; ++i) mu[i] = mfs_[i].eval(x);
}

void InputPartition::eval_fast(double x, std::span<double> mu) const noexcept {
  assert(mu.size() == mfs_.size());
  if (!std::isfinite(x)) {
    eval(x, mu);
    return;
  }
#if PAMCTL_VECTOR_EXP
  if (!batch_c_.empty()) {
    (void)batch_eval(x, mu, false);
    return;
  }
#endif
  const std::size_t k = mfs_.size();
  std::size_t i = 0;
  for (const GaussianRun& r : runs_) {
    for (; i < r.first; ++i) mu[i] = eval_one_fast(i, x);
    // Nearest centre j (clamped to the run).
    const double u = (x - r.c0) * r.inv_d;
    const std::size_t last = r.count - 1;
    const std::size_t j = !(u > 0.0) ? 0 : (u >= static_cast<double>(last) ? last : static_cast<std::size_t>(u + 0.5));
    double* const m = mu.data() + r.first;
    const double z = (x - mfs_[r.first + j].p[0]) * r.inv_w;
    const double zz = z * z;
    const double mj = zz > kExpZeroBeyond ? 0.0 : std::exp(-zz);
    m[j] = mj;
    double up = 0.0;
    if (j < last) {
      up = std::exp(r.two_delta * z - r.delta_sq);  // E₊ ≤ 1 here (z ≤ δ/2 unless j = last)
      double v = mj;
      for (std::size_t a = j + 1; a <= last; ++a) {
        v *= up * r.qpow[a - j - 1];
        m[a] = v;
      }
    }
    if (j > 0) {
      const double down = j < last ? r.q / up : std::exp(-r.two_delta * z - r.delta_sq);
      double v = mj;
      for (std::size_t a = j; a-- > 0;) {
        v *= down * r.qpow[j - 1 - a];
        m[a] = v;
      }
    }
    i = r.first + r.count;
  }
  for (; i < k; ++i) mu[i] = eval_one_fast(i, x);
}

namespace {

MembershipFunction gaussian(const char* name, double c) { return {name, MfShape::Gaussian, {c, 0.3, 0.0}}; }

}  // namespace

InputPartition paper_eq46_partition() {
  return InputPartition({
      {"NB", MfShape::SigmoidLeft, {-1.25, 0.1, 0.0}},
      gaussian("NM", -1.0),
      gaussian("NS", -0.5),
      gaussian("ZO", 0.0),
      gaussian("PS", 0.5),
      gaussian("PM", 1.0),
      {"PB", MfShape::SigmoidRight, {1.25, 0.1, 0.0}},
  });
}

InputPartition paper_eq46_partition5() {
  return InputPartition({
      gaussian("NM", -1.0),
      gaussian("NS", -0.5),
      gaussian("ZO", 0.0),
      gaussian("PS", 0.5),
      gaussian("PM", 1.0),
  });
}

namespace detail {

bool PairKernel::usable(const InputPartition& a, const InputPartition& b) noexcept {
#if PAMCTL_VECTOR_EXP
  return vector_exp_level() == 2 && !a.batch_c_.empty() && !b.batch_c_.empty() && a.size() <= 8 && b.size() <= 8;
#else
  (void)a;
  (void)b;
  return false;
#endif
}

std::vector<std::int64_t> PairKernel::tables(std::size_t k0, std::size_t k1) {
  const std::size_t rules = k0 * k1, chunks = (rules + 7) / 8;
  std::vector<std::int64_t> idx(16 * chunks, 0);
  for (std::size_t l = 0; l < rules; ++l) {
    const std::size_t r = l / 8, j = l % 8;
    idx[16 * r + j] = static_cast<std::int64_t>(l / k1);
    idx[16 * r + 8 + j] = static_cast<std::int64_t>(l % k1);
  }
  return idx;
}

double PairKernel::eval(const InputPartition& a, const InputPartition& b, double x0, double x1, double* mu, double* xi,
                        const std::int64_t* idx, double no_firing) noexcept {
#if PAMCTL_VECTOR_EXP
  return pair_eval_avx512(a.batch_c_.data(), a.batch_sc_.data(), a.batch_gauss_.data(), a.size(), b.batch_c_.data(),
                          b.batch_sc_.data(), b.batch_gauss_.data(), b.size(), x0, x1, mu, xi, idx, no_firing);
#else
  (void)a, (void)b, (void)x0, (void)x1, (void)mu, (void)xi, (void)idx, (void)no_firing;
  return 0.0;
#endif
}

}  // namespace detail

}  // namespace pamctl::fuzzy
