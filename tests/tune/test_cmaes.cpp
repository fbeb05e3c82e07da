// pamctl's own CMA-ES (backend `cmaes`, src/tune/optimizer_cmaes.cpp) through the backends' seam
// with synthetic batches: convergence on known functions in the unit cube (the optimum inside and
// on the boundary), the batch sizes it asks for (a whole generation each), determinism by seed,
// and the tuning file's population check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "../src/tune/tune_internal.hpp"
#include "pamctl/error.hpp"
#include "pamctl/tune/tuning.hpp"
#include "support/files.hpp"

using namespace pamctl::tune;
using pamctl::InputError;

namespace {

using Fn = std::function<double(const std::vector<double>&)>;

// One run of `cmaes` on f (no constraints): every point asked for, the batches' sizes, the stop.
struct Trace {
  std::vector<std::vector<double>> points;
  std::vector<std::size_t> batches;
  std::string stop;  ///< empty: the budget ended it
  double best = INFINITY;
  std::vector<double> best_x;
};

Trace run(const Fn& f, std::size_t dim, std::size_t budget, std::uint64_t seed = 1, std::size_t population = 0,
          std::vector<double> x0 = {}) {
  Trace tr;
  detail::Problem p;
  p.dim = dim;
  p.x0 = x0.empty() ? std::vector<double>(dim, 0.5) : x0;
  p.seed = seed;
  p.max_evaluations = budget;
  p.population = population;
  p.batch = [&](const std::vector<std::vector<double>>& pts) {
    if (tr.points.size() >= budget) throw detail::BudgetSpent{};
    tr.batches.push_back(pts.size());
    std::vector<detail::PointValue> out;
    for (const auto& x : pts) {
      tr.points.push_back(x);
      const double v = f(x);
      if (v < tr.best) {
        tr.best = v;
        tr.best_x = x;
      }
      out.push_back({v, {}});
    }
    return out;
  };
  try {
    tr.stop = detail::run_backend("cmaes", p);
  } catch (const detail::BudgetSpent&) {
  }
  return tr;
}

double sphere(const std::vector<double>& x) {
  static const double c[] = {0.3, 0.7, 0.5, 0.2, 0.9, 0.4};
  double s = 0;
  for (std::size_t i = 0; i < x.size(); ++i) s += (x[i] - c[i]) * (x[i] - c[i]);
  return s;
}

// Rosenbrock on z = 4x − 2 ∈ [−2, 2]ⁿ: the optimum z = 1 is x = 0.75, f = 0.
double rosenbrock(const std::vector<double>& x) {
  double s = 0;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    const double z = 4 * x[i] - 2, z1 = 4 * x[i + 1] - 2;
    s += 100 * (z1 - z * z) * (z1 - z * z) + (1 - z) * (1 - z);
  }
  return s;
}

}  // namespace

TEST(Cmaes, ConvergesOnTheSphereToItsOwnTolerance) {
  const Trace tr = run(sphere, 4, 5000);
  EXPECT_LT(tr.best, 1e-12);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(tr.best_x[i], std::vector<double>({0.3, 0.7, 0.5, 0.2})[i], 1e-6);
  // It stops at its tolerances, well before the budget.
  EXPECT_EQ(tr.stop.rfind("converged (cmaes:", 0), 0u) << tr.stop;
  EXPECT_LT(tr.points.size(), 5000u);
}

TEST(Cmaes, FindsRosenbrocksValleyFloor) {
  const Trace tr = run(rosenbrock, 3, 20000, 3);
  EXPECT_LT(tr.best, 1e-8);
  for (const double xi : tr.best_x) EXPECT_NEAR(xi, 0.75, 1e-4);
}

TEST(Cmaes, AnOptimumOnTheBoundaryAndEveryPointInTheCube) {
  // Σ (x_i + 0.5)²: the optimum is the corner x = 0, outside which half of every sample falls.
  const Fn corner = [](const std::vector<double>& x) {
    double s = 0;
    for (const double xi : x) s += (xi + 0.5) * (xi + 0.5);
    return s;
  };
  const Trace tr = run(corner, 3, 3000, 2);
  for (const auto& x : tr.points)
    for (const double xi : x) {
      ASSERT_GE(xi, 0.0);
      ASSERT_LE(xi, 1.0);
    }
  EXPECT_NEAR(tr.best, 0.75, 1e-8);  // the objective tolerance: values flat within 1e-9
  for (const double xi : tr.best_x) EXPECT_LT(xi, 1e-6);
}

