#include "pamctl/control/eafsmc.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "pamctl/fuzzy/sparse.hpp"

namespace pamctl {

namespace {
fuzzy::GridBasis make_grid(const fuzzy::InputPartition& p, std::size_t m) {
  return fuzzy::GridBasis(std::vector<fuzzy::InputPartition>(m, p));
}
}  // namespace

Eafsmc::Eafsmc(const EafsmcConfig& c)
    : Controller(c.lambda),
      c_(c),
      grid_(make_grid(c.mf_grid, static_cast<std::size_t>(c.lambda.size()))),
      single_(make_grid(c.mf_single, 1)),
      ws_grid_(grid_.make_workspace()),
      ws_single_(single_.make_workspace()) {
  const Eigen::Index m = c_.lambda.size();
  const auto R = static_cast<Eigen::Index>(grid_.rule_count());
  const auto k = static_cast<Eigen::Index>(single_.rule_count());
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("eafsmc: " + what);
  };
  need(m >= 1, "needs at least one joint");
  need((c_.lambda.array() > 0).all(), "lambda must be > 0");
  need(c_.chi_f.size() == m && c_.chi_h.size() == m, "chi_f and chi_h need one entry per joint");
  need(c_.chi_b.rows() == m && c_.chi_b.cols() == m, "chi_b must be m x m");
  need(c_.B0.rows() == m && c_.B0.cols() == m, "B0 must be m x m");
  need((c_.chi_f.array() >= 0).all() && (c_.chi_b.array() >= 0).all() && (c_.chi_h.array() >= 0).all(),
       "adaptation gains must be >= 0");
  need(c_.robust_K.size() == m && c_.robust_phi.size() == m, "robust K and boundary layer need one entry per joint");
  need((c_.robust_K.array() >= 0).all() && (c_.robust_phi.array() > 0).all(), "robust K >= 0, boundary layer > 0");
  if (c_.projection) {
    need(c_.sigma_min > 0 && c_.sigma_max > c_.sigma_min && c_.skew_max >= 0,
         "projection needs 0 < sigma_min < sigma_max and skew_max >= 0");
    const Eigen::MatrixXd S0 = 0.5 * (c_.B0 + c_.B0.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S0);
    need(es.eigenvalues().minCoeff() >= c_.sigma_min - 1e-12 && es.eigenvalues().maxCoeff() <= c_.sigma_max + 1e-12,
         "B0's symmetric part must have eigenvalues in [sigma_min, sigma_max]");
  }
  st_.grid = Eigen::MatrixXd::Zero(R, m + m * m);
  st_.theta_h = Eigen::MatrixXd::Zero(k, m);
  chi_grid_ = Eigen::VectorXd::Zero(m + m * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    chi_grid_[j] = c_.chi_f[j];
    for (Eigen::Index q = 0; q < m; ++q) chi_grid_[m + j * m + q] = c_.chi_b(j, q);
  }
  est_ = Eigen::VectorXd::Zero(m + m * m);
  gain_ = Eigen::VectorXd::Zero(m + m * m);
  reset_state();
  ref_ = st_;
  for (auto* v : {&e_, &de_, &F_, &H_, &rhs_, &tau_, &s_prev_}) *v = Eigen::VectorXd::Zero(m);
  xi_ = Eigen::VectorXd::Zero(R);
  B_ = Eigen::MatrixXd::Zero(m, m);
  xis_ = Eigen::MatrixXd::Zero(k, m);
  share_single_ = c_.mf_single == c_.mf_grid;
  need(c_.sparse_threshold >= 0.0 && c_.sparse_threshold < 1.0, "sparse_threshold must be in [0, 1)");
  need(c_.sparse_rule_threshold >= 0.0 && c_.sparse_rule_threshold < 1.0, "sparse_rule_threshold must be in [0, 1)");
  sparse_ = c_.sparse_threshold > 0.0;
  if (sparse_) sxi_ = fuzzy::make_sparse_basis(grid_);
  pB_ = Eigen::MatrixXd::Zero(m, m);
  pS_ = pB_;
  pA_ = pB_;
  pmu_ = Eigen::VectorXd::Zero(m);
  pV_ = pB_;
  pT_ = pB_;
  pLU_ = pB_;
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("F" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("H" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) internal_names_.push_back("B" + std::to_string(j + 1) + std::to_string(q + 1));
  internal_names_.push_back("detB");
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("V" + std::to_string(j + 1));
}

std::size_t Eafsmc::rule_count() const noexcept {
  const std::size_t m = static_cast<std::size_t>(lambda_.size());
  return (m + 1) * grid_.rule_count() + single_.rule_count();
}

void Eafsmc::set_lyapunov_reference(const EafsmcState& theta_star) {
  if (theta_star.grid.rows() != st_.grid.rows() || theta_star.grid.cols() != st_.grid.cols() ||
      theta_star.theta_h.rows() != st_.theta_h.rows() || theta_star.theta_h.cols() != st_.theta_h.cols())
    throw std::invalid_argument("eafsmc: Lyapunov reference has the wrong shape");
  ref_ = theta_star;
}

void Eafsmc::reset_state() {
  const Eigen::Index n = lambda_.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    st_.grid.col(j).setConstant(c_.theta_f0);
    for (Eigen::Index q = 0; q < n; ++q) st_.grid.col(n + j * n + q).setConstant(c_.B0(j, q));
  }
  st_.theta_h.setConstant(c_.theta_h0);
}

