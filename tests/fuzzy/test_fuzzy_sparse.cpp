// Sparse evaluation of the grid basis (fuzzy/sparse.hpp) against the dense GridBasis::eval: exact
// reproduction at threshold 0, the documented truncation identity ‖ξ' − ξ‖₁ = 2D and bounds, the
// rule ordering, the Θ helpers, allocation freedom, a 7^6 grid and the documented kept counts.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "pamctl/fuzzy/sparse.hpp"

using namespace pamctl::fuzzy;

namespace {

MembershipFunction tri(const char* name, double a, double b, double c) {
  return {name, MfShape::Triangular, {a, b, c}};
}
MembershipFunction gauss(const char* name, double c, double w) { return {name, MfShape::Gaussian, {c, w, 0.0}}; }

/// Triangles with exact zeros outside their support (so threshold 0 must omit rules).
InputPartition tri_partition() {
  return InputPartition({tri("N", -3.0, -3.0, 0.0), tri("Z", -2.0, 0.0, 2.0), tri("P", 0.0, 3.0, 3.0)});
}

/// A mix of shapes on k = (2, 3, 4): l = 12 a0 + 4 a1 + a2.
std::vector<InputPartition> mixed_234() {
  return {InputPartition({gauss("a0", -1.0, 0.7), gauss("a1", 0.8, 1.1)}),
          InputPartition({gauss("b0", -1.0, 0.5), tri("b1", -0.5, 0.2, 0.9), gauss("b2", 1.0, 0.9)}),
          InputPartition({{"c0", MfShape::SigmoidLeft, {-0.5, 0.4, 0.0}},
                          gauss("c1", 0.0, 0.6),
                          gauss("c2", 0.4, 0.3),
                          {"c3", MfShape::SigmoidRight, {0.7, 0.5, 0.0}}})};
}

std::vector<GridBasis> test_bases() {
  const InputPartition p7 = paper_eq46_partition();
  const InputPartition p5 = paper_eq46_partition5();
  return {GridBasis({p7}),     GridBasis({p5}),         GridBasis({tri_partition()}),         GridBasis({p7, p7}),
          GridBasis({p5, p7}), GridBasis({p7, p7, p7}), GridBasis({p5, tri_partition(), p7}), GridBasis(mixed_234())};
}

std::string describe(const GridBasis& g) {
  std::ostringstream os;
  os << g.inputs() << " inputs (";
  for (std::size_t i = 0; i < g.inputs(); ++i) os << (i ? "x" : "") << g.partition(i).size();
  os << ")";
  return os.str();
}

/// The sparse ξ' as a dense vector.
std::vector<double> scatter(const SparseBasis& sb, std::size_t rules) {
  std::vector<double> d(rules, 0.0);
  for (std::size_t t = 0; t < sb.count; ++t) d[sb.index[t]] = sb.value[t];
  return d;
}

Eigen::VectorXd as_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

/// The structural invariants of any listed set: in range, strictly increasing, values in [0, 1].
void expect_well_formed(const SparseBasis& sb, const GridBasis& g, const std::string& what) {
  ASSERT_LE(sb.count, sb.capacity()) << what;
  for (std::size_t t = 0; t < sb.count; ++t) {
    ASSERT_LT(sb.index[t], g.rule_count()) << what;
    if (t > 0) {
      ASSERT_LT(sb.index[t - 1], sb.index[t]) << what << ": indices must be strictly increasing";
    }
    ASSERT_GE(sb.value[t], 0.0) << what;
    ASSERT_LE(sb.value[t], 1.0) << what;
  }
}

void random_point(std::mt19937_64& rng, std::vector<double>& x, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  for (auto& v : x) v = u(rng);
}

}  // namespace

