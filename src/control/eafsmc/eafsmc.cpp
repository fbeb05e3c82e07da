/// @file eafsmc.cpp
/// The EAFSMC law, read top to bottom: reset, update() for any number of joints, and
/// update_two(), the same law for two joints and the dense grid in scalars (construction:
/// construct.cpp). The @system block of
/// include/pamctl/control/eafsmc.hpp states the law; the steps below cite the paper's equations:
///   eq 22     the plant as q̈ = F + B τ with F = −M⁻¹(C + G), B = M⁻¹: what the law estimates
///   eq 23     the sliding surface s = ė + λ e (Controller::compute_surface)
///   eq 24–25  ṡ and the ideal control τ* that makes ṡ = 0 if F, B, H were known
///   eq 26     τ = B̂⁻¹ (q̈_d − F̂ − λ ė − Ĥ): τ* with the fuzzy estimates
///   eq 27–30  F̂_j, b̂_jk over the grid ξ(s), ĥ_j over ξ_j(s_j): singleton consequents θ
///   eq 31     the adaptation laws of θ (corrected: E3 sign, E4 τ_k in the b law)
/// Elsewhere in this folder: construct.cpp (validation, storage, the choice of the kernel
/// table), projection.cpp (G1: keeps every rule's B_l, hence B̂, invertible),
/// lyapunov.cpp (the monitor of eq 38), linalg.cpp (the m × m solve and eigenvalues without
/// allocation), and the passes over Θ per instruction set (kernels.hpp: the table the law calls;
/// kernels_scalar.cpp, kernels_avx2.cpp, kernels_avx512.cpp; kernels.cpp picks one). This file
/// has no intrinsics and no instruction-set conditionals: every SIMD choice is the table's.

#include "pamctl/control/eafsmc.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "kernels.hpp"
#include "pamctl/fuzzy/sparse.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

// ---- the kernel table (test and benchmark hooks) ------------------------------------------------

int Eafsmc::simd_level() const noexcept { return kernels_->level; }
std::string_view Eafsmc::kernel_name() const noexcept { return kernels_->name; }
bool Eafsmc::fma_enabled() const noexcept { return kernels_->fma; }
void Eafsmc::limit_simd(int level) noexcept { kernels_ = &detail::eafsmc::select_kernels(kernels_->fma, level); }
void Eafsmc::use_fma(bool on) noexcept {
  // Off also drops the SIMD level to 0; on again keeps the level (as limit_simd left it).
  kernels_ = &detail::eafsmc::select_kernels(on, on ? kernels_->level : 0);
}

std::size_t Eafsmc::rule_count() const noexcept {
  const std::size_t m = static_cast<std::size_t>(lambda_.size());
  return (m + 1) * grid_.rule_count() + single_.rule_count();
}

void Eafsmc::reset_state() {
  const Eigen::Index n = lambda_.size();
  if (c_.warm_grid.size() > 0) {  // a warm start: the consequents of an earlier run, per rule
    st_.grid = c_.warm_grid;
    st_.theta_h = c_.warm_h;
    if (c_.projection)
      for (Eigen::Index l = 0; l < st_.grid.rows(); ++l) margin_[l] = rule_margin(l);
    return;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    st_.grid.col(j).setConstant(c_.theta_f0);
    for (Eigen::Index q = 0; q < n; ++q) st_.grid.col(n + j * n + q).setConstant(c_.B0(j, q));
  }
  st_.theta_h.setConstant(c_.theta_h0);
  // Every rule starts at B0: one exact margin for all.
  if (c_.projection && st_.grid.rows() > 0) margin_.setConstant(rule_margin(0));
}

void Eafsmc::reset(const Measurement& m, const ReferenceSample& r) {
  reset_state();
  compute_surface(m, r, e_, de_);
  tau_.setZero();
  projections_ = 0;
  started_ = false;
  robust_.resolve(sensing_noise(), lambda_);  // the dead zone's widths (noise mode: from the sensing)
  dead_zone_samples_ = 0;
}

