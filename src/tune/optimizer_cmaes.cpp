/// @file optimizer_cmaes.cpp
/// pamctl's own CMA-ES (backend `cmaes`): the standard (μ/μ_w, λ) CMA-ES of Hansen's tutorial
/// ("The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772, 2016: sampling, weighted
/// recombination, cumulative step-size adaptation, rank-one and rank-μ covariance updates with
/// the tutorial's default constants), written as ask/tell over the driver's batch evaluator so
/// that every generation is one batch: its λ points × the cases share the executor's threads
/// (or MPI ranks). pagmo 2.18's CMA-ES has no batch evaluation (no set_bfe), hence this file.
///
/// Defaults as `pagmo:cmaes` has them: σ₀ = 0.3 of the unit cube, C₀ = I, λ = max(5, 4 + ⌊3 ln n⌋)
/// (the tuning's `population` when given, at least 2), μ = ⌊λ/2⌋, a first generation of the
/// base's gains and λ − 1 uniform points whose best is the first mean, memory across generations
/// (one run of the strategy), step and objective tolerances 1e-9, Kuri's death penalty for the
/// constraints (tune_internal.hpp: penalised()).
///
/// Bounds [0, 1]ⁿ: a sample outside the cube is drawn again (up to 10 draws); if still outside it
/// is clamped to the cube. The update uses the points as evaluated (y = (x − m)/σ), so the mean is
/// a convex combination of points in the cube and stays in it. σ is capped so that the longest
/// axis of the search distribution is at most the cube's width (1).
///
/// Stops (besides the driver's budget): the longest axis σ √λ_max(C) below 1e-9 (step tolerance);
/// the generation's best feasible and the spread of its values and of the best values of the
/// last 10 + ⌈30 n/λ⌉ generations below 1e-9 (objective tolerance; an infeasible plateau does not
/// stop it); the condition number of C above 1e14. Deterministic: one std::mt19937_64 seeded
/// with the tuning's seed draws every random number, in a fixed order.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <random>
#include <stdexcept>

#include "tune_internal.hpp"

namespace pamctl::tune::detail {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kSigma0 = 0.3, kXtol = 1e-9, kFtol = 1e-9, kMaxCondition = 1e14;
constexpr int kDraws = 10;

// The strategy's constants for n and λ (the tutorial's table 1, positive weights only).
struct Constants {
  std::size_t n = 0, lambda = 0, mu = 0;
  VectorXd w;
  double mueff = 0, cs = 0, ds = 0, cc = 0, c1 = 0, cmu = 0, chi_n = 0;

  Constants(std::size_t dim, std::size_t lam) : n(dim), lambda(lam), mu(lam / 2) {
    const double N = static_cast<double>(n);
    w.resize(static_cast<Eigen::Index>(mu));
    for (std::size_t i = 0; i < mu; ++i)
      w(static_cast<Eigen::Index>(i)) =
          std::log((static_cast<double>(lambda) + 1.0) / 2.0) - std::log(static_cast<double>(i) + 1.0);
    w /= w.sum();
    mueff = 1.0 / w.squaredNorm();
    cs = (mueff + 2.0) / (N + mueff + 5.0);
    ds = 1.0 + 2.0 * std::max(0.0, std::sqrt((mueff - 1.0) / (N + 1.0)) - 1.0) + cs;
    cc = (4.0 + mueff / N) / (N + 4.0 + 2.0 * mueff / N);
    c1 = 2.0 / ((N + 1.3) * (N + 1.3) + mueff);
    cmu = std::min(1.0 - c1, 2.0 * (mueff - 2.0 + 1.0 / mueff) / ((N + 2.0) * (N + 2.0) + mueff));
    chi_n = std::sqrt(N) * (1.0 - 1.0 / (4.0 * N) + 1.0 / (21.0 * N * N));
  }
};

std::vector<double> to_std(const VectorXd& v) { return {v.data(), v.data() + v.size()}; }

bool inside(const VectorXd& x) { return (x.array() >= 0.0).all() && (x.array() <= 1.0).all(); }

// One run of the strategy: ask() a generation, evaluate it as one batch, tell() its values.
class Cmaes {
 public:
  Cmaes(const Problem& p, std::size_t lambda)
      : p_(p),
        k_(p.dim, lambda),
        rng_(p.seed),
        m_(VectorXd::Zero(n())),
        ps_(VectorXd::Zero(n())),
        pc_(VectorXd::Zero(n())),
        C_(MatrixXd::Identity(n(), n())),
        B_(MatrixXd::Identity(n(), n())),
        D_(VectorXd::Ones(n())) {}

  std::string run() {
    first_generation();
    const std::size_t history = 10 + (30 * k_.n + k_.lambda - 1) / k_.lambda;
    for (;;) {
      const std::vector<VectorXd> x = ask();
      std::vector<std::vector<double>> points;
      for (const auto& xi : x) points.push_back(to_std(xi));
      const std::vector<double> f = values(p_.batch(points));
      tell(x, f);
      const auto [lo, hi] = std::minmax_element(f.begin(), f.end());
      best_.push_back(*lo);
      if (best_.size() > history) best_.pop_front();
      if (sigma_ * D_.maxCoeff() < kXtol) return "converged (cmaes: step below 1e-9)";
      const auto [blo, bhi] = std::minmax_element(best_.begin(), best_.end());
      if (*lo < kInfeasible && *hi - *lo < kFtol && best_.size() == history && *bhi - *blo < kFtol)
        return "converged (cmaes: objective flat within 1e-9)";
      if (D_.maxCoeff() > std::sqrt(kMaxCondition) * D_.minCoeff())
        return "converged (cmaes: covariance condition above 1e14)";
    }
  }