TEST(FuzzySparse, ThresholdZeroReproducesDense) {
  std::mt19937_64 rng(4711);
  for (const auto& g : test_bases()) {
    auto ws = g.make_workspace();
    auto ws_dense = g.make_workspace();
    SparseBasis sb = make_sparse_basis(g);
    ASSERT_EQ(sb.capacity(), g.rule_count());
    std::vector<double> xi(g.rule_count()), x(g.inputs());
    for (int n = 0; n < 400; ++n) {
      random_point(rng, x, -3.0, 3.0);
      const double total = g.eval(x, xi, ws_dense);
      ASSERT_GT(total, 0.0);
      const double ts = eval_sparse(g, x, 0.0, sb, ws);
      EXPECT_EQ(ts, total) << describe(g);
      EXPECT_EQ(sb.dropped, 0.0);
      expect_well_formed(sb, g, describe(g));
      const auto d = scatter(sb, g.rule_count());
      std::size_t nonzero = 0;
      for (std::size_t l = 0; l < g.rule_count(); ++l) {
        ASSERT_NEAR(d[l], xi[l], 1e-15) << describe(g) << " rule " << l;
        if (xi[l] != 0.0) ++nonzero;
      }
      // Every dense nonzero is listed; the extra listed rules (MFs > 0 whose product underflowed)
      // carry the same value 0 as the dense entry, which the loop above checked.
      for (std::size_t l = 0; l < g.rule_count(); ++l) {
        if (xi[l] == 0.0) continue;
        ASSERT_TRUE(std::binary_search(sb.index.begin(), sb.index.begin() + static_cast<std::ptrdiff_t>(sb.count),
                                       static_cast<std::uint32_t>(l)))
            << describe(g) << " dense nonzero rule " << l << " not listed";
      }
      ASSERT_GE(sb.count, nonzero);
    }
  }
}

TEST(FuzzySparse, TriangularZerosAreNotListedAtThresholdZero) {
  // Input 0 at x = 1: N = 0 (x ≥ 0), Z = 0.5, P = 1/3; input 1 at x = −2.5: N = 5/6 (left
  // shoulder), Z = 0, P = 0. Only rules (Z, N) = 3 and (P, N) = 6 fire.
  const GridBasis g({tri_partition(), tri_partition()});
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  const double x[] = {1.0, -2.5};
  const double total = eval_sparse(g, x, 0.0, sb, ws);
  EXPECT_DOUBLE_EQ(total, (0.5 + 1.0 / 3.0) * (5.0 / 6.0));
  ASSERT_EQ(sb.count, 2u);
  EXPECT_EQ(sb.index[0], 3u);
  EXPECT_EQ(sb.index[1], 6u);
  EXPECT_DOUBLE_EQ(sb.value[0], 0.6);  // 0.5 / (0.5 + 1/3)
  EXPECT_DOUBLE_EQ(sb.value[1], 0.4);
  EXPECT_EQ(sb.kept_count[0], 2u);
  EXPECT_EQ(sb.kept_count[1], 1u);
  EXPECT_EQ(sb.dropped, 0.0);  // exact zeros carry no mass
}

TEST(FuzzySparse, TruncationIdentityAndBounds) {
  std::mt19937_64 rng(1234);
  for (const double tau : {1e-3, 1e-6, 1e-9}) {
    for (const auto& g : test_bases()) {
      auto ws = g.make_workspace();
      SparseBasis sb = make_sparse_basis(g);
      std::vector<double> xi(g.rule_count()), x(g.inputs());
      double a_priori = 0.0;  // 2 τ Σ (k_i − 1)
      for (std::size_t i = 0; i < g.inputs(); ++i)
        a_priori += 2.0 * tau * static_cast<double>(g.partition(i).size() - 1);
      const std::string what = describe(g) + " tau " + std::to_string(tau);
      double worst_ratio = 0.0;
      for (int n = 0; n < 300; ++n) {
        random_point(rng, x, -2.0, 2.0);
        ASSERT_GT(g.eval(x, xi, ws), 0.0);
        ASSERT_GT(eval_sparse(g, x, tau, sb, ws), 0.0);
        expect_well_formed(sb, g, what);
        const auto d = scatter(sb, g.rule_count());
        double l1 = 0.0, sum = 0.0, unlisted = 0.0;
        for (std::size_t l = 0; l < g.rule_count(); ++l) {
          l1 += std::abs(d[l] - xi[l]);
          sum += d[l];
        }
        for (std::size_t l = 0, t = 0; l < g.rule_count(); ++l) {
          if (t < sb.count && sb.index[t] == l) {
            ++t;
          } else {
            unlisted += xi[l];
            ASSERT_LT(xi[l], tau) << what << ": dense rule " << l << " >= tau must be listed";
          }
        }
        double sum_delta = 0.0, keep = 1.0;
        for (std::size_t i = 0; i < g.inputs(); ++i) {
          ASSERT_GE(sb.dropped_input[i], 0.0);
          ASSERT_LT(sb.dropped_input[i], tau * static_cast<double>(g.partition(i).size() - 1) + 1e-16) << what;
          sum_delta += sb.dropped_input[i];
          keep *= 1.0 - sb.dropped_input[i];
          double s = 0.0;
          for (double v : sb.kept_values(i)) s += v;
          ASSERT_NEAR(s, 1.0, 1e-15) << what << " input " << i;
        }
        ASSERT_NEAR(sum, 1.0, 1e-14) << what;
        // D is the dense mass of the unlisted rules, D = 1 − Π(1 − δ_i), and ‖ξ' − ξ‖₁ = 2D.
        ASSERT_NEAR(sb.dropped, unlisted, 1e-15) << what;
        ASSERT_NEAR(sb.dropped, 1.0 - keep, 1e-15) << what;
        ASSERT_NEAR(l1, 2.0 * sb.dropped, 1e-14) << what;
        ASSERT_LE(l1, 2.0 * sum_delta + 1e-14) << what;
        ASSERT_LE(l1, a_priori + 1e-14) << what;
        if (a_priori > 0.0) worst_ratio = std::max(worst_ratio, l1 / a_priori);
      }
      EXPECT_LE(worst_ratio, 1.0) << what;
    }
  }
}