// Inlined into the update steps (a call per step costs more than the loop).
[[gnu::always_inline]] inline void Eafsmc::prepare_margin_step() noexcept {
  const Eigen::Index m = lambda_.size();
  // ‖G_b‖_F rounded up (the relative 1e-12 covers the rounding of the norm and of ξ_l · it).
  // A plain loop in index order: update_two computes the same sum for m = 2.
  double ss = 0.0;
  for (Eigen::Index c = m; c < m + m * m; ++c) ss += gain_[c] * gain_[c];
  margin_step_ = std::sqrt(ss) * (1.0 + 1e-12);
}

// What the passes over Θ get to settle a rule: the projection test as a hook (rarely called) and
// the margins and box (inlined into the passes).
inline detail::eafsmc::ProjectHook Eafsmc::project_hook() noexcept {
  return {[](void* self, Eigen::Index l) noexcept { static_cast<Eafsmc*>(self)->project_rule(l); }, this};
}

inline detail::eafsmc::RuleSettle Eafsmc::rule_settle() noexcept {
  return {st_.grid.data(), lambda_.size(), st_.grid.cols(), c_.projection ? margin_.data() : nullptr,
          margin_step_,    margin_eta_,    c_.theta_f_max,  project_hook()};
}

ControlStatus Eafsmc::update(double /*t*/, double dt, const Measurement& m, const ReferenceSample& r,
                             VecRef u) noexcept {
  if (fixed_two_) return update_two(dt, m, r, u);
  bool sparse_pending = false;  // sparse: the grid update of this step is still to be applied
  // 1. Adaptation (eq 31, corrected E3/E4) over the last period with the rates sampled at the
  //    previous step (forward Euler, dt = the control period): θ_k = θ_{k−1} + dt · θ̇(t_{k−1}), i.e.
  //    θ_fj += dt χ_fj s_j ξ(s), θ_bjk += dt χ_bjk s_j τ_k ξ(s), θ_hj += dt χ_hj s_j ξ_j(s_j).
  if (started_ && !adaptation_frozen()) {
    if (!adapt_rates(dt)) return ControlStatus::NonFinite;
    if (sparse_) {
      // Only the rules listed at t_{k−1} change; done below in one pass with the estimates.
      if (c_.projection) prepare_margin_step();
      sparse_pending = true;
    } else {
      if (c_.projection) prepare_margin_step();
      dense_adapt();
    }
  }

  // 2. Surface s = ė + λ e (eq 23) and the fuzzy bases at t_k: ξ(s) over the grid of all m
  //    surfaces (eq 27, 29) and ξ_j(s_j) per joint (eq 30).
  compute_surface(m, r, e_, de_);
  if (!evaluate_bases(sparse_pending)) return ControlStatus::InputOutOfRange;

  // 3. Estimates F̂_j = θ_fjᵀ ξ, b̂_jk = θ_bjkᵀ ξ, ĥ_j = θ_hjᵀ ξ_j (eq 27–30, one product Θᵀ ξ)
  //    and the control law τ = B̂⁻¹ (q̈_d − F̂ − λ ė − Ĥ) − K_r sat(s/Φ_r) (eq 26; eq 24–25's
  //    ideal τ* with F, B, H replaced by their estimates; K_r = 0 in the paper).
  return estimate_and_control(sparse_pending, r, u);
}

