#pragma once
/// @file sparse.hpp
/// Sparse evaluation of the normalised grid basis ξ(x) of GridBasis: only the rules whose
/// membership functions (MFs) matter are listed, as (rule index, value) pairs, so that Θᵀξ and
/// the rank-1 update Θ += ξ gᵀ only touch a few rows of Θ instead of all R = Π_i k_i rules.
///
/// What is kept (eval_sparse). Let ν_i(a) = μ_i(a)/S_i, S_i = Σ_a μ_i(a), be input i's
/// normalised memberships; the dense basis is ξ_l = Π_i ν_i(a_i) (GridBasis). For a threshold τ:
///   K_i = { a : μ_i(a) > 0 and μ_i(a) ≥ τ·S_i }  ∪  { argmax_a μ_i(a) }  (never empty),
///   δ_i = Σ_{a∉K_i} ν_i(a)                        (dropped normalised mass of input i),
///   ν'_i(a) = μ_i(a) / Σ_{b∈K_i} μ_i(b), a ∈ K_i  (kept MFs renormalised: Σ_a ν'_i(a) = 1),
/// and the listed rules are the cartesian product K = K_0 × … × K_{m−1} with values
///   ξ'_l = Π_i ν'_i(a_i),   Σ_{l∈K} ξ'_l = Π_i Σ_a ν'_i(a) = 1   (exactly, like the dense ξ).
/// Rule indices use GridBasis's ordering (l = Σ_i a_i·stride_i, last input fastest) and come out
/// strictly increasing. τ = 0 keeps every MF with μ > 0, so every rule with a nonzero dense ξ_l is
/// listed and the values are the dense ones (same operations in the same order: bitwise equal in
/// practice, guaranteed to ~1 ulp). Every rule with dense ξ_l ≥ τ is listed: ξ_l ≥ τ forces
/// ν_i(a_i) ≥ ξ_l ≥ τ for every i (all ν ≤ 1), i.e. a_i ∈ K_i.
///
/// Truncation error. Let D = Σ_{l∉K} ξ_l be the dense mass of the unlisted rules (`dropped`).
///   (1) ‖ξ' − ξ‖₁ = 2D                   (exactly, in exact arithmetic)
///   (2) D = 1 − Π_i (1 − δ_i) ≤ Σ_i δ_i   so ‖ξ' − ξ‖₁ ≤ 2 Σ_i δ_i ≤ 2 τ Σ_i (k_i − 1).
/// Proof. ξ(K) = Σ_{l∈K} Π_i ν_i(a_i) = Π_i Σ_{a∈K_i} ν_i(a) = Π_i (1 − δ_i), so D = 1 − Π(1 − δ_i);
///   and ξ'_l = Π_i ν_i(a_i)/(1 − δ_i) = ξ_l / (1 − D) on K, 0 elsewhere. Hence
///   ‖ξ' − ξ‖₁ = Σ_{l∈K} ξ_l (1/(1 − D) − 1) + Σ_{l∉K} ξ_l = (1 − D)·D/(1 − D) + D = 2D.
///   Weierstrass' product inequality Π(1 − δ_i) ≥ 1 − Σ δ_i for δ_i ∈ [0, 1] (induction: if
///   1 − Σ_{i<n} δ_i < 0 the claim is trivial, otherwise Π_{i≤n} ≥ (1 − Σ_{i<n} δ_i)(1 − δ_n)
///   = 1 − Σ_{i≤n} δ_i + δ_n Σ_{i<n} δ_i) gives D ≤ Σ δ_i. Each dropped MF has ν < τ and the
///   argmax is never dropped, so δ_i < (k_i − 1) τ (without a capacity cap, below).
/// Consequence for an estimate θᵀξ (θ a column of Θ): θᵀξ' − θᵀξ = D·(mean_{ξ'}θ − mean_{ξ|K^c}θ),
///   so |θᵀξ' − θᵀξ| ≤ D·(max_l θ_l − min_l θ_l) ≤ 2D·‖θ‖_∞. A sparse rank-1 update Θ += ξ' gᵀ
///   differs from the dense one by (ξ' − ξ) gᵀ, i.e. by ≤ 2D·|g_j| in ℓ1 over the rows of column j
///   per step (the unlisted rows are not updated at all). ξ' is still a convex weight vector
///   (≥ 0, Σ = 1), so convex-set arguments on the consequents (EAFSMC's projection: B̂ = Σ ξ'_l B_l
///   ∈ P) carry over unchanged.
/// The same identity ‖ξ' − ξ‖₁ = 2D holds for any listed subset renormalised by its dense mass,
/// in particular for eval_sparse_pruned below, with its own D.
///
/// The paper's partition (eq 46: NB/PB sigmoid shoulders at ∓1.25 width 0.1, Gaussians width 0.3
/// at −1, −0.5, 0, 0.5, 1), every input uniform on [−1.5, 1.5] (pinned by the test
/// FuzzySparse.PaperPartitionKeptCounts; rules for m inputs: mean = (mean per input)^m for
/// independent inputs, worst case = (max per input)^m):
///   τ      kept MFs per input: mean, range, share 2/3/4/5/6     rules m = 2: mean, max   m = 6: mean, max
///   1e-3   2.83   2…4   22% 73%  5%   –    –                     8.0    16                510    4096
///   1e-6   3.85   3…5    –  26% 64% 11%   –                     14.8   25               3266   15625
///   1e-9   4.58   3…6    –   9% 33% 48% 10%                     21.0   36               9273   46656
/// (of R = 49 and 117 649). Further out a single MF, the shoulder, remains (|x| ≳ 1.8 / 2.1 / 2.4).
/// Measured dropped mass D (mean over the same inputs): m = 2 3.5e-4 / 2.3e-7 / 1.9e-10, m = 6
/// 1.0e-3 / 6.7e-7 / 5.7e-10. The Gaussians overlap strongly (centres 0.5 apart, width 0.3:
/// ν ≈ 1e-5 two centres away), so a per-input threshold leaves thousands of rules for m = 6.
/// eval_sparse_pruned also cuts rules whose product ξ' is below a rule threshold τ_r: for m = 6
/// (τ = 1e-6) it lists 380 rules on average (max ≈ 630) at τ_r = 1e-6 with D ≈ 8.5e-5 (max 1.6e-4),
/// and 124 (max ≈ 180) at τ_r = 1e-4 with D ≈ 4.5e-3; for m = 2, 12 rules at τ_r = 1e-6
/// (D ≈ 7.5e-7). Its D has no a-priori bound better than (number of cut rules)·τ_r, but it is
/// computed exactly and reported, and (1) holds.
///
/// Cost of the memberships: every MF is evaluated (k exps per input, the dense eval's first stage).
/// A Gaussian cannot be skipped without changing S_i (which defines δ_i, the returned total firing
/// and the dense normalised memberships left in the workspace). Measured (bench_fuzzy_sparse.cpp)
/// they are ≈ 0.12 µs of a ≈ 0.2 µs evaluation for m = 2 and ≈ 0.5 µs of ≈ 4.6 µs for m = 6, so a
/// skip test could at best save part of that while giving up the exact S_i.
///
/// Capacity. make_sparse_basis(g, capacity) preallocates `capacity` entries (default all rules).
/// When Π_i |K_i| would exceed it, the kept MF with the smallest ν (over all inputs with |K_i| ≥ 2)
/// is dropped until the product fits; its mass is added to δ_i, so (1)–(2) and `dropped` stay
/// exact, only the a-priori bound δ_i < (k_i − 1)τ no longer holds.
///
/// Layout note for the Θ helpers: Θ is column-major R × p, so a rule's row is strided by R (a
/// listed rule costs p cache lines, shared with the rules adjacent in the last input). The helpers
/// pick the loop order by Θ's size (measured, bench_fuzzy_sparse.cpp): while Θ is cache-resident
/// (≤ 64 KiB, m ≤ 3 here) column by column, four columns at a time over the listed rules; beyond
/// that rule by rule over the p strided columns, 1.3–2× faster at m = 6. Rounding differs from
/// Eigen's dense products by summation order only (≈ 1e-16 relative per term). A layout with a
/// rule's p consequents contiguous (Θᵀ stored column-major, p × R) would cut the cache lines
/// touched by 1.5–3× and make them sequential; that is the controller's choice, these helpers
/// take Θ as the controller stores it.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pamctl/fuzzy/basis.hpp"

