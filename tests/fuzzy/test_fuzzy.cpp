// Fuzzy membership functions, input partitions and the normalised grid basis ξ (paper eq 27–30,
// 46), checked against hand-computed values, invariants, and an independent fuzzylite 6.0
// Takagi–Sugeno engine.
#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pamctl/fuzzy/basis.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "support/fuzzylite_bridge.hpp"

using namespace pamctl::fuzzy;

namespace {

void expect_rel(double actual, double expected, double rel, const std::string& what) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << what;
}

MembershipFunction tri(const char* name, double a, double b, double c) {
  return {name, MfShape::Triangular, {a, b, c}};
}
MembershipFunction gauss(const char* name, double c, double w) { return {name, MfShape::Gaussian, {c, w, 0.0}}; }

/// Mixed-radix digits of rule l, last input fastest, written independently of GridBasis.
std::vector<std::size_t> digits(std::size_t l, const std::vector<std::size_t>& k) {
  std::vector<std::size_t> a(k.size());
  for (std::size_t i = k.size(); i-- > 0;) {
    a[i] = l % k[i];
    l /= k[i];
  }
  return a;
}

std::vector<std::size_t> sizes(const GridBasis& b) {
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < b.inputs(); ++i) k.push_back(b.partition(i).size());
  return k;
}

/// Σ_l Π_i μ_i(a_i) by brute force, one rule at a time.
double brute_force_firing(const GridBasis& b, const std::vector<double>& x) {
  const auto k = sizes(b);
  double sum = 0.0;
  for (std::size_t l = 0; l < b.rule_count(); ++l) {
    const auto a = digits(l, k);
    double w = 1.0;
    for (std::size_t i = 0; i < k.size(); ++i) w *= b.partition(i).mfs()[a[i]].eval(x[i]);
    sum += w;
  }
  return sum;
}

const MembershipFunction& mf_named(const InputPartition& p, const std::string& name) {
  for (const auto& mf : p.mfs())
    if (mf.name == name) return mf;
  throw std::logic_error("no MF " + name);
}

}  // namespace

// ---- membership functions ---------------------------------------------------------------------

TEST(FuzzyMembership, PaperEq46HandValues) {
  const InputPartition p = paper_eq46_partition();
  const auto mu = [&](const char* name, double x) { return mf_named(p, name).eval(x); };
  constexpr double kRel = 1e-15;
  // Gaussians exp(−((s − c)/0.3)²). The offsets below are exact in double (0.3 − 0, 0.6 − 0 and
  // 0.1 + 0.5 give the doubles 0.3 and 0.6 = 2 · 0.3), so z is exactly 1 or 2.
  expect_rel(mu("ZO", 0.3), 0.36787944117144233, kRel, "ZO(0.3) = exp(-1)");
  expect_rel(mu("ZO", -0.3), 0.36787944117144233, kRel, "ZO(-0.3) = exp(-1)");
  expect_rel(mu("ZO", 0.6), 0.018315638888734180, kRel, "ZO(0.6) = exp(-4)");
  expect_rel(mu("NS", 0.1), 0.018315638888734180, kRel, "NS(0.1): z = 0.6/0.3 = 2, exp(-4)");
  expect_rel(mu("NS", -0.8), 0.36787944117144233, kRel, "NS(-0.8): z = -0.3/0.3 = -1, exp(-1)");
  EXPECT_EQ(mu("NM", -1.0), 1.0);  // centre: exp(0)
  EXPECT_EQ(mu("ZO", 0.0), 1.0);
  EXPECT_EQ(mu("PS", 0.5), 1.0);
  EXPECT_EQ(mu("PM", 1.0), 1.0);
  expect_rel(mu("PM", 0.7), 0.36787944117144233, kRel, "PM(0.7): z = -0.3/0.3 = -1, exp(-1)");
  expect_rel(mu("PS", 0.35), 0.77880078307140487, kRel, "PS(0.35): z = -0.15/0.3 = -1/2, exp(-1/4)");
  expect_rel(mu("NM", -1.15), 0.77880078307140487, kRel, "NM(-1.15): z = -1/2, exp(-1/4)");
  // NB = 1/(1 + exp((s + 1.25)/0.1)²) = 1/(1 + exp(20 (s + 1.25))).
  EXPECT_EQ(mu("NB", -1.25), 0.5);                                                   // 1/(1 + e⁰)
  expect_rel(mu("NB", -1.35), 0.88079707797788244, kRel, "NB(-1.35) = 1/(1+e^-2)");  // t = −2
  expect_rel(mu("NB", -1.3), 0.73105857863000488, kRel, "NB(-1.3) = 1/(1+e^-1)");    // t = −1
  expect_rel(mu("NB", -1.2), 0.26894142136999512, kRel, "NB(-1.2) = 1/(1+e^1)");     // t = +1
  // NB(0) = 1/(1 + e²⁵) = e⁻²⁵/(1 + e⁻²⁵) = 1.3887943864771146e-11: a tail value kept to full
  // relative precision (a naive 1 − something form would lose it).
  expect_rel(mu("NB", 0.0), 1.3887943864771146e-11, kRel, "NB(0) = 1/(1+e^25)");
  // PB = 1/(1 + exp(−(s − 1.25)/0.1)²) = 1/(1 + exp(−20 (s − 1.25))).
  EXPECT_EQ(mu("PB", 1.25), 0.5);
  expect_rel(mu("PB", 1.35), 0.88079707797788244, kRel, "PB(1.35) = 1/(1+e^-2)");
  expect_rel(mu("PB", 1.3), 0.73105857863000488, kRel, "PB(1.3) = 1/(1+e^-1)");
  expect_rel(mu("PB", 1.2), 0.26894142136999512, kRel, "PB(1.2) = 1/(1+e^1)");
  expect_rel(mu("PB", 0.0), 1.3887943864771146e-11, kRel, "PB(0) = 1/(1+e^25)");
  // Saturation: far into the shoulder the sigmoids are exactly 1, far outside exactly 0.
  EXPECT_EQ(mu("NB", -50.0), 1.0);
  EXPECT_EQ(mu("PB", 50.0), 1.0);
  EXPECT_EQ(mu("NB", 50.0), 0.0);
  EXPECT_EQ(mu("PB", -50.0), 0.0);
  EXPECT_EQ(mu("ZO", 20.0), 0.0);  // exp(−4444) underflows to 0
}

