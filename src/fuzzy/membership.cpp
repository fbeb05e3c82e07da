#include "pamctl/fuzzy/membership.hpp"

#include <cassert>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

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

}  // namespace pamctl::fuzzy
