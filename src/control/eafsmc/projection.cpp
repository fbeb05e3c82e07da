/// @file projection.cpp
/// Gap G1 of the paper, closed: eq 26 inverts B̂(s), and nothing in eq 31 keeps it invertible.
/// Every rule's m×m matrix B_l is kept in the convex set
///   P = { B : σ_min I ⪯ sym(B) ⪯ σ_max I,  ‖skew(B)‖_F ≤ κ }
/// by the exact Euclidean projection (eigenvalue clipping of the symmetric part, radial clipping
/// of the skew part); B̂(s) = Σ_l ξ_l B_l is then in P too, so xᵀB̂x ≥ σ_min |x|² and B̂ is
/// invertible. Each rule keeps a margin μ_l ≤ d(B_l), its distance to the boundary of P, and is
/// tested exactly only when the margin runs out (the @system block of eafsmc.hpp; the passes
/// over Θ in kernels*.cpp decrease the margins and call project_rule). Also the box clamp of
/// the θ_f and θ_h consequents (theta_f_max, theta_h_max).

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "../../cpu_features.hpp"
#include "pamctl/control/eafsmc.hpp"

namespace pamctl {

double Eafsmc::rule_margin(Eigen::Index l) noexcept {
  // d(B_l) = min(λ_min(S) − σ_min, σ_max − λ_max(S), κ − ‖A‖_F), S = sym(B_l), A = skew(B_l).
  const Eigen::Index m = lambda_.size();
  const auto& G = st_.grid;
  const double lo = c_.sigma_min, hi = c_.sigma_max;
  double lmin, lmax, an;
  if (m == 2) {
    const double a = G(l, 2), d = G(l, 5), b = 0.5 * (G(l, 3) + G(l, 4)), w = 0.5 * (G(l, 3) - G(l, 4));
    const double mean = 0.5 * (a + d), h = 0.5 * (a - d), rad = std::sqrt(h * h + b * b);
    lmin = mean - rad;
    lmax = mean + rad;
    an = std::sqrt(2.0) * std::abs(w);
  } else {
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index q = 0; q < m; ++q) pB_(j, q) = G(l, m + j * m + q);
    pS_ = 0.5 * (pB_ + pB_.transpose());
    pA_ = 0.5 * (pB_ - pB_.transpose());
    an = pA_.norm();
    symmetric_eigen(pS_, pmu_, pV_);
    lmin = pmu_.minCoeff();
    lmax = pmu_.maxCoeff();
  }
  return std::min({lmin - lo, hi - lmax, c_.skew_max - an}) - margin_slack_;
}

namespace {

// Every row of the row-major R × (m + m²) Θ towards b0: θ_c ← b0_c + a_c (θ_c − b0_c) for the m
// θ_f columns, aB for the B block. M > 0 fixes m at compile time.
template <Eigen::Index M>
void leak_rows(double* row, Eigen::Index R, Eigen::Index m, const double* b0, const double* a, double aB) noexcept {
  if constexpr (M > 0) m = M;
  const Eigen::Index p = m + m * m;
  for (Eigen::Index l = 0; l < R; ++l, row += p) {
    for (Eigen::Index c = 0; c < m; ++c) row[c] = b0[c] + a[c] * (row[c] - b0[c]);
    for (Eigen::Index c = m; c < p; ++c) row[c] = b0[c] + aB * (row[c] - b0[c]);
  }
}

// leak_rows for m = 2 (p = 6), two rows at a time: the 12 values of a row pair with their
// coefficients laid out once, so the inner loop has a fixed length of 12 and no column test (the
// compiler fills whole registers; the same operations on every value, so the same results bit for bit).
[[gnu::always_inline]] inline void leak_rows_pairs_body(double* row, Eigen::Index R, const double* b0, const double* a,
                                                        double aB) noexcept {
  double c[12], o[12];
  for (int k = 0; k < 12; ++k) {
    const int col = k % 6;
    c[k] = col < 2 ? a[col] : aB;
    o[k] = b0[col];
  }
  Eigen::Index l = 0;
  for (; l + 2 <= R; l += 2, row += 12)
    for (int k = 0; k < 12; ++k) row[k] = o[k] + c[k] * (row[k] - o[k]);
  if (l < R)
    for (int k = 0; k < 6; ++k) row[k] = o[k] + c[k] * (row[k] - o[k]);
}
// The same body in 256-bit registers where the CPU has AVX2 (no FMA: the same roundings).
[[gnu::target("avx2")]] void leak_rows_pairs_avx2(double* row, Eigen::Index R, const double* b0, const double* a,
                                                  double aB) noexcept {
  leak_rows_pairs_body(row, R, b0, a, aB);
}
void leak_rows_pairs(double* row, Eigen::Index R, const double* b0, const double* a, double aB) noexcept {
  if (detail::cpu_features().avx2)  // detected when the controller picked its kernels (construction)
    leak_rows_pairs_avx2(row, R, b0, a, aB);
  else
    leak_rows_pairs_body(row, R, b0, a, aB);
}

}  // namespace