void Eafsmc::reset(const Measurement& m, const ReferenceSample& r) {
  reset_state();
  compute_surface(m, r, e_, de_);
  tau_.setZero();
  projections_ = 0;
  started_ = false;
}

void Eafsmc::project_all() noexcept {
  const Eigen::Index R = st_.grid.rows();
  if (lambda_.size() != 2) {
    for (Eigen::Index l = 0; l < R; ++l) project_rule(l);
    return;
  }
  // Fast membership test of P for every rule, branch-free over the contiguous columns 2..5
  // (b11, b12, b21, b22) so that it vectorises; only the rules outside P are projected.
  const double lo = c_.sigma_min, hi = c_.sigma_max, k2 = c_.skew_max * c_.skew_max;
  const auto a = st_.grid.col(2).array(), d = st_.grid.col(5).array();
  const auto b = 0.5 * (st_.grid.col(3).array() + st_.grid.col(4).array());
  const auto w = 0.5 * (st_.grid.col(3).array() - st_.grid.col(4).array());
  // Violation measure ≤ 0 inside P: every condition as a difference that must be ≥ 0.
  const auto inside = (a - lo)
                          .min(d - lo)
                          .min(hi - a)
                          .min(hi - d)
                          .min((a - lo) * (d - lo) - b * b)
                          .min((hi - a) * (hi - d) - b * b)
                          .min(k2 - 2.0 * w * w);
  if (inside.minCoeff() >= 0.0) return;  // the common case: every rule inside P
  for (Eigen::Index l = 0; l < R; ++l) project_rule(l);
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
    if (sym_ok && skew_ok) return;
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
    return;
  }
  // General m: eigen-decompose the symmetric part (cyclic Jacobi on preallocated matrices).
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) pB_(j, q) = G(l, m + j * m + q);
  pS_ = 0.5 * (pB_ + pB_.transpose());
  pA_ = 0.5 * (pB_ - pB_.transpose());
  // Fast test first (Cholesky of S − σ_min I and σ_max I − S): most rules are inside P.
  if (pA_.norm() <= c_.skew_max && positive_definite_shift(pS_, c_.sigma_min, 1.0) &&
      positive_definite_shift(pS_, c_.sigma_max, -1.0))
    return;
  symmetric_eigen(pS_, pmu_, pV_);
  pT_.col(0) = pmu_;  // eigenvalues before clipping
  pmu_ = pmu_.cwiseMax(c_.sigma_min).cwiseMin(c_.sigma_max);
  const double an = pA_.norm();
  if ((pT_.col(0) - pmu_).cwiseAbs().maxCoeff() == 0.0 && an <= c_.skew_max) return;
  ++projections_;
  pT_.noalias() = pV_ * pmu_.asDiagonal();
  pS_.noalias() = pT_.lazyProduct(pV_.transpose());
  if (an > c_.skew_max) pA_ *= c_.skew_max / an;
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) G(l, m + j * m + q) = pS_(j, q) + pA_(j, q);
}

bool Eafsmc::positive_definite_shift(const Eigen::MatrixXd& S, double shift, double sign) noexcept {
  // Cholesky of sign·(S − shift I) in pLU_ (semidefinite accepted: eigenvalues on the bound are
  // inside P); no allocation.
  const Eigen::Index m = S.rows();
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) pLU_(i, j) = sign * (S(i, j) - (i == j ? shift : 0.0));
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = pLU_(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= pLU_(j, k) * pLU_(j, k);
    if (!(d > 1e-14 * (1.0 + std::abs(shift)))) return false;
    const double r = std::sqrt(d);
    pLU_(j, j) = r;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = pLU_(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= pLU_(i, k) * pLU_(j, k);
      pLU_(i, j) = v / r;
    }
  }
  return true;
}