TEST(FuzzySparse, RuleIndicesFollowGridBasisOrdering) {
  const GridBasis g(mixed_234());
  ASSERT_EQ(g.rule_count(), 24u);
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  EXPECT_EQ(sb.stride[0], 12u);
  EXPECT_EQ(sb.stride[1], 4u);
  EXPECT_EQ(sb.stride[2], 1u);
  std::mt19937_64 rng(99);
  std::vector<double> x(3);
  for (const double tau : {0.0, 1e-3, 0.05, 0.3}) {
    for (int n = 0; n < 200; ++n) {
      random_point(rng, x, -2.0, 2.0);
      ASSERT_GT(eval_sparse(g, x, tau, sb, ws), 0.0);
      // The listed set is exactly K_0 × K_1 × K_2 in GridBasis order, with ξ' = Π ν'_i.
      std::size_t expected_count = 1;
      for (std::size_t i = 0; i < 3; ++i) expected_count *= sb.kept_count[i];
      ASSERT_EQ(sb.count, expected_count);
      std::size_t t = 0;
      for (std::size_t u0 = 0; u0 < sb.kept_count[0]; ++u0)
        for (std::size_t u1 = 0; u1 < sb.kept_count[1]; ++u1)
          for (std::size_t u2 = 0; u2 < sb.kept_count[2]; ++u2, ++t) {
            const std::size_t l = sb.index[t];
            EXPECT_EQ(g.mf_index(l, 0), sb.kept_mfs(0)[u0]);
            EXPECT_EQ(g.mf_index(l, 1), sb.kept_mfs(1)[u1]);
            EXPECT_EQ(g.mf_index(l, 2), sb.kept_mfs(2)[u2]);
            EXPECT_EQ(sb.value[t], sb.kept_values(0)[u0] * sb.kept_values(1)[u1] * sb.kept_values(2)[u2]);
          }
    }
  }
  // With τ = 0 at a point where every membership is > 0, all 24 rules are listed in order 0..23.
  const double p[] = {0.1, 0.3, 0.2};
  ASSERT_GT(eval_sparse(g, p, 0.0, sb, ws), 0.0);
  ASSERT_EQ(sb.count, 24u);
  for (std::size_t l = 0; l < 24; ++l) EXPECT_EQ(sb.index[l], l);
}