TEST(FuzzyMembership, PaperPartitionsLayout) {
  const InputPartition p7 = paper_eq46_partition();
  const InputPartition p5 = paper_eq46_partition5();
  ASSERT_EQ(p7.size(), 7u);
  ASSERT_EQ(p5.size(), 5u);
  const char* names[] = {"NB", "NM", "NS", "ZO", "PS", "PM", "PB"};
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(p7.mfs()[i].name, names[i]);
  EXPECT_EQ(p7.mfs()[0].shape, MfShape::SigmoidLeft);
  EXPECT_EQ(p7.mfs()[0].p[0], -1.25);
  EXPECT_EQ(p7.mfs()[0].p[1], 0.1);
  EXPECT_EQ(p7.mfs()[6].shape, MfShape::SigmoidRight);
  EXPECT_EQ(p7.mfs()[6].p[0], 1.25);
  EXPECT_EQ(p7.mfs()[6].p[1], 0.1);
  const double centres[] = {-1.0, -0.5, 0.0, 0.5, 1.0};
  for (std::size_t i = 0; i < 5; ++i) {
    for (const auto* mf : {&p7.mfs()[i + 1], &p5.mfs()[i]}) {
      EXPECT_EQ(mf->shape, MfShape::Gaussian) << mf->name;
      EXPECT_EQ(mf->p[0], centres[i]) << mf->name;
      EXPECT_EQ(mf->p[1], 0.3) << mf->name;
    }
    EXPECT_EQ(p5.mfs()[i].name, names[i + 1]);
  }
  // The two sigmoids mirror each other: NB(−1.25 − d) = PB(1.25 + d).
  for (double d : {-0.3, -0.05, 0.0, 0.02, 0.1, 0.7})
    EXPECT_EQ(p7.mfs()[0].eval(-1.25 - d), p7.mfs()[6].eval(1.25 + d)) << d;
}

TEST(FuzzyMembership, TriangularShapes) {
  const auto t = tri("T", -1.0, 0.0, 2.0);
  EXPECT_EQ(t.eval(-1.0), 0.0);
  EXPECT_EQ(t.eval(-0.5), 0.5);  // (−0.5 + 1)/1
  EXPECT_EQ(t.eval(0.0), 1.0);   // peak
  EXPECT_EQ(t.eval(1.0), 0.5);   // (2 − 1)/2
  EXPECT_EQ(t.eval(1.5), 0.25);  // (2 − 1.5)/2
  EXPECT_EQ(t.eval(2.0), 0.0);
  EXPECT_EQ(t.eval(-3.0), 0.0);
  EXPECT_EQ(t.eval(5.0), 0.0);
  const auto left = tri("L", 0.0, 0.0, 4.0);  // left shoulder: 1 for x ≤ 0
  EXPECT_EQ(left.eval(-100.0), 1.0);
  EXPECT_EQ(left.eval(0.0), 1.0);
  EXPECT_EQ(left.eval(1.0), 0.75);
  EXPECT_EQ(left.eval(4.0), 0.0);
  EXPECT_EQ(left.eval(9.0), 0.0);
  const auto right = tri("R", -4.0, 0.0, 0.0);  // right shoulder: 1 for x ≥ 0
  EXPECT_EQ(right.eval(100.0), 1.0);
  EXPECT_EQ(right.eval(0.0), 1.0);
  EXPECT_EQ(right.eval(-1.0), 0.75);
  EXPECT_EQ(right.eval(-4.0), 0.0);
  EXPECT_EQ(right.eval(-9.0), 0.0);
}

