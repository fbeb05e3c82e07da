#pragma once
// Checks on a run's log shared by the closed-loop tests.
#include <algorithm>
#include <cmath>
#include <string>

#include "pamctl/sim/log.hpp"

namespace pamctl::testing {

/// max_j max_{t >= t0} |e_j| over every joint of the log [rad].
inline double max_error_after(const SignalLog& log, double t0) {
  double worst = 0;
  for (std::size_t r = 0; r < log.rows(); ++r)
    if (log.at(r, 0) >= t0)
      for (std::size_t j = 1; log.has("e" + std::to_string(j)); ++j)
        worst = std::max(worst, std::abs(log.at(r, log.index("e" + std::to_string(j)))));
  return worst;
}

}  // namespace pamctl::testing
