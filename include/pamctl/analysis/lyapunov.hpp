#pragma once
/// @file lyapunov.hpp
/// The a-posteriori Lyapunov check of eq 38–40 along a logged run: a controller with a Lyapunov
/// monitor (Controller::lyapunov_rerun; EAFSMC) logs V_j as ctrl.V<j>, with θ* = the final θ of a
/// first run; the check counts the samples where V_j grows, and where it grows while |s_j| lies
/// outside the boundary layer (eq 40 says V̇_j ≤ 0 there).

#include <vector>

#include "pamctl/sim/log.hpp"

namespace pamctl {

/// Lyapunov check of eq 38 along a run, a posteriori: θ* = the final θ.
struct LyapunovCheck {
  bool available = false;
  double s_bound = 0;                      ///< |s_j| above which ΔV_j > 0 counts as a violation [rad/s]
  std::vector<double> violation_fraction;  ///< per joint: share of samples with ΔV_j > 0 and |s_j| > bound
  std::vector<double> increase_fraction;   ///< per joint: share of samples with ΔV_j > 0 at all
  std::vector<double> V0, Vend;            ///< V_j at start and end
};

/// The check from the log's ctrl.V<j> and s<j> columns (j = 1, 2, ... while ctrl.V<j> exists).
[[nodiscard]] LyapunovCheck check_lyapunov(const SignalLog& log, double s_bound);

}  // namespace pamctl