TEST(FuzzySparse, KeptMfsAndWorkspaceMemberships) {
  const GridBasis g({paper_eq46_partition(), paper_eq46_partition5(), tri_partition()});
  auto ws = g.make_workspace();
  auto ws_dense = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  std::vector<double> xi(g.rule_count()), x(3);
  std::mt19937_64 rng(5);
  for (const double tau : {1e-9, 1e-3, 0.2, 0.9, 1.0, 5.0}) {
    for (int n = 0; n < 200; ++n) {
      random_point(rng, x, -2.0, 2.0);
      ASSERT_GT(g.eval(x, xi, ws_dense), 0.0);
      ASSERT_GT(eval_sparse(g, x, tau, sb, ws), 0.0);
      for (std::size_t i = 0; i < 3; ++i) {
        const auto nu = g.normalized_memberships(ws, i);
        const auto nu_dense = g.normalized_memberships(ws_dense, i);
        ASSERT_EQ(nu.size(), nu_dense.size());
        for (std::size_t a = 0; a < nu.size(); ++a) ASSERT_EQ(nu[a], nu_dense[a]) << "workspace must hold the dense ν";
        const auto amax = static_cast<std::size_t>(std::max_element(nu.begin(), nu.end()) - nu.begin());
        const auto kept = sb.kept_mfs(i);
        ASSERT_GE(kept.size(), 1u);
        double kept_sum = 0.0;
        for (std::size_t a = 0, t = 0; a < nu.size(); ++a) {
          const bool is_kept = t < kept.size() && kept[t] == a;
          if (is_kept) {
            ++t;
            kept_sum += nu[a];
          }
          // Kept iff ν ≥ τ (and > 0) or argmax; checked with a relative slack for the τ·S_i test.
          if (nu[a] > 0.0 && nu[a] >= tau * (1.0 + 1e-12)) {
            ASSERT_TRUE(is_kept) << tau << " input " << i << " mf " << a;
          }
          if (nu[a] < tau * (1.0 - 1e-12) && a != amax) {
            ASSERT_FALSE(is_kept) << tau << " input " << i << " mf " << a;
          }
          if (a == amax) {
            ASSERT_TRUE(is_kept);
          }
        }
        ASSERT_NEAR(sb.dropped_input[i], 1.0 - kept_sum, 1e-15);
      }
      if (tau >= 1.0) {
        ASSERT_EQ(sb.count, 1u);  // only the argmaxes
        ASSERT_EQ(sb.value[0], 1.0);
      }
    }
  }
}