TEST(Cmaes, AsksForAWholeGenerationPerBatch) {
  // The default λ = max(5, 4 + ⌊3 ln n⌋): 5 for n = 1, 7 for n = 3, 8 for n = 4, 10 for n = 10;
  // the population when given. The first generation is the start point and λ − 1 uniform points.
  for (const auto& [n, pop, lambda] : std::vector<std::tuple<std::size_t, std::size_t, std::size_t>>{
           {1, 0, 5}, {3, 0, 7}, {4, 0, 8}, {10, 0, 10}, {4, 12, 12}, {2, 2, 2}}) {
    SCOPED_TRACE("n " + std::to_string(n) + ", population " + std::to_string(pop));
    const Trace tr = run(rosenbrock, n, 200, 1, pop, std::vector<double>(n, 0.1));
    ASSERT_FALSE(tr.batches.empty());
    for (const std::size_t b : tr.batches) EXPECT_EQ(b, lambda);
    EXPECT_EQ(tr.points.front(), std::vector<double>(n, 0.1));
  }
}

TEST(Cmaes, SameSeedSamePointsAnotherSeedOthers) {
  const Trace a = run(rosenbrock, 4, 400, 11), b = run(rosenbrock, 4, 400, 11), c = run(rosenbrock, 4, 400, 12);
  EXPECT_EQ(a.points, b.points);  // bit for bit
  EXPECT_NE(a.points, c.points);
  EXPECT_EQ(a.points.size(), 400u);
}

TEST(Cmaes, InfeasiblePointsArePenalisedNotStopping) {
  // Feasible only where x0 ≥ 0.6: the death penalty ranks every infeasible point above every
  // feasible one; a generation that is all infeasible is a plateau, not convergence.
  detail::Problem p;
  p.dim = 2;
  p.constraints = 1;
  p.x0 = {0.0, 0.0};
  p.seed = 4;
  std::size_t used = 0;
  double best = INFINITY;
  std::vector<double> best_x;
  p.batch = [&](const std::vector<std::vector<double>>& pts) {
    if (used >= 2000) throw detail::BudgetSpent{};
    std::vector<detail::PointValue> out;
    for (const auto& x : pts) {
      ++used;
      const double f = (x[0] - 0.2) * (x[0] - 0.2) + (x[1] - 0.5) * (x[1] - 0.5), c = 0.6 - x[0];
      if (c <= 0 && f < best) {
        best = f;
        best_x = x;
      }
      out.push_back({f, {c}});
    }
    return out;
  };
  try {
    (void)detail::run_backend("cmaes", p);
  } catch (const detail::BudgetSpent&) {
  }
  ASSERT_FALSE(best_x.empty());
  EXPECT_NEAR(best_x[0], 0.6, 1e-3);
  EXPECT_NEAR(best_x[1], 0.5, 1e-3);
  EXPECT_EQ(detail::penalised({0.5, {1.0}}), 2e12);
  EXPECT_EQ(detail::penalised({0.5, {-1.0}}), 0.5);
}

TEST(Cmaes, ThePopulationKeyIsCheckedForTheAlgorithm) {
  const std::string smoke = pamctl::test::slurp(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/tuning/smoke.yaml");
  const auto error_of = [&](const std::string& algo, const std::string& population) {
    std::string s = smoke;
    s.replace(s.find("algorithm: nlopt:LN_BOBYQA"), 26, "algorithm: " + algo + "\npopulation: " + population);
    try {
      (void)parse_tuning(s, "bad.yaml", std::string(PAMCTL_SOURCE_DIR) + "/scenarios/tuning");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string one = error_of("cmaes", "1");
  EXPECT_NE(one.find("bad.yaml"), std::string::npos) << one;
  EXPECT_NE(one.find("population"), std::string::npos) << one;
  EXPECT_NE(one.find("0 (the default) or at least 2 for algorithm cmaes (got 1)"), std::string::npos) << one;
  EXPECT_NE(error_of("pagmo:cmaes", "4").find("at least 5 for algorithm pagmo:cmaes (got 4)"), std::string::npos);
  EXPECT_EQ(error_of("cmaes", "2"), "(accepted)");
  EXPECT_EQ(error_of("cmaes", "0"), "(accepted)");
  EXPECT_EQ(error_of("nlopt:GN_ISRES", "1"), "(accepted)");
  EXPECT_NE(error_of("cmaes:x", "0").find("expected one of nlopt:LN_BOBYQA, "), std::string::npos);
  EXPECT_NE(error_of("cmaes:x", "0").find("did you mean 'cmaes'?"), std::string::npos);
}
