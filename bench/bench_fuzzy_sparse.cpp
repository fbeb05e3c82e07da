// Dense vs sparse fuzzy basis (fuzzy/sparse.hpp) for the paper's eq 46 partition on m = 2, 3, 6
// inputs (49, 343, 117 649 rules), all in one run so the numbers are side by side:
//   Eval/*    : the basis alone (GridBasis::eval, eval_sparse τ = 1e-6, eval_sparse_pruned
//               τ = τ_r = 1e-6) and the membership stage alone (m·k MF evaluations)
//   Step/*    : what the controller does per step with Θ (R × p, p = m + m²): basis, est = Θᵀξ,
//               Θ += ξ gᵀ (dense: Eigen, as in eafsmc.cpp; sparse: sparse_gemv_t + sparse_rank1)
//   Gemv/*, Rank1/* : the Θ helpers alone on fixed τ = 1e-6 bases, next to the two loop orders
//               written out here (always row by row; always four columns at a time), to justify
//               the library's size switch between them.
// Counter "rules" = listed rules per step (mean), "R" = grid size.
// Run: build/bench/pamctl_bench --benchmark_filter=FuzzySparse
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "pamctl/fuzzy/sparse.hpp"

using namespace pamctl::fuzzy;

namespace {

constexpr double kTau = 1e-6;
constexpr double kRuleTau = 1e-6;

const GridBasis& grid(std::size_t m) {
  static const GridBasis g2(std::vector<InputPartition>(2, paper_eq46_partition()));
  static const GridBasis g3(std::vector<InputPartition>(3, paper_eq46_partition()));
  static const GridBasis g4(std::vector<InputPartition>(4, paper_eq46_partition()));
  static const GridBasis g6(std::vector<InputPartition>(6, paper_eq46_partition()));
  return m == 2 ? g2 : (m == 3 ? g3 : (m == 4 ? g4 : g6));
}

/// Points drifting through [−1.5, 1.5) per input as in bench_fuzzy.cpp (a new point every
/// iteration, inputs distinct), so nothing can be hoisted.
void next_point(std::vector<double>& x, std::size_t& n) {
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = -1.5 + 3e-3 * static_cast<double>((n + 337 * i) % 1000) + 1e-7 * static_cast<double>(i);
  ++n;
}

enum class Mode { Dense, Sparse, Pruned };

double eval_mode(Mode mode, const GridBasis& g, const std::vector<double>& x, std::vector<double>& xi, SparseBasis& sb,
                 GridWorkspace& ws) {
  switch (mode) {
    case Mode::Dense:
      return g.eval(x, xi, ws);
    case Mode::Sparse:
      return eval_sparse(g, x, kTau, sb, ws);
    case Mode::Pruned:
      return eval_sparse_pruned(g, x, kTau, kRuleTau, sb, ws);
  }
  return 0.0;
}

void run_eval(benchmark::State& state, Mode mode) {
  const GridBasis& g = grid(static_cast<std::size_t>(state.range(0)));
  GridWorkspace ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  std::vector<double> xi(g.rule_count()), x(g.inputs());
  std::size_t n = 0;
  double listed = 0.0;
  for (auto _ : state) {
    next_point(x, n);
    benchmark::DoNotOptimize(x.data());
    const double total = eval_mode(mode, g, x, xi, sb, ws);
    benchmark::DoNotOptimize(total);
    benchmark::DoNotOptimize(xi.data());
    benchmark::DoNotOptimize(sb.value.data());
    benchmark::ClobberMemory();
    listed += mode == Mode::Dense ? static_cast<double>(g.rule_count()) : static_cast<double>(sb.count);
  }
  state.counters["rules"] = listed / static_cast<double>(state.iterations());
  state.counters["R"] = static_cast<double>(g.rule_count());
}

void BM_FuzzySparse_Eval_Dense(benchmark::State& s) { run_eval(s, Mode::Dense); }
void BM_FuzzySparse_Eval_Sparse(benchmark::State& s) { run_eval(s, Mode::Sparse); }
void BM_FuzzySparse_Eval_Pruned(benchmark::State& s) { run_eval(s, Mode::Pruned); }

/// The m·k membership evaluations alone (the first stage of every variant).
void BM_FuzzySparse_Eval_MembershipsOnly(benchmark::State& state) {
  const GridBasis& g = grid(static_cast<std::size_t>(state.range(0)));
  std::vector<double> mu(7 * g.inputs()), x(g.inputs());
  std::size_t n = 0;
  for (auto _ : state) {
    next_point(x, n);
    benchmark::DoNotOptimize(x.data());
    for (std::size_t i = 0; i < g.inputs(); ++i) g.partition(i).eval(x[i], std::span<double>(mu.data() + 7 * i, 7));
    benchmark::DoNotOptimize(mu.data());
    benchmark::ClobberMemory();
  }
}

Eigen::MatrixXd make_theta(const GridBasis& g) {
  const auto m = static_cast<Eigen::Index>(g.inputs());
  Eigen::MatrixXd theta(static_cast<Eigen::Index>(g.rule_count()), m + m * m);
  for (Eigen::Index c = 0; c < theta.cols(); ++c)
    for (Eigen::Index r = 0; r < theta.rows(); ++r) theta(r, c) = 1e-3 * static_cast<double>((r * 7 + c * 13) % 101);
  return theta;
}

/// One controller step: basis, est = Θᵀξ, Θ += ξ gᵀ (with a tiny gain so Θ stays bounded).
void run_step(benchmark::State& state, Mode mode) {
  const GridBasis& g = grid(static_cast<std::size_t>(state.range(0)));
  GridWorkspace ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  std::vector<double> xi_std(g.rule_count()), x(g.inputs());
  Eigen::MatrixXd theta = make_theta(g);
  const Eigen::Index p = theta.cols();
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(theta.rows()), est(p), gain = Eigen::VectorXd::Constant(p, 1e-9);
  std::size_t n = 0;
  double listed = 0.0;
  for (auto _ : state) {
    next_point(x, n);
    benchmark::DoNotOptimize(x.data());
    if (mode == Mode::Dense) {
      const double total = g.eval(x, std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws);
      benchmark::DoNotOptimize(total);
      est.noalias() = theta.transpose() * xi;
      theta.noalias() += xi * gain.transpose();
      listed += static_cast<double>(g.rule_count());
    } else {
      const double total = eval_mode(mode, g, x, xi_std, sb, ws);
      benchmark::DoNotOptimize(total);
      sparse_gemv_t(theta, sb, est);
      sparse_rank1(theta, sb, gain);
      listed += static_cast<double>(sb.count);
    }
    benchmark::DoNotOptimize(est.data());
    benchmark::DoNotOptimize(theta.data());
    benchmark::ClobberMemory();
  }
  state.counters["rules"] = listed / static_cast<double>(state.iterations());
  state.counters["R"] = static_cast<double>(g.rule_count());
}

void BM_FuzzySparse_Step_Dense(benchmark::State& s) { run_step(s, Mode::Dense); }
void BM_FuzzySparse_Step_Sparse(benchmark::State& s) { run_step(s, Mode::Sparse); }
void BM_FuzzySparse_Step_Pruned(benchmark::State& s) { run_step(s, Mode::Pruned); }

// ---- loop orders of the Θ helpers ------------------------------------------------------------

/// Row by row: for each listed rule, its p entries (stride R apart).
void gemv_t_rows(const Eigen::MatrixXd& theta, const SparseBasis& xi, Eigen::VectorXd& out) {
  out.setZero();
  const auto R = static_cast<std::size_t>(theta.rows());
  const auto p = static_cast<std::size_t>(theta.cols());
  const double* th = theta.data();
  for (std::size_t t = 0; t < xi.count; ++t) {
    const double* row = th + xi.index[t];
    const double v = xi.value[t];
    for (std::size_t j = 0; j < p; ++j) out[static_cast<Eigen::Index>(j)] += v * row[j * R];
  }
}
/// Column by column, four columns at a time (the library's order for a cache-resident Θ).
void gemv_t_cols4(const Eigen::MatrixXd& theta, const SparseBasis& xi, Eigen::VectorXd& out) {
  const auto R = static_cast<std::size_t>(theta.rows());
  const auto p = static_cast<std::size_t>(theta.cols());
  std::size_t j = 0;
  for (; j + 4 <= p; j += 4) {
    const double* c = theta.data() + j * R;
    double a[4] = {0.0, 0.0, 0.0, 0.0};
    for (std::size_t t = 0; t < xi.count; ++t) {
      const std::size_t l = xi.index[t];
      const double v = xi.value[t];
      for (std::size_t b = 0; b < 4; ++b) a[b] += v * c[b * R + l];
    }
    for (std::size_t b = 0; b < 4; ++b) out[static_cast<Eigen::Index>(j + b)] = a[b];
  }
  for (; j < p; ++j) {
    const double* c = theta.data() + j * R;
    double a = 0.0;
    for (std::size_t t = 0; t < xi.count; ++t) a += xi.value[t] * c[xi.index[t]];
    out[static_cast<Eigen::Index>(j)] = a;
  }
}
void rank1_cols4(Eigen::MatrixXd& theta, const SparseBasis& xi, const Eigen::VectorXd& g) {
  const auto R = static_cast<std::size_t>(theta.rows());
  const auto p = static_cast<std::size_t>(theta.cols());
  std::size_t j = 0;
  for (; j + 4 <= p; j += 4) {
    double* c = theta.data() + j * R;
    for (std::size_t t = 0; t < xi.count; ++t) {
      const std::size_t l = xi.index[t];
      const double v = xi.value[t];
      for (std::size_t b = 0; b < 4; ++b) c[b * R + l] += v * g[static_cast<Eigen::Index>(j + b)];
    }
  }
  for (; j < p; ++j) {
    double* c = theta.data() + j * R;
    for (std::size_t t = 0; t < xi.count; ++t) c[xi.index[t]] += xi.value[t] * g[static_cast<Eigen::Index>(j)];
  }
}
void rank1_rows(Eigen::MatrixXd& theta, const SparseBasis& xi, const Eigen::VectorXd& g) {
  const auto R = static_cast<std::size_t>(theta.rows());
  const auto p = static_cast<std::size_t>(theta.cols());
  double* th = theta.data();
  for (std::size_t t = 0; t < xi.count; ++t) {
    double* row = th + xi.index[t];
    const double v = xi.value[t];
    for (std::size_t j = 0; j < p; ++j) row[j * R] += v * g[static_cast<Eigen::Index>(j)];
  }
}

enum class Order { Library, Rows, Cols4 };

/// Θ helpers alone on the sparse bases of 64 consecutive points (precomputed), τ = 1e-6.
void run_theta(benchmark::State& state, bool rank1, Order order) {
  const GridBasis& g = grid(static_cast<std::size_t>(state.range(0)));
  GridWorkspace ws = g.make_workspace();
  std::vector<SparseBasis> bases;
  std::vector<double> x(g.inputs());
  std::size_t n = 0;
  double listed = 0.0;
  std::size_t cap = 1;  // 5 kept MFs per input at most at τ = 1e-6 (sparse.hpp), so never truncated
  for (std::size_t i = 0; i < g.inputs(); ++i) cap *= 5;
  for (int k = 0; k < 64; ++k) {
    bases.push_back(make_sparse_basis(g, cap));
    next_point(x, n);
    (void)eval_sparse(g, x, kTau, bases.back(), ws);
    listed += static_cast<double>(bases.back().count);
  }
  Eigen::MatrixXd theta = make_theta(g);
  const Eigen::Index p = theta.cols();
  Eigen::VectorXd out(p), gain = Eigen::VectorXd::Constant(p, 1e-9);
  std::size_t k = 0;
  for (auto _ : state) {
    const SparseBasis& sb = bases[k++ & 63u];
    if (rank1) {
      if (order == Order::Library)
        sparse_rank1(theta, sb, gain);
      else if (order == Order::Rows)
        rank1_rows(theta, sb, gain);
      else
        rank1_cols4(theta, sb, gain);
      benchmark::DoNotOptimize(theta.data());
    } else {
      if (order == Order::Library)
        sparse_gemv_t(theta, sb, out);
      else if (order == Order::Rows)
        gemv_t_rows(theta, sb, out);
      else
        gemv_t_cols4(theta, sb, out);
      benchmark::DoNotOptimize(out.data());
    }
    benchmark::ClobberMemory();
  }
  state.counters["rules"] = listed / 64.0;
  state.counters["R"] = static_cast<double>(g.rule_count());
}

void BM_FuzzySparse_Gemv_Library(benchmark::State& s) { run_theta(s, false, Order::Library); }
void BM_FuzzySparse_Gemv_Rows(benchmark::State& s) { run_theta(s, false, Order::Rows); }
void BM_FuzzySparse_Gemv_Cols4(benchmark::State& s) { run_theta(s, false, Order::Cols4); }
void BM_FuzzySparse_Rank1_Library(benchmark::State& s) { run_theta(s, true, Order::Library); }
void BM_FuzzySparse_Rank1_Rows(benchmark::State& s) { run_theta(s, true, Order::Rows); }
void BM_FuzzySparse_Rank1_Cols4(benchmark::State& s) { run_theta(s, true, Order::Cols4); }

}  // namespace

BENCHMARK(BM_FuzzySparse_Eval_Dense)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Eval_Sparse)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Eval_Pruned)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Eval_MembershipsOnly)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Step_Dense)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Step_Sparse)->Arg(2)->Arg(3)->Arg(6);
BENCHMARK(BM_FuzzySparse_Step_Pruned)->Arg(2)->Arg(3)->Arg(6);
// m = 4 too: the first size past the loop-order switch (Θ 2401 × 20 = 384 KiB).
BENCHMARK(BM_FuzzySparse_Gemv_Library)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_FuzzySparse_Gemv_Rows)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_FuzzySparse_Gemv_Cols4)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_FuzzySparse_Rank1_Library)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_FuzzySparse_Rank1_Rows)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
BENCHMARK(BM_FuzzySparse_Rank1_Cols4)->Arg(2)->Arg(3)->Arg(4)->Arg(6);