TEST(FuzzyMembership, ValidateRejectsBadParameters) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::vector<MembershipFunction> bad = {
      {"g_zero_width", MfShape::Gaussian, {0.0, 0.0, 0.0}},
      {"g_neg_width", MfShape::Gaussian, {0.0, -0.3, 0.0}},
      {"g_nan_width", MfShape::Gaussian, {0.0, kNan, 0.0}},
      {"g_inf_centre", MfShape::Gaussian, {kInf, 0.3, 0.0}},
      {"g_inf_width", MfShape::Gaussian, {0.0, kInf, 0.0}},
      {"sl_zero_width", MfShape::SigmoidLeft, {-1.25, 0.0, 0.0}},
      {"sr_neg_width", MfShape::SigmoidRight, {1.25, -0.1, 0.0}},
      {"sr_nan_centre", MfShape::SigmoidRight, {kNan, 0.1, 0.0}},
      {"t_a_gt_b", MfShape::Triangular, {1.0, 0.0, 2.0}},
      {"t_b_gt_c", MfShape::Triangular, {0.0, 3.0, 2.0}},
      {"t_point", MfShape::Triangular, {1.0, 1.0, 1.0}},
      {"t_nan", MfShape::Triangular, {0.0, kNan, 1.0}},
      {"t_inf", MfShape::Triangular, {-kInf, 0.0, 1.0}},
      {"t_span_overflows", MfShape::Triangular, {-1e308, 0.0, 1e308}},
  };
  for (const auto& mf : bad) {
    try {
      mf.validate();
      ADD_FAILURE() << mf.name << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(mf.name), std::string::npos) << "message must name the MF: " << e.what();
    }
    EXPECT_THROW(InputPartition({gauss("ok", 0.0, 1.0), mf}), std::invalid_argument) << mf.name;
  }
  const std::vector<MembershipFunction> good = {
      gauss("g", -1.0, 0.3),
      {"sl", MfShape::SigmoidLeft, {-1.25, 0.1, 0.0}},
      {"sr", MfShape::SigmoidRight, {1.25, 1e-9, 0.0}},
      tri("t", -1.0, 0.0, 1.0),
      tri("left", 0.0, 0.0, 1.0),
      tri("right", 0.0, 1.0, 1.0),
  };
  for (const auto& mf : good) EXPECT_NO_THROW(mf.validate()) << mf.name;
  EXPECT_NO_THROW(InputPartition{good});
  EXPECT_THROW(InputPartition(std::vector<MembershipFunction>{}), std::invalid_argument);
}

TEST(FuzzyMembership, ExtremeInputsStayFiniteInUnitInterval) {
  constexpr double kMax = std::numeric_limits<double>::max();
  std::vector<MembershipFunction> mfs = paper_eq46_partition().mfs();
  mfs.push_back(gauss("tiny_width", 0.0, 1e-300));
  mfs.push_back(gauss("huge_width", 0.0, 1e300));
  mfs.push_back({"sl_tiny", MfShape::SigmoidLeft, {0.0, 1e-300, 0.0}});
  mfs.push_back({"sr_tiny", MfShape::SigmoidRight, {0.0, 1e-300, 0.0}});
  mfs.push_back({"sl_far", MfShape::SigmoidLeft, {1e308, 1e-3, 0.0}});
  mfs.push_back(tri("tri", -1.0, 0.0, 1.0));
  mfs.push_back(tri("tri_wide", -1e307, 0.0, 1e307));
  mfs.push_back(tri("tri_left", 0.0, 0.0, 1.0));
  mfs.push_back(tri("tri_right", -1.0, 0.0, 0.0));
  for (const auto& mf : mfs) {
    ASSERT_NO_THROW(mf.validate()) << mf.name;
    for (double x : {1e308, -1e308, kMax, -kMax, 1e300, -1e300, 1e-310, -1e-310, 0.0, 745.0, -745.0}) {
      const double v = mf.eval(x);
      EXPECT_TRUE(std::isfinite(v)) << mf.name << "(" << x << ") = " << v;
      EXPECT_GE(v, 0.0) << mf.name << "(" << x << ")";
      EXPECT_LE(v, 1.0) << mf.name << "(" << x << ")";
    }
  }
  const InputPartition p = paper_eq46_partition();
  EXPECT_EQ(mf_named(p, "NB").eval(-1e308), 1.0);
  EXPECT_EQ(mf_named(p, "NB").eval(1e308), 0.0);
  EXPECT_EQ(mf_named(p, "PB").eval(1e308), 1.0);
  EXPECT_EQ(mf_named(p, "PB").eval(-1e308), 0.0);
  EXPECT_EQ(mf_named(p, "ZO").eval(1e308), 0.0);
  EXPECT_EQ(mf_named(p, "ZO").eval(-1e308), 0.0);
}

TEST(FuzzyMembership, PartitionEvalMatchesEachMf) {
  const InputPartition p = paper_eq46_partition();
  std::vector<double> mu(p.size(), -1.0);
  for (double x : {-2.0, -1.1, -0.25, 0.0, 0.42, 1.3}) {
    p.eval(x, mu);
    for (std::size_t k = 0; k < p.size(); ++k) EXPECT_EQ(mu[k], p.mfs()[k].eval(x)) << k << " at " << x;
  }
}