void Eafsmc::leak(double dt) noexcept {
  // θ ← θ_0 + a (θ − θ_0): a_j for θ_fj and θ_hj, the smallest a_j for the whole B block, so
  // every B_l moves along the segment to B0. P is convex and B0 ∈ P, so B_l stays in P, and
  // d(·) is concave on P: d(B_l') ≥ a d(B_l) + (1 − a) d(B0) ≥ a μ_l, the margin bound kept below.
  const Eigen::Index m = lambda_.size(), R = st_.grid.rows();
  double aB = 1.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    leak_a_[j] = robust_.leak_factor(dt, std::abs(s_prev_[j]));
    aB = std::min(aB, leak_a_[j]);
  }
  if (m == 2)  // two joints: p = 6 known to the compiler, two rows per pass (it vectorises it)
    leak_rows_pairs(st_.grid.data(), R, b0_row_.data(), leak_a_.data(), aB);
  else
    leak_rows<0>(st_.grid.data(), R, m, b0_row_.data(), leak_a_.data(), aB);
  if (c_.projection)
    for (Eigen::Index l = 0; l < R; ++l) margin_[l] = aB * margin_[l] - margin_eta_;
  for (Eigen::Index j = 0; j < m; ++j)
    st_.theta_h.col(j) = (c_.theta_h0 + leak_a_[j] * (st_.theta_h.col(j).array() - c_.theta_h0)).matrix();
}