TEST(FuzzySparse, NoFiringExtremeInputsAndOddThresholds) {
  const GridBasis g5({paper_eq46_partition5(), paper_eq46_partition5()});
  auto ws5 = g5.make_workspace();
  SparseBasis sb5 = make_sparse_basis(g5);
  const double far[] = {40.0, 0.0};
  sb5.count = 7;
  EXPECT_EQ(eval_sparse(g5, far, 1e-6, sb5, ws5), 0.0);
  EXPECT_EQ(sb5.count, 0u);
  EXPECT_EQ(sb5.dropped, 0.0);
  EXPECT_EQ(eval_sparse_pruned(g5, far, 1e-6, 1e-6, sb5, ws5), 0.0);
  EXPECT_EQ(sb5.count, 0u);
  const double nan_in[] = {std::numeric_limits<double>::quiet_NaN(), 0.0};
  EXPECT_EQ(eval_sparse(g5, nan_in, 1e-6, sb5, ws5), 0.0);
  EXPECT_EQ(sb5.count, 0u);
  Eigen::MatrixXd Theta = Eigen::MatrixXd::Random(25, 6);
  const Eigen::MatrixXd before = Theta;
  Eigen::VectorXd out = Eigen::VectorXd::Constant(6, 3.0);
  sparse_gemv_t(Theta, sb5, out);
  EXPECT_EQ(out, Eigen::VectorXd::Zero(6));
  sparse_rank1(Theta, sb5, Eigen::VectorXd::Ones(6));
  EXPECT_EQ(Theta, before);

  // (+huge, −huge) on the paper grid: only (PB, NB) fires, rule 6·7 + 0 = 42.
  const GridBasis g({paper_eq46_partition(), paper_eq46_partition()});
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  const double x[] = {1e308, -1e308};
  for (const double tau : {0.0, 1e-9, 0.5}) {
    EXPECT_EQ(eval_sparse(g, x, tau, sb, ws), 1.0);
    ASSERT_EQ(sb.count, 1u);
    EXPECT_EQ(sb.index[0], 42u);
    EXPECT_EQ(sb.value[0], 1.0);
    EXPECT_EQ(sb.dropped, 0.0);
  }
  // Negative and NaN thresholds behave as 0.
  const double p[] = {0.37, -0.81};
  ASSERT_GT(eval_sparse(g, p, 0.0, sb, ws), 0.0);
  const auto d0 = scatter(sb, g.rule_count());
  for (const double tau : {-1.0, std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
    ASSERT_GT(eval_sparse(g, p, tau, sb, ws), 0.0);
    EXPECT_EQ(scatter(sb, g.rule_count()), d0) << tau;
  }
}

TEST(FuzzySparse, ThetaHelpersMatchDense) {
  std::mt19937_64 rng(77);
  std::normal_distribution<double> nd(0.0, 3.0);
  // Θ's size selects the loop order (≤ 64 KiB column-blocked, above rule by rule): the 7^4 grid
  // crosses the switch between p = 3 (56 KiB) and p = 4 (75 KiB).
  auto bases = test_bases();
  bases.emplace_back(std::vector<InputPartition>(4, paper_eq46_partition()));
  for (const auto& g : bases) {
    auto ws = g.make_workspace();
    SparseBasis sb = make_sparse_basis(g);
    const auto R = static_cast<Eigen::Index>(g.rule_count());
    const std::size_t m = g.inputs();
    std::vector<double> x(m);
    for (const Eigen::Index p : {Eigen::Index{1}, Eigen::Index{3}, Eigen::Index{4}, Eigen::Index{5},
                                 static_cast<Eigen::Index>(m + m * m), Eigen::Index{13}, Eigen::Index{30}}) {
      Eigen::MatrixXd Theta(R, p);
      for (Eigen::Index c = 0; c < p; ++c)
        for (Eigen::Index r = 0; r < R; ++r) Theta(r, c) = nd(rng);
      Eigen::VectorXd gain(p), out(p);
      for (Eigen::Index c = 0; c < p; ++c) gain[c] = nd(rng);
      for (const double tau : {0.0, 1e-6, 1e-3}) {
        for (int n = 0; n < 30; ++n) {
          random_point(rng, x, -2.0, 2.0);
          ASSERT_GT(eval_sparse(g, x, tau, sb, ws), 0.0);
          const Eigen::VectorXd xs = as_eigen(scatter(sb, g.rule_count()));
          const Eigen::VectorXd expected = Theta.transpose() * xs;
          sparse_gemv_t(Theta, sb, out);
          for (Eigen::Index c = 0; c < p; ++c) ASSERT_NEAR(out[c], expected[c], 1e-13) << describe(g) << " col " << c;
          const Eigen::MatrixXd updated = Theta + xs * gain.transpose();
          sparse_rank1(Theta, sb, gain);
          ASSERT_LE((Theta - updated).cwiseAbs().maxCoeff(), 1e-13) << describe(g) << " p " << p;
        }
      }
    }
  }
}

TEST(FuzzySparse, PrunedEvaluation) {
  std::mt19937_64 rng(31337);
  const InputPartition p7 = paper_eq46_partition();
  const std::vector<GridBasis> bases = {GridBasis({p7, p7}), GridBasis({p7, p7, p7}), GridBasis(mixed_234()),
                                        GridBasis({p7, p7, p7, p7})};
  for (const auto& g : bases) {
    auto ws = g.make_workspace();
    SparseBasis sb = make_sparse_basis(g);
    SparseBasis full = make_sparse_basis(g);
    std::vector<double> xi(g.rule_count()), x(g.inputs());
    for (const double tau : {1e-9, 1e-6}) {
      for (const double rule_tau : {1e-6, 1e-4, 1e-2, 0.9}) {
        const std::string what = describe(g) + " tau " + std::to_string(tau) + " rule " + std::to_string(rule_tau);
        for (int n = 0; n < 150; ++n) {
          random_point(rng, x, -2.0, 2.0);
          ASSERT_GT(g.eval(x, xi, ws), 0.0);
          ASSERT_GT(eval_sparse(g, x, tau, full, ws), 0.0);
          ASSERT_GT(eval_sparse_pruned(g, x, tau, rule_tau, sb, ws), 0.0);
          expect_well_formed(sb, g, what);
          ASSERT_GE(sb.count, 1u);
          ASSERT_LE(sb.count, full.count);
          const auto d = scatter(sb, g.rule_count());
          const auto dfull = scatter(full, g.rule_count());
          double l1 = 0.0, sum = 0.0, unlisted = 0.0;
          for (std::size_t l = 0; l < g.rule_count(); ++l) {
            l1 += std::abs(d[l] - xi[l]);
            sum += d[l];
            if (d[l] == 0.0) {
              unlisted += xi[l];
              ASSERT_FALSE(xi[l] >= std::max(tau, rule_tau)) << what << ": rule " << l << " must be listed";
            }
            // A listed rule passed the cut: its ξ' before renormalisation was ≥ rule_tau (or it is
            // the argmax rule when nothing passed).
            if (d[l] != 0.0 && sb.count > 1) {
              ASSERT_GE(dfull[l], rule_tau * (1.0 - 1e-12)) << what;
            }
          }
          ASSERT_NEAR(sum, 1.0, 1e-14) << what;
          ASSERT_NEAR(sb.dropped, unlisted, 1e-14) << what;
          ASSERT_NEAR(l1, 2.0 * sb.dropped, 1e-14) << what;
          ASSERT_NEAR(sb.dropped, full.dropped + sb.dropped_rules * (1.0 - full.dropped), 1e-15) << what;
          // Listed values are the product-set values renormalised by the kept mass.
          for (std::size_t t = 0; t < sb.count; ++t)
            ASSERT_NEAR(sb.value[t] * (1.0 - sb.dropped_rules), dfull[sb.index[t]], 1e-15) << what;
        }
      }
    }
    // rule_threshold 0 is eval_sparse.
    const std::vector<double> p(g.inputs(), 0.3);
    ASSERT_GT(eval_sparse(g, p, 1e-6, full, ws), 0.0);
    ASSERT_GT(eval_sparse_pruned(g, p, 1e-6, 0.0, sb, ws), 0.0);
    EXPECT_EQ(scatter(sb, g.rule_count()), scatter(full, g.rule_count()));
  }
}

TEST(FuzzySparse, CapacityCapKeepsBoundExact) {
  const GridBasis g({paper_eq46_partition(), paper_eq46_partition(), paper_eq46_partition()});
  auto ws = g.make_workspace();
  SparseBasis full = make_sparse_basis(g);
  std::vector<double> xi(g.rule_count()), x(3);
  std::mt19937_64 rng(8);
  for (const std::size_t cap : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{10}, std::size_t{30}}) {
    SparseBasis sb = make_sparse_basis(g, cap);
    ASSERT_EQ(sb.capacity(), cap);
    for (int n = 0; n < 200; ++n) {
      random_point(rng, x, -1.6, 1.6);
      ASSERT_GT(g.eval(x, xi, ws), 0.0);
      ASSERT_GT(eval_sparse(g, x, 1e-9, full, ws), 0.0);
      ASSERT_GT(eval_sparse(g, x, 1e-9, sb, ws), 0.0);
      expect_well_formed(sb, g, "cap " + std::to_string(cap));
      ASSERT_LE(sb.count, cap);
      if (full.count <= cap) {
        ASSERT_EQ(sb.count, full.count);
      }
      const auto d = scatter(sb, g.rule_count());
      double l1 = 0.0, sum = 0.0, sum_delta = 0.0;
      for (std::size_t l = 0; l < g.rule_count(); ++l) {
        l1 += std::abs(d[l] - xi[l]);
        sum += d[l];
      }
      for (std::size_t i = 0; i < 3; ++i) {
        sum_delta += sb.dropped_input[i];
        // The capped K_i is a subset of the uncapped one.
        for (const auto a : sb.kept_mfs(i))
          ASSERT_TRUE(std::find(full.kept_mfs(i).begin(), full.kept_mfs(i).end(), a) != full.kept_mfs(i).end());
      }
      ASSERT_NEAR(sum, 1.0, 1e-14);
      ASSERT_NEAR(l1, 2.0 * sb.dropped, 1e-14);
      ASSERT_LE(l1, 2.0 * sum_delta + 1e-14);
    }
  }
  EXPECT_EQ(make_sparse_basis(g, 0).capacity(), g.rule_count());
  EXPECT_EQ(make_sparse_basis(g, 10 * g.rule_count()).capacity(), g.rule_count());
}

