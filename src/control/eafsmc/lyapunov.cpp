/// @file lyapunov.cpp
/// The Lyapunov monitor of eq 38: V_j = ½ (s_j² + Σ_c ‖θ*_c − θ_c‖² / χ_c + ‖θ*_hj − θ_hj‖² / χ_hj)
/// per joint (c over joint j's grid columns θ_fj, θ_bj1..θ_bjm), logged as ctrl.V<j> when
/// log_lyapunov is set. θ* defaults to θ(0); the study sets it to the final θ of a first run
/// (set_lyapunov_reference) and counts the samples where V_j grows outside |s_j| ≤ lyapunov_s_bound.

#include <stdexcept>

#include "pamctl/control/eafsmc.hpp"

namespace pamctl {

namespace {

// acc[c] = Σ_l (a_lc − b_lc)² over the rows of two row-major R × p matrices, l in order; P > 0
// fixes p at compile time.
template <Eigen::Index P>
void squared_column_distances(const double* a, const double* b, Eigen::Index R, Eigen::Index p, double* acc) noexcept {
  if constexpr (P > 0) {
    // The sums in a local array the compiler keeps in registers (acc may alias a and b for all it
    // knows, so summing into acc stores and reloads every column at every row): the same
    // additions in the same order.
    double sum[P] = {};
    for (Eigen::Index l = 0; l < R; ++l, a += P, b += P)
      for (Eigen::Index c = 0; c < P; ++c) {
        const double d = a[c] - b[c];
        sum[c] += d * d;
      }
    for (Eigen::Index c = 0; c < P; ++c) acc[c] = sum[c];
  } else {
    for (Eigen::Index c = 0; c < p; ++c) acc[c] = 0.0;
    for (Eigen::Index l = 0; l < R; ++l, a += p, b += p)
      for (Eigen::Index c = 0; c < p; ++c) {
        const double d = a[c] - b[c];
        acc[c] += d * d;
      }
  }
}

}  // namespace

void Eafsmc::set_lyapunov_reference(const EafsmcState& theta_star) {
  if (theta_star.grid.rows() != st_.grid.rows() || theta_star.grid.cols() != st_.grid.cols() ||
      theta_star.theta_h.rows() != st_.theta_h.rows() || theta_star.theta_h.cols() != st_.theta_h.cols())
    throw std::invalid_argument("eafsmc: Lyapunov reference has the wrong shape");
  ref_ = theta_star;
}

void Eafsmc::lyapunov_all(double* out) const noexcept {
  // V_j = ½ (s_j² + Σ_{c of joint j} ‖θ*_c − θ_c‖² / χ_c + ‖θ*_hj − θ_hj‖² / χ_hj): the squared
  // distances of all m + m² grid columns in one pass over the (row-major) rules.
  const Eigen::Index n = lambda_.size();
  const Eigen::Index p = st_.grid.cols(), R = st_.grid.rows();
  double* const acc = lyap_acc_.data();
  if (p == 6)  // two joints: the same sums with p known to the compiler (it vectorises them)
    squared_column_distances<6>(ref_.grid.data(), st_.grid.data(), R, 6, acc);
  else
    squared_column_distances<0>(ref_.grid.data(), st_.grid.data(), R, p, acc);
  auto term = [&](Eigen::Index col) {
    const double chi = chi_grid_[col];
    return chi > 0 ? acc[col] / chi : 0.0;
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    double v = s_[j] * s_[j];
    v += term(j);
    for (Eigen::Index q = 0; q < n; ++q) v += term(n + j * n + q);
    if (c_.chi_h[j] > 0) v += (ref_.theta_h.col(j) - st_.theta_h.col(j)).squaredNorm() / c_.chi_h[j];
    out[j] = 0.5 * v;
  }
}

}  // namespace pamctl