 private:
  [[nodiscard]] Eigen::Index n() const { return static_cast<Eigen::Index>(k_.n); }

  static std::vector<double> values(const std::vector<PointValue>& v) {
    std::vector<double> f;
    for (const auto& pv : v) f.push_back(penalised(pv));
    return f;
  }

  // The base's gains and λ − 1 uniform points; the best is the first mean.
  void first_generation() {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::vector<double>> first{p_.x0};
    while (first.size() < k_.lambda) {
      std::vector<double> x(k_.n);
      for (double& xi : x) xi = u(rng_);
      first.push_back(std::move(x));
    }
    const std::vector<double> f = values(p_.batch(first));
    const auto best = static_cast<std::size_t>(std::min_element(f.begin(), f.end()) - f.begin());
    for (Eigen::Index j = 0; j < n(); ++j) m_(j) = first[best][static_cast<std::size_t>(j)];
  }

  // λ points m + σ B D z in the cube (drawn again when outside, clamped after kDraws draws).
  std::vector<VectorXd> ask() {
    std::vector<VectorXd> x;
    VectorXd z(n());
    for (std::size_t i = 0; i < k_.lambda; ++i) {
      VectorXd xi;
      for (int draw = 0; draw < kDraws; ++draw) {
        for (Eigen::Index j = 0; j < n(); ++j) z(j) = normal_(rng_);
        xi = m_ + sigma_ * (B_ * D_.cwiseProduct(z));
        if (inside(xi)) break;
      }
      x.push_back(xi.cwiseMax(0.0).cwiseMin(1.0));
    }
    return x;
  }

  // The tutorial's update from the generation's values (ties: the earlier point first).
  void tell(const std::vector<VectorXd>& x, const std::vector<double>& f) {
    std::vector<std::size_t> order(x.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f[a] < f[b]; });
    std::vector<VectorXd> y;
    VectorXd yw = VectorXd::Zero(n());
    for (std::size_t i = 0; i < k_.mu; ++i) {
      y.push_back((x[order[i]] - m_) / sigma_);
      yw += k_.w(static_cast<Eigen::Index>(i)) * y.back();
    }
    m_ += sigma_ * yw;
    const MatrixXd inv_sqrt_c = B_ * D_.cwiseInverse().asDiagonal() * B_.transpose();
    ps_ = (1.0 - k_.cs) * ps_ + std::sqrt(k_.cs * (2.0 - k_.cs) * k_.mueff) * (inv_sqrt_c * yw);
    ++generation_;
    const double N = static_cast<double>(k_.n);
    const double ps_norm = ps_.norm();
    const bool hs = ps_norm / std::sqrt(1.0 - std::pow(1.0 - k_.cs, 2.0 * static_cast<double>(generation_))) <
                    (1.4 + 2.0 / (N + 1.0)) * k_.chi_n;
    pc_ = (1.0 - k_.cc) * pc_ + (hs ? std::sqrt(k_.cc * (2.0 - k_.cc) * k_.mueff) : 0.0) * yw;
    MatrixXd rank_mu = MatrixXd::Zero(n(), n());
    for (std::size_t i = 0; i < k_.mu; ++i) rank_mu += k_.w(static_cast<Eigen::Index>(i)) * y[i] * y[i].transpose();
    const double delta = hs ? 0.0 : k_.cc * (2.0 - k_.cc);
    C_ = (1.0 - k_.c1 - k_.cmu + k_.c1 * delta) * C_ + k_.c1 * (pc_ * pc_.transpose()) + k_.cmu * rank_mu;
    sigma_ *= std::exp(k_.cs / k_.ds * (ps_norm / k_.chi_n - 1.0));
    decompose();
    sigma_ = std::min(sigma_, 1.0 / D_.maxCoeff());
  }

  // C = B D² Bᵀ (C symmetrised first; eigenvalues kept positive).
  void decompose() {
    C_ = 0.5 * (C_ + C_.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(C_);
    if (es.info() != Eigen::Success)
      throw std::runtime_error("cmaes: the covariance matrix has no eigen-decomposition");
    const VectorXd ev = es.eigenvalues().cwiseMax(1e-300);
    B_ = es.eigenvectors();
    D_ = ev.cwiseSqrt();
  }

  const Problem& p_;
  Constants k_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  VectorXd m_, ps_, pc_;
  MatrixXd C_, B_;
  VectorXd D_;
  double sigma_ = kSigma0;
  std::size_t generation_ = 0;
  std::deque<double> best_;  ///< the best value of each of the last generations
};

}  // namespace

std::size_t cmaes_population(const Problem& p) {
  if (p.population > 0) return p.population;
  return std::max<std::size_t>(5, 4 + static_cast<std::size_t>(3.0 * std::log(static_cast<double>(p.dim))));
}

std::string run_cmaes(const std::string& name, const Problem& p) {
  if (name != "cmaes") throw std::invalid_argument("cmaes: unknown algorithm " + name);
  if (p.dim == 0) throw std::invalid_argument("cmaes: nothing to tune");
  const std::size_t lambda = cmaes_population(p);
  if (lambda < 2) throw std::invalid_argument("cmaes: a population of at least 2");
  return Cmaes(p, lambda).run();
}

}  // namespace pamctl::tune::detail
