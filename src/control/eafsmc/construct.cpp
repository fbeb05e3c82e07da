/// @file construct.cpp
/// EAFSMC's construction, in steps: the configuration's values alone (before anything is
/// allocated), the adaptive state and its bookkeeping, the warm start's fit, the workspace of
/// update() (preallocated: the update allocates nothing) with the choice of the kernel table, and
/// the names of the logged internals. The law itself: eafsmc.cpp.

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>
#include <vector>

#include "kernels.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/fuzzy/sparse.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

namespace {
fuzzy::GridBasis make_grid(const fuzzy::InputPartition& p, std::size_t m) {
  return fuzzy::GridBasis(std::vector<fuzzy::InputPartition>(m, p));
}

void need(bool ok, const char* key, const std::string& what) {  // key: where the reader reports it
  if (!ok) throw ParamError(key, "eafsmc: " + what);
}
}  // namespace

Eafsmc::Eafsmc(const EafsmcConfig& c)
    : Controller(c.lambda),
      c_(c),
      grid_(make_grid(c.mf_grid, static_cast<std::size_t>(c.lambda.size()))),
      single_(make_grid(c.mf_single, 1)),
      ws_grid_(grid_.make_workspace()),
      ws_single_(single_.make_workspace()) {
  const auto R = static_cast<Eigen::Index>(grid_.rule_count());
  const auto k = static_cast<Eigen::Index>(single_.rule_count());
  check_config();
  allocate_state(R, k);
  check_warm_start(R, k);
  reset_state();
  if (c_.projection && c_.warm_grid.size() > 0)
    for (Eigen::Index l = 0; l < R; ++l)
      need(margin_[l] >= -margin_slack_, "warm_start",
           "rule " + std::to_string(l + 1) +
               "'s warm-start B lies outside the projection set P (sigma_min, "
               "sigma_max, skew_max)");
  allocate_workspace(R, k);
  name_internals();
}

void Eafsmc::check_config() {
  const Eigen::Index m = c_.lambda.size();
  need(m >= 1, "lambda", "needs at least one joint");
  need((c_.lambda.array() > 0).all(), "lambda", "lambda must be > 0");
  need(c_.chi_f.size() == m && c_.chi_h.size() == m, "chi_f", "chi_f and chi_h need one entry per joint");
  need(c_.chi_b.rows() == m && c_.chi_b.cols() == m, "chi_b", "chi_b must be m x m");
  need(c_.B0.rows() == m && c_.B0.cols() == m, "B0", "B0 must be m x m");
  need((c_.chi_f.array() >= 0).all() && (c_.chi_b.array() >= 0).all() && (c_.chi_h.array() >= 0).all(), "chi_f",
       "adaptation gains must be >= 0");
  need(c_.robust_K.size() == m && c_.robust_phi.size() == m, "robust.K",
       "robust K and boundary layer need one entry per joint");
  need((c_.robust_K.array() >= 0).all() && (c_.robust_phi.array() > 0).all(), "robust.K",
       "robust K >= 0, boundary layer > 0");
  need(std::isfinite(c_.theta_f_max) && std::isfinite(c_.theta_h_max) && c_.theta_f_max >= 0 && c_.theta_h_max >= 0,
       "projection.theta_f_max", "theta_f_max and theta_h_max must be >= 0 (0 = no box)");
  need(c_.theta_f_max == 0 || std::abs(c_.theta_f0) <= c_.theta_f_max, "theta_f0",
       "theta_f0 must lie inside [-theta_f_max, theta_f_max]");
  need(c_.theta_h_max == 0 || std::abs(c_.theta_h0) <= c_.theta_h_max, "theta_h0",
       "theta_h0 must lie inside [-theta_h_max, theta_h_max]");
  box_ = c_.theta_f_max > 0 || c_.theta_h_max > 0;
  need(c_.premise_gain.size() == m, "premise_gain", "premise_gain needs one entry per joint");
  need((c_.premise_gain.array() > 0).all() && c_.premise_gain.allFinite(), "premise_gain",
       "premise_gain must be finite and > 0");
  robust_ = RobustAdaptation(c_.adaptation, m);
  need(!(robust_.leaks() && c_.sparse_threshold > 0.0), "adaptation.leakage",
       "leakage is not available with sparse_threshold > 0 (it would touch every rule every step); use "
       "adaptation.dead_zone or the box projection");
  if (c_.projection) {
    need(c_.sigma_min > 0 && c_.sigma_max > c_.sigma_min && c_.skew_max >= 0, "projection.sigma_max",
         "projection needs 0 < sigma_min < sigma_max and skew_max >= 0");
    const Eigen::MatrixXd S0 = 0.5 * (c_.B0 + c_.B0.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S0);
    need(es.eigenvalues().minCoeff() >= c_.sigma_min - 1e-12 && es.eigenvalues().maxCoeff() <= c_.sigma_max + 1e-12,
         "B0", "B0's symmetric part must have eigenvalues in [sigma_min, sigma_max]");
  }
}

