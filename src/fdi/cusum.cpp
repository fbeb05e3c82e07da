#include "pamctl/fdi/cusum.hpp"

#include <cmath>

namespace pamctl::fdi {

double arl0(const CusumParams& p) noexcept {
  const double a = 2.0 * p.drift * (p.threshold + 1.166);
  if (p.drift <= 0.0) return (p.threshold + 1.166) * (p.threshold + 1.166);  // the limit ν → 0
  return (std::exp(a) - 1.0 - a) / (2.0 * p.drift * p.drift);
}

double threshold_for_arl0(double drift, double samples) noexcept {
  // arl0 is increasing in h: bisection on [0, 1e4].
  double lo = 0.0, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * arl0({drift, mid}) < samples ? lo : hi) = mid;
  }
  return hi;
}

bool Cusum::update(double z) noexcept {
  if (!std::isfinite(z)) return false;
  up_ = std::fmax(0.0, up_ + z - p_.drift);
  down_ = std::fmax(0.0, down_ - z - p_.drift);
  return alarm();
}

}  // namespace pamctl::fdi