namespace pamctl::fuzzy {

/// Sparse ξ of one GridBasis plus the scratch to compute it; make it with make_sparse_basis()
/// (allocates once) and reuse it: eval_sparse never allocates. Do not resize the vectors.
struct SparseBasis {
  // ---- result of the last evaluation ------------------------------------------------------------
  std::vector<std::uint32_t> index;       ///< listed rules in [0, count): strictly increasing rule indices
  std::vector<double> value;              ///< their ξ', Σ_{t<count} value[t] = 1 (to rounding)
  std::size_t count = 0;                  ///< number of listed rules (0 when no rule fires)
  double dropped = 0.0;                   ///< D, the dense mass of the unlisted rules: ‖ξ' − ξ‖₁ = 2D
  std::vector<double> dropped_input;      ///< δ_i per input (m); eval_sparse: D = 1 − Π(1 − δ_i)
  double dropped_rules = 0.0;             ///< eval_sparse_pruned: mass of ξ' removed by the rule threshold
  std::vector<std::uint32_t> kept_count;  ///< |K_i| per input (m)

  // ---- layout and scratch (filled by make_sparse_basis) -----------------------------------------
  std::vector<std::uint32_t> kept_mf;  ///< K_i (increasing MF indices) at [offset[i], offset[i] + kept_count[i])
  std::vector<double> kept_value;      ///< ν'_i(a) for a in K_i, same positions
  std::vector<std::uint32_t> offset;   ///< start of input i in kept_mf / kept_value (m)
  std::vector<std::uint32_t> stride;   ///< GridBasis rule stride of input i (m)
  std::vector<double> suffix_max;      ///< Π_{j≥i} max_a ν'_j(a) (m + 1), for eval_sparse_pruned