TEST(FuzzyMembership, FastPartitionEvalMatchesEachMf) {
  // eval_fast (runs of equally spaced Gaussians from 2 exp, reciprocal widths) against each MF's
  // own eval: relative difference within a few ulp plus the conditioning in z, for every shape
  // (sigmoids: |2z| ulp from the rounding of the scaled distance, inside the same allowance).
  std::vector<InputPartition> parts = {paper_eq46_partition(), paper_eq46_partition5()};
  std::vector<MembershipFunction> many;
  for (int i = 0; i < 11; ++i)
    many.push_back({"g" + std::to_string(i), MfShape::Gaussian, {-1.0 + 0.2 * i, 0.15, 0.0}});
  parts.emplace_back(many);  // 11 Gaussians, spacing 0.2 (not exact in binary: runs split or not)
  std::vector<MembershipFunction> spaced;
  for (int i = 0; i < 9; ++i)
    spaced.push_back({"h" + std::to_string(i), MfShape::Gaussian, {-2.0 + 0.5 * i, 0.25, 0.0}});
  spaced.push_back({"PB", MfShape::SigmoidRight, {2.5, 0.1, 0.0}});
  parts.emplace_back(spaced);  // 9 Gaussians spaced exactly 0.5 (δ = 2), then a sigmoid
  parts.emplace_back(std::vector<MembershipFunction>{gauss("a", 0.0, 0.3), gauss("b", 0.4, 0.3),
                                                     gauss("c", 1.0, 0.3)});  // unequal spacing: no run
  // A triangle keeps a partition off the vector path (x86-64 AVX2/AVX-512F): each partition again
  // with one appended, so the scalar path (reciprocal widths, Gaussian runs) is checked on every CPU.
  for (std::size_t i = 0, n = parts.size(); i < n; ++i) {
    auto mfs = parts[i].mfs();
    mfs.push_back(tri("T", 3.0, 3.5, 4.0));
    parts.emplace_back(mfs);
  }
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(-4.0, 4.0);
  double worst = 0.0;
  for (const auto& p : parts) {
    std::vector<double> a(p.size()), b(p.size());
    std::vector<double> xs = {0.0, -1.0, 1.0, 0.25, -0.75, 1e308, -1e308, 1e-310, 40.0, -40.0, 1.25, -1.25};
    for (int n = 0; n < 20000; ++n) xs.push_back(U(rng));
    for (const double x : xs) {
      p.eval(x, a);
      p.eval_fast(x, b);
      for (std::size_t k = 0; k < p.size(); ++k) {
        ASSERT_GE(b[k], 0.0);
        ASSERT_LE(b[k], 1.0);
        if (a[k] < 1e-290) {  // near or below the subnormal range: absolute
          ASSERT_LE(std::abs(a[k] - b[k]), 1e-300) << k << " at " << x;
          continue;
        }
        // eval() itself is only as exact as z² = ((x − c)/w)² (relative error ≈ z²·ulp in μ), so
        // the allowance grows with z²; for μ ≥ 1e-3 (z² ≤ 7) it is below 4e-15.
        const double z = (x - p.mfs()[k].p[0]) / p.mfs()[k].p[1];
        const double rel = std::abs(a[k] - b[k]) / a[k];
        worst = std::max(worst, rel / (1.0 + z * z));
        ASSERT_LE(rel, 2.2e-16 * (12.0 + 4.0 * z * z)) << k << " at " << x << ": " << a[k] << " vs " << b[k];
        if (a[k] >= 1e-3) {
          ASSERT_LE(rel, 4e-15) << k << " at " << x;
        }
      }
    }
  }
  EXPECT_GT(worst, 0.0);  // the fast path was taken (it is not the same computation)
  std::cout << "eval_fast: max relative difference / (1 + z^2) = " << worst << "\n";
  const InputPartition p = paper_eq46_partition();
  std::vector<double> a(7), b(7);
  p.eval(std::numeric_limits<double>::quiet_NaN(), a);
  p.eval_fast(std::numeric_limits<double>::quiet_NaN(), b);
  for (std::size_t k = 0; k < 7; ++k) EXPECT_EQ(std::isnan(a[k]), std::isnan(b[k]));
}

// ---- grid basis -------------------------------------------------------------------------------

TEST(FuzzyGridBasis, ConstructionAndSizes) {
  const GridBasis b({paper_eq46_partition(), paper_eq46_partition5()});
  EXPECT_EQ(b.inputs(), 2u);
  EXPECT_EQ(b.rule_count(), 35u);
  EXPECT_EQ(b.partition(0).size(), 7u);
  EXPECT_EQ(b.partition(1).size(), 5u);
  const GridWorkspace ws = b.make_workspace();
  EXPECT_EQ(ws.mu.size(), 12u);
  EXPECT_EQ(ws.scratch.size(), 35u);

  EXPECT_THROW(GridBasis(std::vector<InputPartition>{}), std::invalid_argument);
  EXPECT_THROW(GridBasis({paper_eq46_partition(), InputPartition{}}), std::invalid_argument);
  const InputPartition two({gauss("a", 0.0, 1.0), gauss("b", 1.0, 1.0)});
  EXPECT_NO_THROW(GridBasis(std::vector<InputPartition>(24, two)));  // exactly 2^24 rules
  EXPECT_EQ(GridBasis(std::vector<InputPartition>(24, two)).rule_count(), std::size_t{1} << 24);
  EXPECT_THROW(GridBasis(std::vector<InputPartition>(25, two)), std::invalid_argument);
  // Many inputs whose product overflows size_t must be rejected, not wrap around.
  EXPECT_THROW(GridBasis(std::vector<InputPartition>(70, two)), std::invalid_argument);
}

