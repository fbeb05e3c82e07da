#include "pamctl/fuzzy/sparse.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace pamctl::fuzzy {

namespace {

constexpr double kNoFiring = 1e-300;  // as GridBasis::eval

/// Depth-first enumeration of the product set with a rule-level cut (eval_sparse_pruned).
struct PruneContext {
  const SparseBasis* sb;
  std::size_t m;
  double tau;
  std::uint32_t* index;
  double* value;
  std::size_t count;
  double pruned;  ///< Σ of ξ'-mass in pruned subtrees
  double kept;    ///< Σ of listed values
};

void prune_dfs(PruneContext& c, std::size_t i, std::uint32_t base, double prod) noexcept {
  const SparseBasis& sb = *c.sb;
  const std::uint32_t* const mf = sb.kept_mf.data() + sb.offset[i];
  const double* const nu = sb.kept_value.data() + sb.offset[i];
  const std::uint32_t n = sb.kept_count[i];
  const std::uint32_t stride = sb.stride[i];
  if (i + 1 == c.m) {
    for (std::uint32_t t = 0; t < n; ++t) {
      const double v = prod * nu[t];
      if (v < c.tau) {
        c.pruned += v;
        continue;
      }
      c.index[c.count] = base + mf[t] * stride;
      c.value[c.count] = v;
      ++c.count;
      c.kept += v;
    }
    return;
  }
  const double rest = sb.suffix_max[i + 1];
  for (std::uint32_t t = 0; t < n; ++t) {
    const double v = prod * nu[t];
    // Every rule below has ξ' ≤ v·rest; the subtree's ξ'-mass is v·Π_{j>i} Σ_a ν'_j(a) = v.
    if (v * rest < c.tau) {
      c.pruned += v;
      continue;
    }
    prune_dfs(c, i + 1, base + mf[t] * stride, v);
  }
}

}  // namespace

SparseBasis make_sparse_basis(const GridBasis& g, std::size_t capacity) {
  const std::size_t m = g.inputs();
  const std::size_t R = g.rule_count();
  if (capacity == 0 || capacity > R) capacity = R;
  SparseBasis sb;
  sb.index.assign(capacity, 0);
  sb.value.assign(capacity, 0.0);
  sb.dropped_input.assign(m, 0.0);
  sb.kept_count.assign(m, 0);
  sb.offset.assign(m, 0);
  sb.stride.assign(m, 1);
  sb.suffix_max.assign(m + 1, 1.0);
  std::size_t total = 0;
  for (std::size_t i = 0; i < m; ++i) {
    sb.offset[i] = static_cast<std::uint32_t>(total);
    total += g.partition(i).size();
  }
  // The ordering documented in basis.hpp: stride_{m−1} = 1, stride_i = stride_{i+1}·k_{i+1}.
  std::size_t s = 1;
  for (std::size_t i = m; i-- > 0;) {
    sb.stride[i] = static_cast<std::uint32_t>(s);
    s *= g.partition(i).size();
  }
  sb.kept_mf.assign(total, 0);
  sb.kept_value.assign(total, 0.0);
  return sb;
}

namespace {

/// Step 1 of eval_sparse: all memberships and their sums S_i (parked in out.dropped_input), exactly
/// as GridBasis::eval (same order of operations). Returns the total firing Π S_i; when no rule
/// fires, normalises what there is, sets out.count = 0 and returns 0.
double memberships(const GridBasis& g, std::span<const double> x, SparseBasis& out, GridWorkspace& ws) noexcept {
  const std::size_t m = g.inputs();
  double total = 1.0;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t k = g.partition(i).size();
    double* const mi = ws.mu.data() + out.offset[i];
    g.partition(i).eval_fast(x[i], std::span<double>(mi, k));
    const double s = membership_sum(mi, k);
    out.dropped_input[i] = s;  // S_i, parked here until step 4 replaces it by δ_i
    total *= s;
  }
  out.dropped = 0.0;
  out.dropped_rules = 0.0;
  if (!(total >= kNoFiring)) {
    for (std::size_t i = 0; i < m; ++i) {
      const double s = out.dropped_input[i];
      double* const mi = ws.mu.data() + out.offset[i];
      if (s > 0.0) {
        const Normaliser norm(s);
        for (std::size_t a = 0; a < g.partition(i).size(); ++a) mi[a] = norm(mi[a]);
      }
      out.dropped_input[i] = 0.0;
      out.kept_count[i] = 0;
    }
    out.count = 0;
    return 0.0;
  }
  return total;
}

