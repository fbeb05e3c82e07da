/// @file linalg.cpp
/// Small dense linear algebra for EAFSMC on preallocated workspace (no allocation in update()):
/// the Cholesky test of the projection, cyclic Jacobi eigenvalues (projection.cpp, m > 2) and the
/// solve B̂ τ = rhs of eq 26 for m > 2 (eafsmc.cpp).

#include <cmath>
#include <utility>

#include "pamctl/control/eafsmc.hpp"

namespace pamctl {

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

}  // namespace pamctl