void Eafsmc::allocate_state(Eigen::Index R, Eigen::Index k) {
  const Eigen::Index m = c_.lambda.size();
  st_.grid = ThetaMatrix::Zero(R, m + m * m);
  st_.theta_h = Eigen::MatrixXd::Zero(k, m);
  margin_ = Eigen::VectorXd::Zero(R);
  lyap_acc_ = Eigen::VectorXd::Zero(m + m * m);
  // Rounding allowances of the margin bookkeeping (see the @system block): inside P every entry
  // of B_l is at most σ_max + κ in magnitude, so one update's rounding error has Frobenius norm
  // ≤ m · 2⁻⁵³ (σ_max + κ) (taken ×4); an exact d(B_l) is trusted to 1e-12 of the same scale.
  const double scale = static_cast<double>(m) * (1.0 + std::abs(c_.sigma_max) + std::abs(c_.skew_max));
  margin_eta_ = 4.0 * 1.1102230246251565e-16 * scale;
  margin_slack_ = 1e-12 * scale;
  pB_ = Eigen::MatrixXd::Zero(m, m);
  pS_ = pB_;
  pA_ = pB_;
  pmu_ = Eigen::VectorXd::Zero(m);
  pV_ = pB_;
  pT_ = pB_;
  pLU_ = pB_;
  chi_grid_ = Eigen::VectorXd::Zero(m + m * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    chi_grid_[j] = c_.chi_f[j];
    for (Eigen::Index q = 0; q < m; ++q) chi_grid_[m + j * m + q] = c_.chi_b(j, q);
  }
  est_ = Eigen::VectorXd::Zero(m + m * m);
  est_chains_ = Eigen::VectorXd::Zero(3 * (m + m * m));
  gain_ = Eigen::VectorXd::Zero(m + m * m);
}

void Eafsmc::check_warm_start(Eigen::Index R, Eigen::Index k) const {
  const Eigen::Index m = c_.lambda.size();
  if (c_.warm_grid.size() > 0 || c_.warm_h.size() > 0) {
    need(c_.warm_grid.rows() == R && c_.warm_grid.cols() == m + m * m && c_.warm_h.rows() == k && c_.warm_h.cols() == m,
         "warm_start", "the warm-start consequents do not fit this controller's rule grid");
    need(c_.warm_grid.allFinite() && c_.warm_h.allFinite(), "warm_start", "warm-start consequents must be finite");
    need(c_.theta_f_max == 0 || c_.warm_grid.leftCols(m).cwiseAbs().maxCoeff() <= c_.theta_f_max, "warm_start",
         "a warm-start F consequent lies outside [-theta_f_max, theta_f_max]");
    need(c_.theta_h_max == 0 || c_.warm_h.cwiseAbs().maxCoeff() <= c_.theta_h_max, "warm_start",
         "a warm-start H consequent lies outside [-theta_h_max, theta_h_max]");
  }
}

void Eafsmc::allocate_workspace(Eigen::Index R, Eigen::Index k) {
  const Eigen::Index m = c_.lambda.size();
  ref_ = st_;
  for (auto* v : {&e_, &de_, &F_, &H_, &rhs_, &tau_, &s_prev_, &sg_, &leak_a_}) *v = Eigen::VectorXd::Zero(m);
  b0_row_ = Eigen::VectorXd::Zero(m + m * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    b0_row_[j] = c_.theta_f0;
    for (Eigen::Index q = 0; q < m; ++q) b0_row_[m + j * m + q] = c_.B0(j, q);
  }
  xi_ = Eigen::VectorXd::Zero(R);
  xi_next_ = xi_;
  kernels_ = &detail::eafsmc::select_kernels(true, 2);  // the widest passes this CPU runs
  B_ = Eigen::MatrixXd::Zero(m, m);
  xis_ = Eigen::MatrixXd::Zero(k, m);
  share_single_ = c_.mf_single == c_.mf_grid;
  need(c_.sparse_threshold >= 0.0 && c_.sparse_threshold < 1.0, "sparse_threshold",
       "sparse_threshold must be in [0, 1)");
  need(c_.sparse_rule_threshold >= 0.0 && c_.sparse_rule_threshold < 1.0, "sparse_rule_threshold",
       "sparse_rule_threshold must be in [0, 1)");
  sparse_ = c_.sparse_threshold > 0.0;
  if (sparse_) {
    sxi_ = fuzzy::make_sparse_basis(grid_);
    sxi_next_ = fuzzy::make_sparse_basis(grid_);
  }
  fixed_two_ = m == 2 && !sparse_;
}

void Eafsmc::name_internals() {
  const Eigen::Index m = c_.lambda.size();
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("F" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("H" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index q = 0; q < m; ++q) internal_names_.push_back("B" + std::to_string(j + 1) + std::to_string(q + 1));
  internal_names_.push_back("detB");
  if (c_.log_lyapunov)
    for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back("V" + std::to_string(j + 1));
}

}  // namespace pamctl