/// Step 2: per input, K_i = {μ > 0, μ ≥ τ S_i} ∪ {argmax} in increasing MF order (all S_i > 0
/// here). Returns Π |K_i|.
std::size_t keep_sets(const GridBasis& g, double threshold, SparseBasis& out, const GridWorkspace& ws) noexcept {
  const std::size_t m = g.inputs();
  std::size_t product = 1;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t k = g.partition(i).size();
    const double* const mi = ws.mu.data() + out.offset[i];
    std::uint32_t* const kept = out.kept_mf.data() + out.offset[i];
    const double cut = threshold * out.dropped_input[i];
    std::size_t amax = 0;
    for (std::size_t a = 1; a < k; ++a)
      if (mi[a] > mi[amax]) amax = a;
    std::uint32_t n = 0;
    for (std::size_t a = 0; a < k; ++a)
      if ((mi[a] > 0.0 && mi[a] >= cut) || a == amax) kept[n++] = static_cast<std::uint32_t>(a);
    out.kept_count[i] = n;
    product *= n;
  }
  return product;
}

/// Step 3, the capacity cap: drops the smallest kept MF (over inputs with ≥ 2 kept) until
/// Π |K_i| fits.
void cap_to_capacity(std::size_t m, std::size_t product, SparseBasis& out, const GridWorkspace& ws) noexcept {
  while (product > out.capacity()) {
    std::size_t bi = m, bt = 0;
    double best = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      if (out.kept_count[i] < 2) continue;
      const double* const mi = ws.mu.data() + out.offset[i];
      const std::uint32_t* const kept = out.kept_mf.data() + out.offset[i];
      const double s = out.dropped_input[i];
      for (std::size_t t = 0; t < out.kept_count[i]; ++t) {
        const double nu = mi[kept[t]] / s;
        if (bi == m || nu < best) {
          bi = i;
          bt = t;
          best = nu;
        }
      }
    }
    assert(bi < m);  // capacity ≥ 1, so some input still has ≥ 2 kept
    std::uint32_t* const kept = out.kept_mf.data() + out.offset[bi];
    const std::uint32_t n = out.kept_count[bi];
    std::copy(kept + bt + 1, kept + n, kept + bt);
    product = product / n * (n - 1);
    out.kept_count[bi] = n - 1;
  }
}

/// Step 4: renormalises the kept MFs (ν' = μ / Σ_kept μ, summed in MF order so that with nothing
/// but zeros dropped the divisor is bitwise S_i), the dropped mass δ_i, dense ν_i into ws.mu.
void renormalise(const GridBasis& g, SparseBasis& out, GridWorkspace& ws) noexcept {
  const std::size_t m = g.inputs();
  double keep_all = 1.0;  // Π (1 − δ_i), accumulated as D ← D + δ (1 − D) to avoid cancellation
  double D = 0.0;
  for (std::size_t i = m; i-- > 0;) {
    const std::size_t k = g.partition(i).size();
    double* const mi = ws.mu.data() + out.offset[i];
    const std::uint32_t* const kept = out.kept_mf.data() + out.offset[i];
    double* const nu = out.kept_value.data() + out.offset[i];
    const std::uint32_t n = out.kept_count[i];
    const double s = out.dropped_input[i];
    double sk = 0.0, sd = 0.0, vmax = 0.0;
    for (std::size_t a = 0, t = 0; a < k; ++a) {
      if (t < n && kept[t] == a) {
        sk += mi[a];
        ++t;
      } else {
        sd += mi[a];
      }
    }
    const Normaliser norm(s);
    for (std::uint32_t t = 0; t < n; ++t) {
      nu[t] = mi[kept[t]] / sk;  // a quotient: a single kept MF gets exactly 1
      vmax = std::max(vmax, nu[t]);
    }
    for (std::size_t a = 0; a < k; ++a) mi[a] = norm(mi[a]);
    const double delta = sd / s;
    out.dropped_input[i] = delta;
    D += delta * (1.0 - D);
    keep_all *= vmax;
    out.suffix_max[i] = keep_all;
  }
  out.suffix_max[m] = 1.0;
  out.dropped = D;
}

/// Steps 1–4 of eval_sparse: memberships, K_i, cap, ν'_i, δ_i, D, suffix maxima. Returns the
/// total firing, 0 (with out.count = 0) when no rule fires.
double select_inputs(const GridBasis& g, std::span<const double> x, double threshold, SparseBasis& out,
                     GridWorkspace& ws) noexcept {
  assert(x.size() == g.inputs() && out.inputs() == g.inputs() && out.kept_mf.size() == ws.mu.size());
  if (!(threshold > 0.0)) threshold = 0.0;
  const double total = memberships(g, x, out, ws);
  if (total == 0.0) return 0.0;
  cap_to_capacity(g.inputs(), keep_sets(g, threshold, out, ws), out, ws);
  renormalise(g, out, ws);
  return total;
}

}  // namespace