bool Eafsmc::adapt_rates(double dt) noexcept {
  const Eigen::Index n = lambda_.size();
  const double g = (c_.printed_sign ? -1.0 : 1.0) * dt;
  // Robust modifications (off in the paper): leakage toward θ_0 first, then the law with the
  // dead-zoned s_Δ (s itself without a dead zone).
  if (robust_.leaks()) leak(dt);
  bool in_zone = false;
  for (Eigen::Index j = 0; j < n; ++j) {
    in_zone |= robust_.inside(j, s_prev_[j]);
    const double sj = robust_.dead_zone(j, s_prev_[j]);
    gain_[j] = g * chi_grid_[j] * sj;
    for (Eigen::Index q = 0; q < n; ++q)
      gain_[n + j * n + q] = g * chi_grid_[n + j * n + q] * sj * (c_.tau_in_b_law ? tau_[q] : 1.0);
    st_.theta_h.col(j) += (g * c_.chi_h[j] * sj) * xis_.col(j);
  }
  dead_zone_samples_ += in_zone ? 1 : 0;
  if (c_.theta_h_max > 0.0) st_.theta_h = st_.theta_h.cwiseMax(-c_.theta_h_max).cwiseMin(c_.theta_h_max);
  return gain_.allFinite() && st_.theta_h.allFinite();
}

bool Eafsmc::evaluate_bases(bool sparse_pending) noexcept {
  const Eigen::Index n = lambda_.size();
  sg_ = c_.premise_gain.cwiseProduct(s_);  // the premise sees g ∘ s
  const std::span<const double> sspan(sg_.data(), static_cast<std::size_t>(n));
  // Sparse: ξ'(t_k) goes to sxi_next_ while sxi_ still holds ξ'(t_{k−1}) for the pending update.
  const double fired =
      sparse_ ? (c_.sparse_rule_threshold > 0.0
                     ? fuzzy::eval_sparse_pruned(grid_, sspan, c_.sparse_threshold, c_.sparse_rule_threshold, sxi_next_,
                                                 ws_grid_)
                     : fuzzy::eval_sparse(grid_, sspan, c_.sparse_threshold, sxi_next_, ws_grid_))
              : grid_.eval(sspan, std::span<double>(xi_.data(), static_cast<std::size_t>(xi_.size())), ws_grid_);
  // On an early return the pending sparse update is applied alone and ξ'(t_k) becomes the basis
  // of the next step's update, as without the merged pass.
  auto finish_sparse = [&] {
    if (sparse_pending) sparse_adapt(sxi_);
    std::swap(sxi_, sxi_next_);
  };
  if (!(fired > 0.0)) {
    if (sparse_) finish_sparse();
    return false;
  }
  if (share_single_) {
    // Same partition for ĥ_j as for the grid: ξ_j(s_j) is input j's normalised membership
    // vector, already computed by the grid evaluation.
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto mu = grid_.normalized_memberships(ws_grid_, static_cast<std::size_t>(j));
      for (std::size_t a = 0; a < mu.size(); ++a) xis_(static_cast<Eigen::Index>(a), j) = mu[a];
    }
  } else {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double sj = sg_[j];
      const double f1 =
          single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xis_.col(j).data(), static_cast<std::size_t>(xis_.rows())), ws_single_);
      if (!(f1 > 0.0)) {
        if (sparse_) finish_sparse();
        return false;
      }
    }
  }
  return true;
}