  [[nodiscard]] std::size_t capacity() const noexcept { return index.size(); }
  [[nodiscard]] std::size_t inputs() const noexcept { return offset.size(); }
  /// After an evaluation that fired: input i's kept MF indices K_i and their ν'_i.
  [[nodiscard]] std::span<const std::uint32_t> kept_mfs(std::size_t i) const noexcept {
    return {kept_mf.data() + offset[i], kept_count[i]};
  }
  [[nodiscard]] std::span<const double> kept_values(std::size_t i) const noexcept {
    return {kept_value.data() + offset[i], kept_count[i]};
  }
};

/// Allocates a SparseBasis for g with room for `capacity` listed rules; 0 (default) or anything
/// ≥ g.rule_count() means all rules (never truncated by the cap).
[[nodiscard]] SparseBasis make_sparse_basis(const GridBasis& g, std::size_t capacity = 0);

/// Sparse ξ'(x) into out (see the file comment for what is kept), threshold τ on the normalised
/// memberships (τ ≤ 0 or NaN: 0, keep every MF with μ > 0; τ ≥ 1 keeps only each input's argmax).
/// Returns the total firing Σ_l Π_i μ_i(a_i) = Π_i S_i over all rules, exactly as GridBasis::eval;
/// when that is below 1e-300 or NaN (no rule fires) out.count = 0, out.dropped = 0 and 0 is
/// returned. ws (from g.make_workspace(); only ws.mu is used) is left as by GridBasis::eval, so
/// g.normalized_memberships(ws, i) gives the dense ν_i afterwards. out must come from
/// make_sparse_basis(g, …) and x.size() == g.inputs(). No allocation.
double eval_sparse(const GridBasis& g, std::span<const double> x, double threshold, SparseBasis& out,
                   GridWorkspace& ws) noexcept;

/// eval_sparse followed by a rule-level cut: of the product set K, only the rules with
/// ξ'_l ≥ rule_threshold are listed (found depth-first with the bound Π_{j>i} max ν'_j, so pruned
/// subtrees are never enumerated), renormalised to Σ = 1; the rule of the per-input argmaxes is
/// always listed. out.dropped_rules is the ξ'-mass cut away, out.dropped the total dense mass D =
/// 1 − (1 − D_inputs)(1 − dropped_rules), and ‖ξ'' − ξ‖₁ = 2D still holds exactly. Every rule with
/// dense ξ_l ≥ max(threshold, rule_threshold) is listed (ξ'_l ≥ ξ_l on K; up to rounding right at
/// the cut). The bound is attained (by the argmax path below the node), so every node visited has
/// a listed descendant: the work is O(m·k) per listed rule, independent of |K|. rule_threshold ≤ 0 is
/// eval_sparse. Same return value, workspace and allocation guarantees as eval_sparse.
double eval_sparse_pruned(const GridBasis& g, std::span<const double> x, double threshold, double rule_threshold,
                          SparseBasis& out, GridWorkspace& ws) noexcept;

/// Row-major Θ (R × p, a rule's p consequents contiguous), the layout EAFSMC keeps its state in.
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// out = Θᵀ ξ over the listed rows only: out_j = Σ_t value[t]·Θ(index[t], j). out.size() must be
/// Θ.cols() (not resized; no allocation). With count = 0, out = 0.
void sparse_gemv_t(const Eigen::MatrixXd& Theta, const SparseBasis& xi, Eigen::VectorXd& out) noexcept;

/// Θ(index[t], :) += value[t]·gᵀ for the listed rows only (Θ + ξ gᵀ restricted to them; the other
/// rows have ξ' = 0 and are untouched). g.size() must be Θ.cols(). No allocation.
void sparse_rank1(Eigen::MatrixXd& Theta, const SparseBasis& xi, const Eigen::VectorXd& g) noexcept;

/// The same two helpers for a row-major Θ: a listed rule is one contiguous row of p doubles, so
/// both are a sequential pass over count·p doubles (no loop-order switch needed). Rounding as
/// the column-major versions' row-by-row order (summation over the listed rules in list order).
void sparse_gemv_t(const RowMatrixXd& Theta, const SparseBasis& xi, Eigen::VectorXd& out) noexcept;
void sparse_rank1(RowMatrixXd& Theta, const SparseBasis& xi, const Eigen::VectorXd& g) noexcept;

}  // namespace pamctl::fuzzy
