#include "pamctl/analysis/metrics.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace pamctl {

namespace {
// Radix-2 FFT in place, on the real and imaginary parts in separate arrays (so the butterflies of
// a stage vectorise). The twiddles of a stage are the recurrence w_{k+1} = w_k · w_len from w_0 =
// 1 (std::complex), the same for every block of the stage: formed once per stage. A butterfly is
// std::complex's u ± v, v = a · w, written out: v = (a_r w_r − a_i w_i) + i (a_r w_i + a_i w_r),
// GCC's product for finite values (its __muldc3 recovery is for NaN results only), the same
// operations in the same order, so the same results as the std::complex version.
struct FftBuffers {
  std::vector<double> re, im, twr, twi;
};

void butterflies(double* __restrict ur, double* __restrict ui, double* __restrict vr_, double* __restrict vi_,
                 const double* __restrict twr, const double* __restrict twi, std::size_t half) noexcept {
  for (std::size_t k = 0; k < half; ++k) {
    const double ar = vr_[k], ai = vi_[k];
    const double vr = ar * twr[k] - ai * twi[k], vi = ar * twi[k] + ai * twr[k];
    const double xr = ur[k], xi = ui[k];
    ur[k] = xr + vr;
    ui[k] = xi + vi;
    vr_[k] = xr - vr;
    vi_[k] = xi - vi;
  }
}

void fft(FftBuffers& f) {
  auto& re = f.re;
  auto& im = f.im;
  const std::size_t n = re.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) {
      std::swap(re[i], re[j]);
      std::swap(im[i], im[j]);
    }
  }
  f.twr.resize(n / 2);
  f.twi.resize(n / 2);
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2.0 * std::numbers::pi / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    std::complex<double> w(1.0);
    for (std::size_t k = 0; k < len / 2; ++k) {
      f.twr[k] = w.real();
      f.twi[k] = w.imag();
      w *= wl;
    }
    for (std::size_t i = 0; i < n; i += len)
      butterflies(re.data() + i, im.data() + i, re.data() + i + len / 2, im.data() + i + len / 2, f.twr.data(),
                  f.twi.data(), len / 2);
  }
}
}  // namespace

double high_frequency_ratio(const std::vector<double>& x, double dt, double cutoff_hz) {
  const std::size_t n = x.size();
  if (n < 4) return 0.0;
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  std::size_t m = 1;
  while (m < n) m <<= 1;
  // The Hann window of the last length (the joints of a run share it) and the buffers, per thread.
  thread_local std::vector<double> window;
  thread_local FftBuffers f;
  if (window.size() != n) {
    window.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      window[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n - 1));
  }
  f.re.assign(m, 0.0);
  f.im.assign(m, 0.0);
  for (std::size_t i = 0; i < n; ++i) f.re[i] = (x[i] - mean) * window[i];
  fft(f);
  const double df = 1.0 / (static_cast<double>(m) * dt);
  double hi = 0, all = 0;
  for (std::size_t k = 1; k <= m / 2; ++k) {
    const double p = f.re[k] * f.re[k] + f.im[k] * f.im[k];  // std::norm
    all += p;
    if (static_cast<double>(k) * df > cutoff_hz) hi += p;
  }
  return all > 0 ? hi / all : 0.0;
}

Metrics compute_metrics(const SignalLog& log, const MetricsConfig& cfg, const std::string& input) {
  Metrics out;
  out.config = cfg;
  const auto t = log.column("t");
  std::size_t a = 0;
  while (a < t.size() && t[a] < cfg.t_from - 1e-12) ++a;
  std::size_t b = a;
  while (b < t.size() && t[b] <= cfg.t_to + 1e-12) ++b;
  if (b < a + 2)
    throw std::invalid_argument("metrics: window [" + std::to_string(cfg.t_from) + ", " + std::to_string(cfg.t_to) +
                                "] s holds fewer than two samples");
  const double dt = t[a + 1] - t[a];
  out.window_from = t[a];
  out.window_to = t[b - 1];
  out.samples = b - a;
  for (std::size_t j = 1; log.has("e" + std::to_string(j)); ++j) {
    const std::string js = std::to_string(j);
    const std::size_t ce = log.index("e" + js), cs = log.index("s" + js), cu = log.index(input + js);
    JointMetrics m;
    double se2 = 0, ss2 = 0;
    std::vector<double> u;
    u.reserve(b - a);
    for (std::size_t r = a; r < b; ++r) {
      const double e = log.at(r, ce), ae = std::abs(e);
      const double uu = log.at(r, cu) - cfg.u_offset;
      se2 += e * e;
      ss2 += log.at(r, cs) * log.at(r, cs);
      m.max_abs_e = std::max(m.max_abs_e, ae);
      m.iae += ae * dt;
      m.itae += (t[r] - out.window_from) * ae * dt;
      m.energy += uu * uu * dt;
      if (r > a) m.total_variation += std::abs(log.at(r, cu) - log.at(r - 1, cu));
      u.push_back(uu);
    }
    const double N = static_cast<double>(b - a);
    m.rmse = std::sqrt(se2 / N);
    m.rms_s = std::sqrt(ss2 / N);
    const double len = out.window_to - out.window_from;
    m.tv_rate = len > 0 ? m.total_variation / len : 0.0;
    m.hf_ratio = high_frequency_ratio(u, dt, cfg.hf_cutoff_hz);
    out.joints.push_back(m);
  }
  return out;
}

}  // namespace pamctl