ControlStatus Eafsmc::estimate_and_control(bool sparse_pending, const ReferenceSample& r, VecRef u) noexcept {
  const Eigen::Index n = lambda_.size();
  if (sparse_) {
    sparse_adapt_and_estimate(sxi_, sparse_pending, sxi_next_);
    std::swap(sxi_, sxi_next_);
  } else {
    kernels_->gemv_t(st_.grid.data(), st_.grid.rows(), st_.grid.cols(), xi_.data(), est_.data(), est_chains_.data());
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    F_[j] = est_[j];
    double h = 0.0;  // in index order, as update_two
    for (Eigen::Index a = 0; a < xis_.rows(); ++a) h += st_.theta_h(a, j) * xis_(a, j);
    H_[j] = h;
    for (Eigen::Index q = 0; q < n; ++q) B_(j, q) = est_[n + j * n + q];
  }
  rhs_ = r.ddq - F_ - lambda_.cwiseProduct(de_) - H_;
  if (n == 2) {
    det_ = B_(0, 0) * B_(1, 1) - B_(0, 1) * B_(1, 0);
    const double scale = B_.cwiseAbs().maxCoeff();
    if (!(std::abs(det_) > 1e-12 * scale * scale)) return ControlStatus::EstimateSingular;
    const double inv_det = 1.0 / det_;
    tau_[0] = (B_(1, 1) * rhs_[0] - B_(0, 1) * rhs_[1]) * inv_det;
    tau_[1] = (-B_(1, 0) * rhs_[0] + B_(0, 0) * rhs_[1]) * inv_det;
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
  started_ = true;
  return ControlStatus::Ok;
}

// ---- the grid adaptation of update(): dense, or sparse over the listed rules ----------------------

void Eafsmc::dense_adapt() noexcept {
  // θ_l += ξ_l(t_{k−1}) · [χ s (τ)] for every rule l (ξ in xi_), the margins of the projection
  // test, the projection of the rules whose margin ran out, the box clamp.
  double* const mg = c_.projection ? margin_.data() : nullptr;
  if (!kernels_->rank1(st_.grid.data(), st_.grid.rows(), st_.grid.cols(), xi_.data(), gain_.data(), mg, margin_step_,
                       margin_eta_))
    for (Eigen::Index l = 0; l < margin_.size(); ++l)
      if (!(margin_[l] > 0.0)) project_rule(l);
  if (box_) clamp_box();
}

void Eafsmc::sparse_adapt(const fuzzy::SparseBasis& prev) noexcept {
  // The pending sparse grid update alone (an early return of update()).
  fuzzy::sparse_rank1(st_.grid, prev, gain_);
  const detail::eafsmc::RuleSettle settle = rule_settle();
  for (std::size_t t = 0; t < prev.count; ++t) (void)detail::eafsmc::settle_rule(settle, prev.index[t], prev.value[t]);
}

void Eafsmc::sparse_adapt_and_estimate(const fuzzy::SparseBasis& prev, bool adapt,
                                       const fuzzy::SparseBasis& next) noexcept {
  // One pass over the union of the two (increasing) rule lists: a rule listed at t_{k−1} is
  // adapted (θ_l += ξ'_l(t_{k−1}) g, margin, projection if needed) before a rule listed at t_k
  // adds ξ'_l(t_k) θ_l to the estimates, exactly the order of adapting everything first. Each
  // row is touched once although the two lists mostly coincide.
  const detail::eafsmc::RuleList p{prev.index.data(), prev.value.data(), adapt ? prev.count : 0};
  const detail::eafsmc::RuleList n{next.index.data(), next.value.data(), next.count};
  kernels_->sparse_pass(st_.grid.cols(), p, n, gain_.data(), est_.data(), rule_settle());
}

// ---- the law for two joints and the dense grid ------------------------------------------------

ControlStatus Eafsmc::update_two(double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  // The general update below for m = 2 joints and the dense grid, written out in scalars and
  // fixed-size kernels (p = 6 consequents per rule); same operations, same order of the steps.
  // The grid adaptation (step 1) is deferred into the estimate pass of step 3 (pass2: one pass
  // over Θ, bitwise the same result); on an early return after step 1 it is applied alone.
  const Eigen::Index k = xis_.rows();
  double* const xis = xis_.data();  // k × 2, column-major: ξ_1 then ξ_2
  double* const th = st_.theta_h.data();
  // 1. Adaptation (eq 31) over the last period (θ_h now, the grid below).
  bool adapt = false;
  if (started_ && !adaptation_frozen()) {
    if (!adapt_two(dt)) return ControlStatus::NonFinite;
    adapt = true;
  }
  // The grid update alone (dense_adapt) with the box clamp, or on an early return below.
  if (adapt && box_) {
    dense_adapt();
    adapt = false;
  }

  // 2. Surface (eq 23) and fuzzy bases at t_k (ξ(t_k) into xi_next_: xi_ still holds ξ(t_{k−1})).
  const double l1 = lambda_[0], l2 = lambda_[1];
  const double e1 = m.q[0] - r.q[0], e2 = m.q[1] - r.q[1];
  const double de1 = m.dq[0] - r.dq[0], de2 = m.dq[1] - r.dq[1];
  const double s1 = de1 + l1 * e1, s2 = de2 + l2 * e2;
  s_[0] = s1;
  s_[1] = s2;
  const double sv[2] = {c_.premise_gain[0] * s1, c_.premise_gain[1] * s2};  // the premise sees g ∘ s
  const double fired =
      grid_.eval(std::span<const double>(sv, 2),
                 std::span<double>(xi_next_.data(), static_cast<std::size_t>(xi_next_.size())), ws_grid_);
  auto out_of_range = [&] {
    if (adapt) dense_adapt();
    xi_.swap(xi_next_);
    return ControlStatus::InputOutOfRange;
  };
  if (!(fired > 0.0)) return out_of_range();
  // ξ_j(s_j): input j's normalised memberships of the grid when the partitions agree, else the
  // single-input systems' own.
  const double* nu1 = xis;
  const double* nu2 = xis + k;
  if (share_single_) {
    nu1 = grid_.normalized_memberships(ws_grid_, 0).data();
    nu2 = grid_.normalized_memberships(ws_grid_, 1).data();
  } else {
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double f1 = single_.eval(std::span<const double>(sv + j, 1),
                                     std::span<double>(xis + j * k, static_cast<std::size_t>(k)), ws_single_);
      if (!(f1 > 0.0)) return out_of_range();
    }
  }

  // 3. Estimates Ĥ (eq 30) and F̂, B̂ (eq 27–29: est = Θᵀ ξ(t_k), fused with the grid
  //    adaptation), one kernel call; then the law (eq 26).
  alignas(64) double est[8];  // the SIMD kernels store 8
  double Hv[2];
  const detail::eafsmc::Pass2 pass{nu1,
                                   nu2,
                                   xis,
                                   th,
                                   k,
                                   adapt,
                                   st_.grid.data(),
                                   st_.grid.rows(),
                                   xi_.data(),
                                   gain_.data(),
                                   c_.projection ? margin_.data() : nullptr,
                                   margin_step_,
                                   margin_eta_,
                                   xi_next_.data(),
                                   project_hook()};
  kernels_->pass2(pass, est, Hv);
  xi_.swap(xi_next_);
  return control_two(r, de1, de2, s1, s2, est, Hv, u);
}