TEST(FuzzyGridBasis, RuleOrderingMatchesMfIndex) {
  // k = (2, 3, 4): l = 12 a0 + 4 a1 + a2.
  const InputPartition p2({gauss("a0", -1.0, 0.7), gauss("a1", 0.8, 1.1)});
  const InputPartition p3({gauss("b0", -1.0, 0.5), tri("b1", -0.5, 0.2, 0.9), gauss("b2", 1.0, 0.9)});
  const InputPartition p4({{"c0", MfShape::SigmoidLeft, {-0.5, 0.4, 0.0}},
                           gauss("c1", 0.0, 0.6),
                           gauss("c2", 0.4, 0.3),
                           {"c3", MfShape::SigmoidRight, {0.7, 0.5, 0.0}}});
  const GridBasis b({p2, p3, p4});
  ASSERT_EQ(b.rule_count(), 24u);
  std::size_t l = 0;
  for (std::size_t a0 = 0; a0 < 2; ++a0)
    for (std::size_t a1 = 0; a1 < 3; ++a1)
      for (std::size_t a2 = 0; a2 < 4; ++a2, ++l) {
        EXPECT_EQ(b.mf_index(l, 0), a0) << l;
        EXPECT_EQ(b.mf_index(l, 1), a1) << l;
        EXPECT_EQ(b.mf_index(l, 2), a2) << l;
      }
  EXPECT_EQ(b.mf_index(13, 0), 1u);  // 13 = 12·1 + 4·0 + 1
  EXPECT_EQ(b.mf_index(13, 1), 0u);
  EXPECT_EQ(b.mf_index(13, 2), 1u);

  // ξ_l · total = Π_i μ_i(mf_index(l, i)) at points where every membership is distinct and > 0.
  auto ws = b.make_workspace();
  std::vector<double> xi(b.rule_count());
  for (const std::vector<double>& x : {std::vector<double>{0.1, 0.3, 0.2}, {-0.4, -0.2, 0.55}, {0.9, 0.6, -0.3}}) {
    const double total = b.eval(x, xi, ws);
    ASSERT_GT(total, 0.0);
    for (std::size_t r = 0; r < b.rule_count(); ++r) {
      double w = 1.0;
      for (std::size_t i = 0; i < 3; ++i) w *= b.partition(i).mfs()[b.mf_index(r, i)].eval(x[i]);
      ASSERT_GT(w, 0.0);
      expect_rel(xi[r] * total, w, 1e-14, "rule " + std::to_string(r));
    }
  }
}

TEST(FuzzyGridBasis, HandComputedTriangularGrid) {
  // Input 0: L = tri(−1, −1, 1) (left shoulder), R = tri(−1, 1, 1) (right shoulder).
  //   x0 = 0.5: L = (1 − 0.5)/2 = 0.25, R = (0.5 + 1)/2 = 0.75, S0 = 1.
  // Input 1: N = tri(−2, −1, 0), Z = tri(−1, 0, 1), P = tri(−0.5, 0.5, 1.5).
  //   x1 = 0.25: N = 0 (x1 > 0), Z = (1 − 0.25)/1 = 0.75, P = (0.25 + 0.5)/1 = 0.75, S1 = 1.5.
  // Total firing = Σ products = 1 · 1.5 = 1.5. Rules l = 3 a0 + a1:
  //   (L,N) 0, (L,Z) 0.25·0.75/1.5 = 0.125, (L,P) 0.125, (R,N) 0, (R,Z) 0.75·0.75/1.5 = 0.375, (R,P) 0.375.
  const InputPartition in0({tri("L", -1.0, -1.0, 1.0), tri("R", -1.0, 1.0, 1.0)});
  const InputPartition in1({tri("N", -2.0, -1.0, 0.0), tri("Z", -1.0, 0.0, 1.0), tri("P", -0.5, 0.5, 1.5)});
  const GridBasis b({in0, in1});
  auto ws = b.make_workspace();
  std::vector<double> xi(b.rule_count(), -7.0);
  const double x[] = {0.5, 0.25};
  const double total = b.eval(x, xi, ws);
  EXPECT_EQ(total, 1.5);
  const double expected[] = {0.0, 0.125, 0.125, 0.0, 0.375, 0.375};
  for (std::size_t l = 0; l < 6; ++l) EXPECT_EQ(xi[l], expected[l]) << "rule " << l;

  // x = (−1, 0): L = 1, R = 0; N = 0, Z = 1, P = (0 + 0.5)/1 = 0.5; S1 = 1.5, total = 1.5.
  //   ξ(L,Z) = 1/1.5 = 2/3, ξ(L,P) = 0.5/1.5 = 1/3, the rest 0.
  const double x2[] = {-1.0, 0.0};
  EXPECT_EQ(b.eval(x2, xi, ws), 1.5);
  const double expected2[] = {0.0, 2.0 / 3.0, 1.0 / 3.0, 0.0, 0.0, 0.0};
  for (std::size_t l = 0; l < 6; ++l) EXPECT_DOUBLE_EQ(xi[l], expected2[l]) << "rule " << l;
}