void Eafsmc::symmetric_eigen(Eigen::MatrixXd& A, Eigen::VectorXd& w, Eigen::MatrixXd& V) noexcept {
  // Cyclic Jacobi rotations (A is destroyed): allocation-free and accurate for small m.
  const Eigen::Index m = A.rows();
  V.setIdentity();
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0.0;
    for (Eigen::Index p = 0; p < m; ++p)
      for (Eigen::Index q = p + 1; q < m; ++q) off += A(p, q) * A(p, q);
    if (off <= 1e-30 * (A.squaredNorm() + 1e-300)) break;
    for (Eigen::Index p = 0; p < m; ++p) {
      for (Eigen::Index q = p + 1; q < m; ++q) {
        if (A(p, q) == 0.0) continue;
        const double theta = (A(q, q) - A(p, p)) / (2.0 * A(p, q));
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (Eigen::Index k = 0; k < m; ++k) {  // A ← Jᵀ A J
          const double akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - s * akq;
          A(k, q) = s * akp + c * akq;
        }
        for (Eigen::Index k = 0; k < m; ++k) {
          const double apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - s * aqk;
          A(q, k) = s * apk + c * aqk;
        }
        for (Eigen::Index k = 0; k < m; ++k) {
          const double vkp = V(k, p), vkq = V(k, q);
          V(k, p) = c * vkp - s * vkq;
          V(k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  w = A.diagonal();
}

double Eafsmc::solve_in_place(const Eigen::MatrixXd& B, const Eigen::VectorXd& rhs, Eigen::VectorXd& x) noexcept {
  // Gaussian elimination with partial pivoting on preallocated copies; returns det(B).
  const Eigen::Index m = B.rows();
  pLU_ = B;
  x = rhs;
  double det = 1.0;
  for (Eigen::Index k = 0; k < m; ++k) {
    Eigen::Index piv = k;
    for (Eigen::Index i = k + 1; i < m; ++i)
      if (std::abs(pLU_(i, k)) > std::abs(pLU_(piv, k))) piv = i;
    if (pLU_(piv, k) == 0.0) return 0.0;
    if (piv != k) {
      pLU_.row(k).swap(pLU_.row(piv));
      std::swap(x[k], x[piv]);
      det = -det;
    }
    det *= pLU_(k, k);
    for (Eigen::Index i = k + 1; i < m; ++i) {
      const double f = pLU_(i, k) / pLU_(k, k);
      for (Eigen::Index c = k; c < m; ++c) pLU_(i, c) -= f * pLU_(k, c);
      x[i] -= f * x[k];
    }
  }
  for (Eigen::Index k = m - 1; k >= 0; --k) {
    double v = x[k];
    for (Eigen::Index c = k + 1; c < m; ++c) v -= pLU_(k, c) * x[c];
    x[k] = v / pLU_(k, k);
  }
  return det;
}

ControlStatus Eafsmc::update(double t, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  const Eigen::Index n = lambda_.size();
  // 1. Adaptation over the last period with the rates sampled at the previous step (forward
  //    Euler, dt = elapsed time): θ_k = θ_{k−1} + dt · θ̇(t_{k−1}).
  if (started_ && !adaptation_frozen()) {
    const double dt = t - t_prev_;
    const double g = (c_.printed_sign ? -1.0 : 1.0) * dt;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double sj = s_prev_[j];
      gain_[j] = g * chi_grid_[j] * sj;
      for (Eigen::Index q = 0; q < n; ++q)
        gain_[n + j * n + q] = g * chi_grid_[n + j * n + q] * sj * (c_.tau_in_b_law ? tau_[q] : 1.0);
      st_.theta_h.col(j) += (g * c_.chi_h[j] * sj) * xis_.col(j);
    }
    if (!gain_.allFinite() || !st_.theta_h.allFinite()) return ControlStatus::NonFinite;
    if (sparse_) {
      fuzzy::sparse_rank1(st_.grid, sxi_, gain_);  // only the rules listed at t_{k−1} change
      if (c_.projection)
        for (std::size_t t = 0; t < sxi_.count; ++t) project_rule(static_cast<Eigen::Index>(sxi_.index[t]));
    } else {
      st_.grid.noalias() += xi_ * gain_.transpose();  // θ_l += ξ_l · [χ s (τ)] for every rule l
      if (c_.projection) project_all();
    }
  }

  // 2. Surface and fuzzy bases at t_k.
  compute_surface(m, r, e_, de_);
  const std::span<const double> sspan(s_.data(), static_cast<std::size_t>(n));
  const double fired =
      sparse_ ? (c_.sparse_rule_threshold > 0.0 ? fuzzy::eval_sparse_pruned(grid_, sspan, c_.sparse_threshold,
                                                                            c_.sparse_rule_threshold, sxi_, ws_grid_)
                                                : fuzzy::eval_sparse(grid_, sspan, c_.sparse_threshold, sxi_, ws_grid_))
              : grid_.eval(sspan, std::span<double>(xi_.data(), static_cast<std::size_t>(xi_.size())), ws_grid_);
  if (!(fired > 0.0)) return ControlStatus::InputOutOfRange;
  if (share_single_) {
    // Same partition for ĥ_j as for the grid: ξ_j(s_j) is input j's normalised membership
    // vector, already computed by the grid evaluation.
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto mu = grid_.normalized_memberships(ws_grid_, static_cast<std::size_t>(j));
      for (std::size_t a = 0; a < mu.size(); ++a) xis_(static_cast<Eigen::Index>(a), j) = mu[a];
    }
  } else {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double sj = s_[j];
      const double f1 =
          single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xis_.col(j).data(), static_cast<std::size_t>(xis_.rows())), ws_single_);
      if (!(f1 > 0.0)) return ControlStatus::InputOutOfRange;
    }
  }

  // 3. Estimates (eq 27–30) and the control law (eq 26).
  if (sparse_) {
    fuzzy::sparse_gemv_t(st_.grid, sxi_, est_);
  } else {
    est_.noalias() = st_.grid.transpose() * xi_;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    F_[j] = est_[j];
    H_[j] = st_.theta_h.col(j).dot(xis_.col(j));
    for (Eigen::Index q = 0; q < n; ++q) B_(j, q) = est_[n + j * n + q];
  }
  rhs_ = r.ddq - F_ - lambda_.cwiseProduct(de_) - H_;
  if (n == 2) {
    det_ = B_(0, 0) * B_(1, 1) - B_(0, 1) * B_(1, 0);
    const double scale = B_.cwiseAbs().maxCoeff();
    if (!(std::abs(det_) > 1e-12 * scale * scale)) return ControlStatus::EstimateSingular;
    tau_[0] = (B_(1, 1) * rhs_[0] - B_(0, 1) * rhs_[1]) / det_;
    tau_[1] = (-B_(1, 0) * rhs_[0] + B_(0, 0) * rhs_[1]) / det_;
  } else {
    const double scale = B_.cwiseAbs().maxCoeff();
    det_ = solve_in_place(B_, rhs_, tau_);
    if (!(std::abs(det_) > 1e-12 * std::pow(scale, static_cast<double>(n)))) return ControlStatus::EstimateSingular;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (c_.robust_K[j] > 0.0) {
      const double x = s_[j] / c_.robust_phi[j];
      tau_[j] -= c_.robust_K[j] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
    }
  }
  if (!tau_.allFinite() || !est_.allFinite()) return ControlStatus::NonFinite;
  u = tau_;
  s_prev_ = s_;
  t_prev_ = t;
  started_ = true;
  return ControlStatus::Ok;
}

