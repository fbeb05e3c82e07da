#pragma once
// Checks on a run's log shared by the closed-loop tests.
#include <gtest/gtest.h>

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

/// `log`'s first `ref.cols()` columns are `ref` exactly: the same names, rows and values (with
/// `nan_equal`, NaN where both are NaN). A lockstep real-time loop's log (its rt.* columns
/// follow) against the simulation's.
inline ::testing::AssertionResult log_starts_with(const SignalLog& log, const SignalLog& ref, bool nan_equal = false) {
  if (log.rows() != ref.rows() || log.cols() < ref.cols())
    return ::testing::AssertionFailure() << log.rows() << " rows x " << log.cols() << " columns against " << ref.rows()
                                         << " x " << ref.cols();
  for (std::size_t c = 0; c < ref.cols(); ++c) {
    if (log.names()[c] != ref.names()[c])
      return ::testing::AssertionFailure() << "column " << c << ": " << log.names()[c] << " against " << ref.names()[c];
    for (std::size_t k = 0; k < ref.rows(); ++k) {
      const double a = log.at(k, c), b = ref.at(k, c);
      if (a == b || (nan_equal && std::isnan(a) && std::isnan(b))) continue;
      return ::testing::AssertionFailure() << ref.names()[c] << " row " << k << ": " << a << " against " << b;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace pamctl::testing