bool Eafsmc::adapt_two(double dt) noexcept {
  const Eigen::Index k = xis_.rows();
  const double* const xis = xis_.data();
  double* const th = st_.theta_h.data();
  const double g = (c_.printed_sign ? -1.0 : 1.0) * dt;
  if (robust_.leaks()) leak(dt);
  dead_zone_samples_ += robust_.inside(0, s_prev_[0]) || robust_.inside(1, s_prev_[1]) ? 1 : 0;
  const double s1 = robust_.dead_zone(0, s_prev_[0]), s2 = robust_.dead_zone(1, s_prev_[1]);
  const double t1 = c_.tau_in_b_law ? tau_[0] : 1.0, t2 = c_.tau_in_b_law ? tau_[1] : 1.0;
  const double* const chi = chi_grid_.data();
  double* const gn = gain_.data();
  gn[0] = g * chi[0] * s1;
  gn[1] = g * chi[1] * s2;
  gn[2] = g * chi[2] * s1 * t1;
  gn[3] = g * chi[3] * s1 * t2;
  gn[4] = g * chi[4] * s2 * t1;
  gn[5] = g * chi[5] * s2 * t2;
  const double h1 = g * c_.chi_h[0] * s1, h2 = g * c_.chi_h[1] * s2;
  bool finite = kernels_->theta_h_step2(th, xis, k, h1, h2);
  for (int c = 0; c < 6; ++c) finite &= std::isfinite(gn[c]);
  if (!finite) return false;
  if (c_.projection) prepare_margin_step();
  return true;
}