TEST(FuzzyGridBasis, PartitionOfUnityAtRandomPoints) {
  const InputPartition p7 = paper_eq46_partition();
  const InputPartition p5 = paper_eq46_partition5();
  const InputPartition ptri({tri("N", -3.0, -3.0, 0.0), tri("Z", -2.0, 0.0, 2.0), tri("P", 0.0, 3.0, 3.0)});
  const std::vector<GridBasis> bases = {
      GridBasis({p7}),     GridBasis({p5}),         GridBasis({p7, p7}),
      GridBasis({p5, p7}), GridBasis({p7, p7, p7}), GridBasis({p5, ptri, p7}),
  };
  std::mt19937_64 rng(20240601);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (const auto& b : bases) {
    auto ws = b.make_workspace();
    std::vector<double> xi(b.rule_count());
    std::vector<double> x(b.inputs());
    for (int n = 0; n < 500; ++n) {
      for (auto& v : x) v = u(rng);
      const double total = b.eval(x, xi, ws);
      ASSERT_GT(total, 0.0);
      expect_rel(total, brute_force_firing(b, x), 1e-13, "total firing");
      double sum = 0.0;
      for (double v : xi) {
        ASSERT_GE(v, 0.0);
        ASSERT_TRUE(std::isfinite(v));
        sum += v;
      }
      ASSERT_NEAR(sum, 1.0, 1e-14) << b.inputs() << " inputs, " << b.rule_count() << " rules";
    }
  }
}

TEST(FuzzyGridBasis, ExtremeInputs) {
  const GridBasis b({paper_eq46_partition(), paper_eq46_partition()});
  auto ws = b.make_workspace();
  std::vector<double> xi(b.rule_count());
  constexpr double kMax = std::numeric_limits<double>::max();
  for (double x0 : {1e308, -1e308, kMax, -kMax, 0.0, 3.0})
    for (double x1 : {1e308, -1e308, kMax, -kMax, 0.0, -3.0}) {
      const double x[] = {x0, x1};
      const double total = b.eval(x, xi, ws);
      EXPECT_TRUE(std::isfinite(total));
      EXPECT_GT(total, 0.0) << x0 << ", " << x1;  // a sigmoid shoulder always fires
      double sum = 0.0;
      for (double v : xi) {
        EXPECT_TRUE(std::isfinite(v));
        EXPECT_GE(v, 0.0);
        EXPECT_LE(v, 1.0);
        sum += v;
      }
      EXPECT_NEAR(sum, 1.0, 1e-14) << x0 << ", " << x1;
    }
  // (+huge, −huge): only (PB, NB) fires, rule 6·7 + 0 = 42.
  const double x[] = {1e308, -1e308};
  EXPECT_EQ(b.eval(x, xi, ws), 1.0);
  for (std::size_t l = 0; l < b.rule_count(); ++l) EXPECT_EQ(xi[l], l == 42 ? 1.0 : 0.0) << l;
}

TEST(FuzzyGridBasis, ZeroFiringReturnsZeroAndZeroXi) {
  // Gaussians only: far from every centre nothing fires.
  const GridBasis b({paper_eq46_partition5(), paper_eq46_partition5()});
  auto ws = b.make_workspace();
  std::vector<double> xi(b.rule_count(), 3.0);
  const double far[] = {40.0, 0.0};  // exp(−(39/0.3)²) = 0
  EXPECT_EQ(b.eval(far, xi, ws), 0.0);
  for (double v : xi) EXPECT_EQ(v, 0.0);

  // Each input fires a little (exp(−400) ≈ 1.9e-174), but the products underflow: still no firing.
  const GridBasis g2({InputPartition({gauss("g", 0.0, 1.0)}), InputPartition({gauss("g", 0.0, 1.0)})});
  auto ws2 = g2.make_workspace();
  std::vector<double> xi2(1, 3.0);
  const double both[] = {20.0, 20.0};
  EXPECT_EQ(g2.eval(both, xi2, ws2), 0.0);
  EXPECT_EQ(xi2[0], 0.0);

  // Threshold 1e-300: exp(−700) ≈ 9.9e-305 counts as no firing, exp(−600) ≈ 2.7e-261 fires.
  const GridBasis g1({InputPartition({gauss("g", 0.0, 1.0), gauss("h", 1.0, 1.0)})});
  auto ws1 = g1.make_workspace();
  std::vector<double> xi1(2, 3.0);
  const double below[] = {-std::sqrt(700.0)};
  EXPECT_EQ(g1.eval(below, xi1, ws1), 0.0);
  EXPECT_EQ(xi1[0], 0.0);
  EXPECT_EQ(xi1[1], 0.0);
  const double above[] = {-std::sqrt(600.0)};
  const double total = g1.eval(above, xi1, ws1);
  const double e0 = std::exp(-600.0), e1 = std::exp(-std::pow(std::sqrt(600.0) + 1.0, 2.0));
  expect_rel(total, e0 + e1, 1e-12, "tiny total firing");
  EXPECT_NEAR(xi1[0] + xi1[1], 1.0, 1e-15);
  EXPECT_GT(xi1[0], 0.99);

  // A NaN input cannot fire either.
  const double nan_in[] = {std::numeric_limits<double>::quiet_NaN(), 0.0};
  std::fill(xi.begin(), xi.end(), 3.0);
  EXPECT_EQ(b.eval(nan_in, xi, ws), 0.0);
  for (double v : xi) EXPECT_EQ(v, 0.0);
}

