#include "pamctl/analysis/metrics.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

namespace pamctl {

namespace {
// Radix-2 FFT in place. The twiddles of a stage are the recurrence w_{k+1} = w_k · w_len from
// w_0 = 1, the same for every block of the stage: formed once per stage into `tw` (the values a
// per-block recurrence gives, so the same results) instead of once per block.
void fft(std::vector<std::complex<double>>& a, std::vector<std::complex<double>>& tw) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  tw.resize(n / 2);
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2.0 * std::numbers::pi / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    std::complex<double> w(1.0);
    for (std::size_t k = 0; k < len / 2; ++k) {
      tw[k] = w;
      w *= wl;
    }
    for (std::size_t i = 0; i < n; i += len)
      for (std::size_t k = 0; k < len / 2; ++k) {
        const auto u = a[i + k], v = a[i + k + len / 2] * tw[k];
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
      }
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
  thread_local std::vector<std::complex<double>> a, tw;
  if (window.size() != n) {
    window.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      window[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n - 1));
  }
  a.assign(m, 0.0);
  for (std::size_t i = 0; i < n; ++i) a[i] = (x[i] - mean) * window[i];
  fft(a, tw);
  const double df = 1.0 / (static_cast<double>(m) * dt);
  double hi = 0, all = 0;
  for (std::size_t k = 1; k <= m / 2; ++k) {
    const double p = std::norm(a[k]);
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
