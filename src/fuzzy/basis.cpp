#include "pamctl/fuzzy/basis.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "pair_kernel.hpp"

namespace pamctl::fuzzy {

namespace {

constexpr std::size_t kMaxRules = std::size_t{1} << 24;
constexpr double kNoFiring = 1e-300;

/// dst[p·k + a] = src[p] · mu[a] for p < n, a < k (one more input appended to the grid, which
/// keeps the last input fastest). The buffers never overlap.
inline void expand(const double* __restrict src, std::size_t n, const double* __restrict mu, std::size_t k,
                   double* __restrict dst) noexcept {
  for (std::size_t p = 0; p < n; ++p) {
    const double v = src[p];
    double* __restrict out = dst + p * k;
    for (std::size_t a = 0; a < k; ++a) out[a] = v * mu[a];
  }
}

}  // namespace

GridBasis::GridBasis(std::vector<InputPartition> inputs) : inputs_(std::move(inputs)) {
  if (inputs_.empty()) throw std::invalid_argument("fuzzy grid basis: needs at least one input");
  const std::size_t m = inputs_.size();
  stride_.assign(m, 1);
  offset_.assign(m, 0);
  rules_ = 1;
  for (std::size_t i = m; i-- > 0;) {
    const std::size_t k = inputs_[i].size();
    if (k == 0)
      throw std::invalid_argument("fuzzy grid basis: input " + std::to_string(i) + " has no membership functions");
    stride_[i] = rules_;
    if (rules_ > kMaxRules / k)
      throw std::invalid_argument("fuzzy grid basis: more than 2^24 rules (" + std::to_string(m) + " inputs)");
    rules_ *= k;
  }
  mu_total_ = 0;
  for (std::size_t i = 0; i < m; ++i) {
    offset_[i] = mu_total_;
    mu_total_ += inputs_[i].size();
  }
  if (m == 2 && detail::PairKernel::usable(inputs_[0], inputs_[1]))
    pair_idx_ = detail::PairKernel::tables(inputs_[0].size(), inputs_[1].size());
}

GridWorkspace GridBasis::make_workspace() const {
  GridWorkspace ws;
  ws.mu.assign(mu_total_, 0.0);
  ws.scratch.assign(rules_, 0.0);
  return ws;
}

std::size_t GridBasis::mf_index(std::size_t rule, std::size_t input) const noexcept {
  assert(input < inputs_.size() && rule < rules_);
  return (rule / stride_[input]) % inputs_[input].size();
}

// ξ_l = Π_i μ_i(a_i) / Σ_l' Π_i μ_i(a'_i). On a full grid the denominator factorises,
//   Σ_l Π_i μ_i(a_i) = Π_i S_i,  S_i = Σ_a μ_i(a),
// so ξ_l = Π_i (μ_i(a_i) / S_i): each input's memberships are normalised once (m·k operations) and
// the grid is then built by appending one input at a time (k_0·k_1 + k_0·k_1·k_2 + … products, i.e.
// ≈ k^m, with no separate normalisation pass over the k^m rules). The result equals the textbook
// "products, then divide by their sum" to rounding (a few ulp) and keeps every intermediate in
// [0, 1], so it neither underflows early nor needs a division by a tiny total.
double GridBasis::eval(std::span<const double> x, std::span<double> xi, GridWorkspace& ws) const noexcept {
  const std::size_t m = inputs_.size();
  assert(x.size() == m && xi.size() == rules_);
  assert(ws.mu.size() == mu_total_ && ws.scratch.size() == rules_);
  double* const mu = ws.mu.data();
  if (!pair_idx_.empty() && std::isfinite(x[0]) && std::isfinite(x[1]))
    return detail::PairKernel::eval(inputs_[0], inputs_[1], x[0], x[1], mu, xi.data(), pair_idx_.data(), kNoFiring);

  // Per-input memberships, normalised by their sum S_i (Normaliser); the total firing is Π_i S_i.
  double total = 1.0;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t k = inputs_[i].size();
    double* const mi = mu + offset_[i];
    const double s = inputs_[i].eval_normalized(x[i], std::span<double>(mi, k));
    total *= s;
  }
  // No rule fires (also catches a NaN input: the comparison is then false).
  if (!(total >= kNoFiring)) {
    std::fill(xi.begin(), xi.end(), 0.0);
    return 0.0;
  }

  if (m == 1) {
    std::copy_n(mu, rules_, xi.data());
    return total;
  }
  // Ping-pong between scratch and xi so that the last expansion writes into xi.
  double* const bufs[2] = {xi.data(), ws.scratch.data()};
  const double* src = mu;  // normalised memberships of input 0
  std::size_t n = inputs_[0].size();
  for (std::size_t i = 1; i < m; ++i) {
    const std::size_t k = inputs_[i].size();
    double* const dst = bufs[(m - 1 - i) & 1u];
    expand(src, n, mu + offset_[i], k, dst);
    src = dst;
    n *= k;
  }
  return total;
}

}  // namespace pamctl::fuzzy