double Eafsmc::lyapunov(Eigen::Index j) const noexcept {
  const Eigen::Index n = lambda_.size();
  double v = s_[j] * s_[j];
  auto term = [&](Eigen::Index col) {
    const double chi = chi_grid_[col];
    return chi > 0 ? (ref_.grid.col(col) - st_.grid.col(col)).squaredNorm() / chi : 0.0;
  };
  v += term(j);
  for (Eigen::Index q = 0; q < n; ++q) v += term(n + j * n + q);
  if (c_.chi_h[j] > 0) v += (ref_.theta_h.col(j) - st_.theta_h.col(j)).squaredNorm() / c_.chi_h[j];
  return 0.5 * v;
}

void Eafsmc::internals(double* out) const noexcept {
  const Eigen::Index n = lambda_.size();
  Eigen::Index c = 0;
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = F_[j];
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = H_[j];
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index q = 0; q < n; ++q) out[c++] = B_(j, q);
  out[c++] = det_;
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = lyapunov(j);
}

void Eafsmc::evaluate(const Eigen::VectorXd& s, Eigen::VectorXd& F, Eigen::MatrixXd& B, Eigen::VectorXd& H) const {
  const Eigen::Index n = lambda_.size();
  Eigen::VectorXd xi(xi_.size()), xs(xis_.rows());
  (void)grid_.eval(std::span<const double>(s.data(), static_cast<std::size_t>(n)),
                   std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws_grid_);
  const Eigen::VectorXd est = st_.grid.transpose() * xi;
  F = est.head(n);
  B.resize(n, n);
  H.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index q = 0; q < n; ++q) B(j, q) = est[n + j * n + q];
    const double sj = s[j];
    (void)single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xs.data(), static_cast<std::size_t>(xs.size())), ws_single_);
    H[j] = st_.theta_h.col(j).dot(xs);
  }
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