TEST(FuzzyGridBasis, WorkspaceReuseIsDeterministic) {
  const GridBasis b({paper_eq46_partition(), paper_eq46_partition5(), paper_eq46_partition()});
  auto ws1 = b.make_workspace();
  auto ws2 = b.make_workspace();
  std::vector<double> xa(b.rule_count()), xb(b.rule_count());
  const double p[] = {0.3, -0.7, 1.1};
  const double q[] = {-1.9, 0.05, 0.6};
  const double ta = b.eval(p, xa, ws1);
  (void)b.eval(q, xb, ws1);  // dirty the workspace with another point
  const double tb = b.eval(p, xb, ws1);
  EXPECT_EQ(ta, tb);
  EXPECT_EQ(xa, xb);
  EXPECT_EQ(b.eval(p, xb, ws2), ta);
  EXPECT_EQ(xa, xb);
}

// Two inputs of ≤ 8 vector-path MFs take GridBasis's two-input kernel (src/fuzzy/pair_kernel.hpp)
// on CPUs with AVX-512F; on others the general loop. Either way ξ, ν and the firing must be
// bitwise the definition through the public per-input API: ν_i = eval_normalized(x_i),
// ξ_{p k_1 + q} = ν_0(p) ν_1(q), firing S_0 S_1 (0 and ξ = 0 below 1e-300). Sizes cover
// k_0 + k_1 < 8 (masked stores), a last register of 1..7 rules and exactly 64 rules.
TEST(FuzzyGridBasis, TwoInputPathIsBitwiseThePerInputDefinition) {
  const auto gaussians = [](std::size_t k, double w) {
    std::vector<MembershipFunction> mfs;
    for (std::size_t a = 0; a < k; ++a)
      mfs.push_back(gauss("G", -1.2 + 2.4 * static_cast<double>(a) / static_cast<double>(k > 1 ? k - 1 : 1), w));
    return InputPartition(mfs);
  };
  std::vector<MembershipFunction> eight = paper_eq46_partition().mfs();
  eight.insert(eight.begin() + 3, gauss("ZZ", -0.2, 0.2));
  const std::vector<std::pair<InputPartition, InputPartition>> pairs = {
      {paper_eq46_partition(), paper_eq46_partition()},   // 49
      {paper_eq46_partition(), paper_eq46_partition5()},  // 35
      {paper_eq46_partition5(), gaussians(3, 0.4)},       // 15
      {gaussians(2, 0.5), gaussians(3, 0.3)},             // 6, k0 + k1 < 8
      {gaussians(1, 0.7), gaussians(1, 0.2)},             // 1
      {InputPartition(eight), InputPartition(eight)},     // 64
      {InputPartition(eight), gaussians(6, 0.25)},        // 48
  };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<double> xs = {0.0,
                            1.25,
                            -1.25,
                            40.0,
                            -40.0,
                            1e300,
                            std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN()};
  for (int i = 0; i < 300; ++i) xs.push_back(u(rng));
  for (const auto& [p0, p1] : pairs) {
    const GridBasis b({p0, p1});
    auto ws = b.make_workspace();
    const std::size_t k0 = p0.size(), k1 = p1.size();
    std::vector<double> xi(b.rule_count()), n0(k0), n1(k1);
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double x0 = xs[i], x1 = xs[(7 * i + 3) % xs.size()];
      const double x[] = {x0, x1};
      std::fill(xi.begin(), xi.end(), -1.0);
      const double fired = b.eval(x, xi, ws);
      const double s0 = p0.eval_normalized(x0, n0), s1 = p1.eval_normalized(x1, n1);
      const double total = s0 * s1;
      const std::string at = "k = " + std::to_string(k0) + "x" + std::to_string(k1) + ", x = (" + std::to_string(x0) +
                             ", " + std::to_string(x1) + ")";
      if (!(total >= 1e-300)) {
        EXPECT_EQ(fired, 0.0) << at;
        for (const double v : xi) ASSERT_EQ(v, 0.0) << at;
        continue;
      }
      ASSERT_EQ(fired, total) << at;
      const auto v0 = b.normalized_memberships(ws, 0), v1 = b.normalized_memberships(ws, 1);
      for (std::size_t a = 0; a < k0; ++a) ASSERT_EQ(v0[a], n0[a]) << at << ", nu_0(" << a << ")";
      for (std::size_t a = 0; a < k1; ++a) ASSERT_EQ(v1[a], n1[a]) << at << ", nu_1(" << a << ")";
      for (std::size_t l = 0; l < xi.size(); ++l) ASSERT_EQ(xi[l], n0[l / k1] * n1[l % k1]) << at << ", rule " << l;
    }
  }
}