ControlStatus Eafsmc::control_two(const ReferenceSample& r, double de1, double de2, double s1, double s2,
                                  const double* est, const double* Hv, VecRef u) noexcept {
  const double l1 = lambda_[0], l2 = lambda_[1];
  const double H1 = Hv[0], H2 = Hv[1];
  for (int c = 0; c < 6; ++c) est_[c] = est[c];
  F_[0] = est[0];
  F_[1] = est[1];
  H_[0] = H1;
  H_[1] = H2;
  const double b11 = est[2], b12 = est[3], b21 = est[4], b22 = est[5];
  B_(0, 0) = b11;
  B_(0, 1) = b12;
  B_(1, 0) = b21;
  B_(1, 1) = b22;
  const double r1 = r.ddq[0] - est[0] - l1 * de1 - H1, r2 = r.ddq[1] - est[1] - l2 * de2 - H2;
  rhs_[0] = r1;
  rhs_[1] = r2;
  det_ = b11 * b22 - b12 * b21;
  const double scale = std::max(std::max(std::abs(b11), std::abs(b12)), std::max(std::abs(b21), std::abs(b22)));
  if (!(std::abs(det_) > 1e-12 * scale * scale)) return ControlStatus::EstimateSingular;
  const double inv_det = 1.0 / det_;  // as the general path: one division
  double u1 = (b22 * r1 - b12 * r2) * inv_det;
  double u2 = (-b21 * r1 + b11 * r2) * inv_det;
  if (c_.robust_K[0] > 0.0) {
    const double x = s1 / c_.robust_phi[0];
    u1 -= c_.robust_K[0] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
  }
  if (c_.robust_K[1] > 0.0) {
    const double x = s2 / c_.robust_phi[1];
    u2 -= c_.robust_K[1] * (x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x));
  }
  tau_[0] = u1;
  tau_[1] = u2;
  bool finite = std::isfinite(u1) && std::isfinite(u2);
  for (int c = 0; c < 6; ++c) finite &= std::isfinite(est[c]);
  if (!finite) return ControlStatus::NonFinite;
  u[0] = u1;
  u[1] = u2;
  s_prev_[0] = s1;
  s_prev_[1] = s2;
  started_ = true;
  return ControlStatus::Ok;
}

void Eafsmc::internals(double* out) const noexcept {
  const Eigen::Index n = lambda_.size();
  Eigen::Index c = 0;
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = F_[j];
  for (Eigen::Index j = 0; j < n; ++j) out[c++] = H_[j];
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index q = 0; q < n; ++q) out[c++] = B_(j, q);
  out[c++] = det_;
  if (c_.log_lyapunov) lyapunov_all(out + c);
}

void Eafsmc::evaluate(const Eigen::VectorXd& s, Eigen::VectorXd& F, Eigen::MatrixXd& B, Eigen::VectorXd& H) const {
  const Eigen::Index n = lambda_.size();
  Eigen::VectorXd xi(xi_.size()), xs(xis_.rows());
  const Eigen::VectorXd sg = c_.premise_gain.cwiseProduct(s);
  (void)grid_.eval(std::span<const double>(sg.data(), static_cast<std::size_t>(n)),
                   std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws_grid_);
  const Eigen::VectorXd est = st_.grid.transpose() * xi;
  F = est.head(n);
  B.resize(n, n);
  H.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index q = 0; q < n; ++q) B(j, q) = est[n + j * n + q];
    const double sj = sg[j];
    (void)single_.eval(std::span<const double>(&sj, 1),
                       std::span<double>(xs.data(), static_cast<std::size_t>(xs.size())), ws_single_);
    H[j] = st_.theta_h.col(j).dot(xs);
  }
}

}  // namespace pamctl