double eval_sparse(const GridBasis& g, std::span<const double> x, double threshold, SparseBasis& out,
                   GridWorkspace& ws) noexcept {
  const double total = select_inputs(g, x, threshold, out, ws);
  if (total == 0.0) return 0.0;
  const std::size_t m = g.inputs();

  // 5. Cartesian product, input 0 most significant: start from K_0 and append one input at a
  //    time, expanding in place from the back (entry p moves to p·n_i + t ≥ p, read before any
  //    write can reach it), which keeps the indices increasing.
  std::uint32_t* const idx = out.index.data();
  double* const val = out.value.data();
  {
    const std::uint32_t* const kept = out.kept_mf.data() + out.offset[0];
    const double* const nu = out.kept_value.data() + out.offset[0];
    const std::uint32_t stride = out.stride[0];
    for (std::uint32_t t = 0; t < out.kept_count[0]; ++t) {
      idx[t] = kept[t] * stride;
      val[t] = nu[t];
    }
  }
  std::size_t cnt = out.kept_count[0];
  for (std::size_t i = 1; i < m; ++i) {
    const std::uint32_t* const kept = out.kept_mf.data() + out.offset[i];
    const double* const nu = out.kept_value.data() + out.offset[i];
    const std::uint32_t stride = out.stride[i];
    const std::size_t n = out.kept_count[i];
    for (std::size_t p = cnt; p-- > 0;) {
      const std::uint32_t b = idx[p];
      const double v = val[p];
      for (std::size_t t = n; t-- > 0;) {
        idx[p * n + t] = b + kept[t] * stride;
        val[p * n + t] = v * nu[t];
      }
    }
    cnt *= n;
  }
  out.count = cnt;
  return total;
}

double eval_sparse_pruned(const GridBasis& g, std::span<const double> x, double threshold, double rule_threshold,
                          SparseBasis& out, GridWorkspace& ws) noexcept {
  if (!(rule_threshold > 0.0)) return eval_sparse(g, x, threshold, out, ws);
  // The per-input stage is shared with eval_sparse; the rules are then enumerated depth-first
  // straight from the K_i, never expanding a pruned subtree.
  const double total = select_inputs(g, x, threshold, out, ws);
  if (total == 0.0) return 0.0;
  PruneContext c{&out, g.inputs(), rule_threshold, out.index.data(), out.value.data(), 0, 0.0, 0.0};
  prune_dfs(c, 0, 0, 1.0);
  if (c.count == 0) {
    // Every rule fell below the rule threshold: keep the largest one, the per-input argmaxes.
    std::uint32_t l = 0;
    for (std::size_t i = 0; i < out.inputs(); ++i) {
      const auto mf = out.kept_mfs(i);
      const auto nu = out.kept_values(i);
      l += mf[static_cast<std::size_t>(std::max_element(nu.begin(), nu.end()) - nu.begin())] * out.stride[i];
    }
    out.index[0] = l;
    out.value[0] = 1.0;
    out.count = 1;
    out.dropped_rules = 1.0 - out.suffix_max[0];
  } else {
    const double inv = 1.0 / c.kept;
    for (std::size_t t = 0; t < c.count; ++t) out.value[t] *= inv;
    out.count = c.count;
    out.dropped_rules = c.pruned;
  }
  out.dropped += out.dropped_rules * (1.0 - out.dropped);
  return total;
}

// Loop order (Θ column-major R × p, a rule's row strided by R; measured in bench_fuzzy_sparse.cpp):
// while Θ is cache-resident (m ≤ 3 for the paper's partition) four columns at a time over the
// listed rules is as fast or faster; beyond that (m = 4: Θ of 7^4 × 20 doubles = 384 KiB, and up)
// rule by rule over all p columns is as fast or faster, 1.3–2× at m = 6 for both helpers: a rule's
// p entries are p independent accesses to distinct cache lines, which the rules adjacent in the
// last input reuse at once.
namespace {
constexpr std::size_t kRowOrderBytes = std::size_t{64} * 1024;
}  // namespace