TEST(FuzzySparse, NoAllocationInHotPath) {
  const GridBasis g({paper_eq46_partition(), paper_eq46_partition(), paper_eq46_partition()});
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  const Eigen::Index p = 12;
  Eigen::MatrixXd Theta = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(g.rule_count()), p);
  Eigen::VectorXd out(p), gain = Eigen::VectorXd::LinSpaced(p, -1.0, 1.0);
  std::vector<double> x(3);
  std::size_t allocs = 0, listed = 0;
  double sink = 0.0;
  {
    pamctl::testing::AllocationCounter c;
    for (int n = 0; n < 300; ++n) {
      for (std::size_t i = 0; i < 3; ++i) x[i] = -1.5 + 0.01 * static_cast<double>((n * 7 + 31 * i) % 300);
      const double tau = (n % 3 == 0) ? 0.0 : 1e-6;
      sink += (n % 2 == 0) ? eval_sparse(g, x, tau, sb, ws) : eval_sparse_pruned(g, x, tau, 1e-5, sb, ws);
      listed += sb.count;
      sparse_gemv_t(Theta, sb, out);
      sparse_rank1(Theta, sb, gain);
      sink += out[0];
    }
    allocs = c.count();
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_GT(listed, 300u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(FuzzySparse, SixInputGrid) {
  const GridBasis g(std::vector<InputPartition>(6, paper_eq46_partition()));
  ASSERT_EQ(g.rule_count(), 117649u);
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  SparseBasis pruned = make_sparse_basis(g);
  std::vector<double> xi(g.rule_count());
  const Eigen::Index p = 6 + 36;
  Eigen::MatrixXd Theta = Eigen::MatrixXd::Random(static_cast<Eigen::Index>(g.rule_count()), p);
  Eigen::VectorXd gain = Eigen::VectorXd::Random(p), out(p);
  const std::vector<std::vector<double>> points = {{0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                                                   {0.25, -0.25, 0.75, -1.3, 1.1, 0.4},
                                                   {-1.7, 2.0, 0.13, -0.61, 0.98, -0.02},
                                                   {1e3, -1e3, 0.5, 0.5, -0.5, 0.01}};
  for (const auto& x : points) {
    const double total = g.eval(x, xi, ws);
    ASSERT_GT(total, 0.0);
    ASSERT_EQ(eval_sparse(g, x, 0.0, sb, ws), total);
    const auto d0 = scatter(sb, g.rule_count());
    for (std::size_t l = 0; l < g.rule_count(); ++l) ASSERT_NEAR(d0[l], xi[l], 1e-15) << l;
    for (const double tau : {1e-3, 1e-6, 1e-9}) {
      ASSERT_EQ(eval_sparse(g, x, tau, sb, ws), total);
      const auto d = scatter(sb, g.rule_count());
      double l1 = 0.0, sum = 0.0, sum_delta = 0.0;
      for (std::size_t l = 0; l < g.rule_count(); ++l) {
        l1 += std::abs(d[l] - xi[l]);
        sum += d[l];
      }
      for (double v : sb.dropped_input) sum_delta += v;
      EXPECT_NEAR(sum, 1.0, 1e-13);
      EXPECT_NEAR(l1, 2.0 * sb.dropped, 1e-13);
      EXPECT_LE(l1, 2.0 * sum_delta + 1e-13);
      EXPECT_LE(l1, 2.0 * tau * 6.0 * 6.0 + 1e-13);
      EXPECT_LT(sb.count, g.rule_count() / 5) << "tau " << tau;
      // Estimates and updates through the listed rows only.
      const Eigen::VectorXd xs = as_eigen(d);
      sparse_gemv_t(Theta, sb, out);
      EXPECT_LE((out - Theta.transpose() * xs).cwiseAbs().maxCoeff(), 1e-13);
      // The estimate error against the dense basis obeys |θᵀξ' − θᵀξ| ≤ D (max θ − min θ).
      const Eigen::VectorXd dense_est = Theta.transpose() * as_eigen(xi);
      for (Eigen::Index c = 0; c < p; ++c)
        EXPECT_LE(std::abs(out[c] - dense_est[c]),
                  sb.dropped * (Theta.col(c).maxCoeff() - Theta.col(c).minCoeff()) + 1e-13);
      const Eigen::MatrixXd updated = Theta + xs * gain.transpose();
      sparse_rank1(Theta, sb, gain);
      EXPECT_LE((Theta - updated).cwiseAbs().maxCoeff(), 1e-13);
      // The rule cut lists far fewer rules within the same identity.
      ASSERT_EQ(eval_sparse_pruned(g, x, tau, 1e-6, pruned, ws), total);
      EXPECT_LE(pruned.count, sb.count);
      const auto dp = scatter(pruned, g.rule_count());
      double l1p = 0.0;
      for (std::size_t l = 0; l < g.rule_count(); ++l) l1p += std::abs(dp[l] - xi[l]);
      EXPECT_NEAR(l1p, 2.0 * pruned.dropped, 1e-13);
    }
  }
}

TEST(FuzzySparse, PaperPartitionKeptCounts) {
  // The table in sparse.hpp: input uniform on [−1.5, 1.5], kept MFs per input of eq 46 (mean,
  // range, share of the sweep keeping 2…6 MFs), and the rules per step that follow for m = 2, 6.
  const GridBasis g({paper_eq46_partition()});
  auto ws = g.make_workspace();
  SparseBasis sb = make_sparse_basis(g);
  struct Row {
    double tau, mean;
    std::uint32_t lo, hi;
    double share[7];  // share[c]: fraction of the sweep keeping c MFs
  };
  const Row rows[] = {{1e-3, 2.83, 2, 4, {0, 0, 0.22, 0.73, 0.05, 0, 0}},
                      {1e-6, 3.85, 3, 5, {0, 0, 0, 0.26, 0.64, 0.11, 0}},
                      {1e-9, 4.58, 3, 6, {0, 0, 0, 0.09, 0.33, 0.48, 0.10}}};
  constexpr int kPoints = 300001;
  for (const Row& r : rows) {
    double sum = 0.0;
    std::uint32_t lo = 99, hi = 0;
    std::vector<int> hist(8, 0);
    for (int n = 0; n < kPoints; ++n) {
      const double x[] = {-1.5 + 3.0 * static_cast<double>(n) / (kPoints - 1)};
      ASSERT_GT(eval_sparse(g, x, r.tau, sb, ws), 0.0);
      ASSERT_EQ(sb.count, sb.kept_count[0]);
      sum += static_cast<double>(sb.count);
      lo = std::min(lo, sb.kept_count[0]);
      hi = std::max(hi, sb.kept_count[0]);
      ++hist[sb.count];
    }
    const double mean = sum / kPoints;
    RecordProperty("mean_kept_tau_" + std::to_string(r.tau), std::to_string(mean));
    std::printf(
        "tau %.0e: kept per input mean %.4f, range %u..%u; rules m=2 mean %.2f max %u; m=6 mean %.4g max %.0f\n", r.tau,
        mean, lo, hi, mean * mean, hi * hi, std::pow(mean, 6.0), std::pow(static_cast<double>(hi), 6.0));
    EXPECT_NEAR(mean, r.mean, 0.01) << r.tau;
    EXPECT_EQ(lo, r.lo) << r.tau;
    EXPECT_EQ(hi, r.hi) << r.tau;
    for (std::size_t c = 0; c < 7; ++c)
      EXPECT_NEAR(static_cast<double>(hist[c]) / kPoints, r.share[c], 0.01) << r.tau << " keeping " << c;
    EXPECT_EQ(hist[7], 0);
    // Rules per step for m independent uniform inputs: mean^m, worst hi^m (table in sparse.hpp).
    EXPECT_NEAR(mean * mean, r.tau == 1e-3 ? 8.0 : (r.tau == 1e-6 ? 14.8 : 21.0), 0.1);
    EXPECT_NEAR(std::pow(mean, 6.0) / (r.tau == 1e-3 ? 510.0 : (r.tau == 1e-6 ? 3266.0 : 9273.0)), 1.0, 0.01);
  }
}