// ---- cross-check against fuzzylite 6.0 --------------------------------------------------------

namespace {

using pamctl::test_support::MachEpsGuard;
using pamctl::test_support::to_fuzzylite;

/// A Takagi–Sugeno engine with one rule per grid cell, "if s0 is A and s1 is B … then y is C_l",
/// C_l = fl::Constant(θ_l), product conjunction and weighted-average defuzzification.
std::unique_ptr<fl::Engine> make_engine(const std::vector<InputPartition>& parts, const std::vector<double>& theta) {
  auto engine = std::make_unique<fl::Engine>("pamctl_xcheck");
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto* in = new fl::InputVariable("s" + std::to_string(i), -1e6, 1e6);
    in->setLockValueInRange(false);
    for (const auto& mf : parts[i].mfs()) in->addTerm(to_fuzzylite(mf));
    engine->addInputVariable(in);
    k.push_back(parts[i].size());
  }
  auto* out = new fl::OutputVariable("y", -1e6, 1e6);
  out->setLockValueInRange(false);
  out->setLockPreviousValue(false);
  out->setDefaultValue(fl::nan);
  out->setAggregation(fl::null);
  out->setDefuzzifier(new fl::WeightedAverage(fl::WeightedAverage::TakagiSugeno));
  for (std::size_t l = 0; l < theta.size(); ++l) out->addTerm(new fl::Constant("C" + std::to_string(l), theta[l]));
  engine->addOutputVariable(out);

  auto* rules = new fl::RuleBlock("grid");
  rules->setConjunction(new fl::AlgebraicProduct);
  rules->setDisjunction(fl::null);
  rules->setImplication(fl::null);  // Takagi–Sugeno: the weighted average uses the firing degrees
  rules->setActivation(new fl::General);
  engine->addRuleBlock(rules);
  for (std::size_t l = 0; l < theta.size(); ++l) {
    const auto a = digits(l, k);
    std::string text = "if";
    for (std::size_t i = 0; i < a.size(); ++i)
      text += (i ? " and s" : " s") + std::to_string(i) + " is " + parts[i].mfs()[a[i]].name;
    text += " then y is C" + std::to_string(l);
    rules->addRule(fl::Rule::parse(text, engine.get()));
  }
  return engine;
}

void cross_check(const std::vector<InputPartition>& parts, int points, std::uint64_t seed) {
  const MachEpsGuard eps(0.0);
  const GridBasis b(parts);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ut(-5.0, 5.0);
  std::vector<double> theta(b.rule_count());
  for (auto& t : theta) t = ut(rng);
  const auto engine = make_engine(parts, theta);
  std::string status;
  ASSERT_TRUE(engine->isReady(&status)) << status;
  ASSERT_EQ(engine->getRuleBlock(0)->numberOfRules(), b.rule_count());

  auto ws = b.make_workspace();
  std::vector<double> xi(b.rule_count());
  std::vector<double> x(b.inputs());
  std::uniform_real_distribution<double> ux(-2.0, 2.0);
  double worst = 0.0;
  for (int n = 0; n < points; ++n) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = ux(rng);
      engine->getInputVariable(i)->setValue(x[i]);
    }
    engine->process();
    const double y_fl = engine->getOutputVariable(0)->getValue();
    ASSERT_GT(b.eval(x, xi, ws), 0.0);
    double y = 0.0;
    for (std::size_t l = 0; l < xi.size(); ++l) y += theta[l] * xi[l];
    ASSERT_TRUE(std::isfinite(y_fl)) << "fuzzylite gave no output at point " << n;
    EXPECT_NEAR(y, y_fl, 1e-12) << "point " << n << ": x0 = " << x[0];
    worst = std::max(worst, std::abs(y - y_fl));
  }
  std::ostringstream os;
  os << std::scientific << std::setprecision(3) << worst;
  ::testing::Test::RecordProperty("max_abs_difference", os.str());
}

}  // namespace

TEST(FuzzyFuzzylite, TermsMatchMembershipFunctions) {
  const InputPartition p = paper_eq46_partition();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (const auto& mf : p.mfs()) {
    const std::unique_ptr<fl::Term> t(to_fuzzylite(mf));
    for (int n = 0; n < 200; ++n) {
      const double x = u(rng);
      const double ours = mf.eval(x), theirs = t->membership(x);
      EXPECT_NEAR(ours, theirs, 1e-15 + 1e-12 * theirs) << mf.name << "(" << x << ")";
    }
  }
}

TEST(FuzzyFuzzylite, Paper7x7TakagiSugenoMatchesGridBasis) {
  cross_check({paper_eq46_partition(), paper_eq46_partition()}, 400, 46);
}

TEST(FuzzyFuzzylite, ThreeInputGridMatchesGridBasis) {
  cross_check({paper_eq46_partition5(), paper_eq46_partition(), paper_eq46_partition5()}, 200, 30);
}