void sparse_gemv_t(const Eigen::MatrixXd& Theta, const SparseBasis& xi, Eigen::VectorXd& out) noexcept {
  assert(out.size() == Theta.cols());
  const std::size_t R = static_cast<std::size_t>(Theta.rows());
  const std::size_t p = static_cast<std::size_t>(Theta.cols());
  const std::size_t n = xi.count;
  const std::uint32_t* const idx = xi.index.data();
  const double* const val = xi.value.data();
  const double* const th = Theta.data();
  double* const o = out.data();
  if (R * p * sizeof(double) > kRowOrderBytes) {
    for (std::size_t j = 0; j < p; ++j) o[j] = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
      const double* const row = th + idx[t];
      const double v = val[t];
      for (std::size_t j = 0; j < p; ++j) o[j] += v * row[j * R];
    }
    return;
  }
  std::size_t j = 0;
  // Four columns at a time: four independent accumulation chains share each (index, value) load.
  for (; j + 4 <= p; j += 4) {
    const double* const c0 = th + j * R;
    const double* const c1 = c0 + R;
    const double* const c2 = c1 + R;
    const double* const c3 = c2 + R;
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
      const std::size_t l = idx[t];
      const double v = val[t];
      a0 += v * c0[l];
      a1 += v * c1[l];
      a2 += v * c2[l];
      a3 += v * c3[l];
    }
    o[j] = a0;
    o[j + 1] = a1;
    o[j + 2] = a2;
    o[j + 3] = a3;
  }
  for (; j < p; ++j) {
    const double* const c = th + j * R;
    double a = 0.0;
    for (std::size_t t = 0; t < n; ++t) a += val[t] * c[idx[t]];
    o[j] = a;
  }
}

void sparse_rank1(Eigen::MatrixXd& Theta, const SparseBasis& xi, const Eigen::VectorXd& g) noexcept {
  assert(g.size() == Theta.cols());
  const std::size_t R = static_cast<std::size_t>(Theta.rows());
  const std::size_t p = static_cast<std::size_t>(Theta.cols());
  const std::size_t n = xi.count;
  const std::uint32_t* const idx = xi.index.data();
  const double* const val = xi.value.data();
  const double* const gg = g.data();
  double* const th = Theta.data();
  // The listed indices are distinct, so every update is independent of the others.
  if (R * p * sizeof(double) > kRowOrderBytes) {
    for (std::size_t t = 0; t < n; ++t) {
      double* const row = th + idx[t];
      const double v = val[t];
      for (std::size_t j = 0; j < p; ++j) row[j * R] += v * gg[j];
    }
    return;
  }
  std::size_t j = 0;
  for (; j + 4 <= p; j += 4) {
    double* const c0 = th + j * R;
    double* const c1 = c0 + R;
    double* const c2 = c1 + R;
    double* const c3 = c2 + R;
    const double g0 = gg[j], g1 = gg[j + 1], g2 = gg[j + 2], g3 = gg[j + 3];
    for (std::size_t t = 0; t < n; ++t) {
      const std::size_t l = idx[t];
      const double v = val[t];
      c0[l] += v * g0;
      c1[l] += v * g1;
      c2[l] += v * g2;
      c3[l] += v * g3;
    }
  }
  for (; j < p; ++j) {
    double* const c = th + j * R;
    const double gj = gg[j];
    for (std::size_t t = 0; t < n; ++t) c[idx[t]] += val[t] * gj;
  }
}

void sparse_gemv_t(const RowMatrixXd& Theta, const SparseBasis& xi, Eigen::VectorXd& out) noexcept {
  assert(out.size() == Theta.cols());
  const std::size_t p = static_cast<std::size_t>(Theta.cols());
  const std::size_t n = xi.count;
  const std::uint32_t* const idx = xi.index.data();
  const double* const val = xi.value.data();
  const double* const th = Theta.data();
  double* __restrict const o = out.data();
  for (std::size_t j = 0; j < p; ++j) o[j] = 0.0;
  for (std::size_t t = 0; t < n; ++t) {
    const double* __restrict const row = th + static_cast<std::size_t>(idx[t]) * p;
    const double v = val[t];
    for (std::size_t j = 0; j < p; ++j) o[j] += v * row[j];
  }
}

void sparse_rank1(RowMatrixXd& Theta, const SparseBasis& xi, const Eigen::VectorXd& g) noexcept {
  assert(g.size() == Theta.cols());
  const std::size_t p = static_cast<std::size_t>(Theta.cols());
  const std::size_t n = xi.count;
  const std::uint32_t* const idx = xi.index.data();
  const double* const val = xi.value.data();
  const double* __restrict const gg = g.data();
  double* const th = Theta.data();
  for (std::size_t t = 0; t < n; ++t) {
    double* __restrict const row = th + static_cast<std::size_t>(idx[t]) * p;
    const double v = val[t];
    for (std::size_t j = 0; j < p; ++j) row[j] += v * gg[j];
  }
}

}  // namespace pamctl::fuzzy
