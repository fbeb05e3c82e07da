#include "pamctl/analysis/lyapunov.hpp"

#include <cmath>
#include <string>

namespace pamctl {

LyapunovCheck check_lyapunov(const SignalLog& log, double s_bound) {
  LyapunovCheck out;
  out.available = true;
  out.s_bound = s_bound;
  for (std::size_t j = 1; log.has("ctrl.V" + std::to_string(j)); ++j) {
    const auto V = log.column("ctrl.V" + std::to_string(j));
    const auto sj = log.column("s" + std::to_string(j));
    std::size_t inc = 0, viol = 0;
    for (std::size_t k = 1; k < V.size(); ++k) {
      if (V[k] > V[k - 1]) {
        ++inc;
        if (std::abs(sj[k - 1]) > s_bound) ++viol;
      }
    }
    const double n = V.size() > 1 ? static_cast<double>(V.size() - 1) : 1.0;
    out.increase_fraction.push_back(static_cast<double>(inc) / n);
    out.violation_fraction.push_back(static_cast<double>(viol) / n);
    out.V0.push_back(V.empty() ? 0.0 : V.front());
    out.Vend.push_back(V.empty() ? 0.0 : V.back());
  }
  return out;
}

}  // namespace pamctl