void Eafsmc::project_rule(Eigen::Index l) noexcept {
  const Eigen::Index m = lambda_.size();
  auto& G = st_.grid;
  if (m == 2) {
    const double b11 = G(l, 2), b12 = G(l, 3), b21 = G(l, 4), b22 = G(l, 5);
    const double a = b11, d = b22, b = 0.5 * (b12 + b21);
    double w = 0.5 * (b12 - b21);
    const double lo = c_.sigma_min, hi = c_.sigma_max;
    const double wmax = c_.skew_max / std::sqrt(2.0);  // ‖[[0, w], [−w, 0]]‖_F = √2 |w|
    const bool sym_ok =
        a >= lo && d >= lo && (a - lo) * (d - lo) >= b * b && a <= hi && d <= hi && (hi - a) * (hi - d) >= b * b;
    const bool skew_ok = std::abs(w) <= wmax;
    if (sym_ok && skew_ok) {
      margin_[l] = rule_margin(l);
      return;
    }
    ++projections_;
    double na = a, nb = b, nd = d;
    if (!sym_ok) {
      const double mean = 0.5 * (a + d), rad = std::hypot(0.5 * (a - d), b);
      const double mu1 = mean + rad, mu2 = mean - rad;
      const double c1 = std::clamp(mu1, lo, hi), c2 = std::clamp(mu2, lo, hi);
      if (!(rad > 0.0)) {
        na = nd = c1;
        nb = 0.0;
      } else {
        // S = μ1 P1 + μ2 P2 with the spectral projector P1 = (S − μ2 I)/(μ1 − μ2), written with
        // μ1 − μ2 = 2 rad so that every entry stays in [−1, 1] (no cancellation when rad ≪ mean).
        const double p11 = 0.5 + (a - d) / (4.0 * rad), p22 = 0.5 - (a - d) / (4.0 * rad), p12 = b / (2.0 * rad);
        na = c2 + (c1 - c2) * p11;
        nb = (c1 - c2) * p12;
        nd = c2 + (c1 - c2) * p22;
      }
    }
    if (!skew_ok) w = std::copysign(wmax, w);
    G(l, 2) = na;
    G(l, 3) = nb + w;
    G(l, 4) = nb - w;
    G(l, 5) = nd;
    margin_[l] = -margin_slack_;  // on the boundary of P now: test exactly at its next update
    return;
  }
  // General m: eigen-decompose the symmetric part (cyclic Jacobi on preallocated matrices).
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) pB_(j, q) = G(l, m + j * m + q);
  pS_ = 0.5 * (pB_ + pB_.transpose());
  pA_ = 0.5 * (pB_ - pB_.transpose());
  // Fast test first (Cholesky of S − σ_min I and σ_max I − S): most rules are inside P.
  if (pA_.norm() <= c_.skew_max && positive_definite_shift(pS_, c_.sigma_min, 1.0) &&
      positive_definite_shift(pS_, c_.sigma_max, -1.0)) {
    margin_[l] = rule_margin(l);
    return;
  }
  symmetric_eigen(pS_, pmu_, pV_);
  pT_.col(0) = pmu_;  // eigenvalues before clipping
  pmu_ = pmu_.cwiseMax(c_.sigma_min).cwiseMin(c_.sigma_max);
  const double an = pA_.norm();
  if ((pT_.col(0) - pmu_).cwiseAbs().maxCoeff() == 0.0 && an <= c_.skew_max) {
    margin_[l] =
        std::min({pmu_.minCoeff() - c_.sigma_min, c_.sigma_max - pmu_.maxCoeff(), c_.skew_max - an}) - margin_slack_;
    return;
  }
  ++projections_;
  pT_.noalias() = pV_ * pmu_.asDiagonal();
  pS_.noalias() = pT_.lazyProduct(pV_.transpose());
  if (an > c_.skew_max) pA_ *= c_.skew_max / an;
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) G(l, m + j * m + q) = pS_(j, q) + pA_(j, q);
  margin_[l] = -margin_slack_;  // on the boundary of P now: test exactly at its next update
}

void Eafsmc::clamp_box() noexcept {
  const Eigen::Index m = lambda_.size();
  if (c_.theta_f_max > 0.0) {
    const double b = c_.theta_f_max;
    for (Eigen::Index l = 0; l < st_.grid.rows(); ++l)
      for (Eigen::Index j = 0; j < m; ++j) st_.grid(l, j) = std::clamp(st_.grid(l, j), -b, b);
  }
  if (c_.theta_h_max > 0.0) st_.theta_h = st_.theta_h.cwiseMax(-c_.theta_h_max).cwiseMin(c_.theta_h_max);
}

double Eafsmc::min_rule_sym_eigenvalue() const {
  const Eigen::Index n = lambda_.size();
  double worst = 1e300;
  Eigen::MatrixXd Bl(n, n);
  for (Eigen::Index l = 0; l < st_.grid.rows(); ++l) {
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index q = 0; q < n; ++q) Bl(j, q) = st_.grid(l, n + j * n + q);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Bl + Bl.transpose()));
    worst = std::min(worst, es.eigenvalues().minCoeff());
  }
  return worst;
}

}  // namespace pamctl
