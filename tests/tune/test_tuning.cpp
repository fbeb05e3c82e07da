// pamctl tune (issue 20): the optimiser backends on a known problem, a one-gain tuning against
// a brute-force sweep of the same objective, determinism, resume, bad files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../src/tune/tune_internal.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/tune/tuning.hpp"
#include "support/files.hpp"

using namespace pamctl;
using namespace pamctl::tune;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = PAMCTL_SOURCE_DIR;
const fs::path kSmoke = kSource / "scenarios/tuning/smoke.yaml";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-test-tuning-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using pamctl::test::slurp;

// An algorithm's name as a folder name ("pagmo:cmaes" → "pagmo-cmaes").
std::string slug(std::string algo) {
  std::replace(algo.begin(), algo.end(), ':', '-');
  return algo;
}

// The smoke file with some lines replaced (base made absolute: the text is parsed from memory).
std::string smoke_with(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string s = slurp(kSmoke);
  const std::string base = "base: ../paper-steps.yaml";
  s.replace(s.find(base), base.size(), "base: " + (kSource / "scenarios/paper-steps.yaml").string());
  for (const auto& [from, to] : edits) {
    const auto at = s.find(from);
    if (at == std::string::npos) throw std::logic_error("smoke.yaml has no '" + from + "'");
    s.replace(at, from.size(), to);
  }
  return s;
}

Tuning smoke(const std::vector<std::pair<std::string, std::string>>& edits = {}) {
  return parse_tuning(smoke_with(edits), "smoke.yaml", kSource / "scenarios/tuning");
}

TuneOptions options(const fs::path& out) {
  TuneOptions o;
  o.out = out;
  o.plots = false;
  o.threads = 2;
  return o;
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_tuning(text, "bad.yaml", kSource / "scenarios/tuning");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

// The backends through the driver's seam on a known constrained problem: minimise
// (x0 − 0.3)² + (x1 − 0.8)² + 0.5 (x2 − 0.5)² subject to x0 + x1 ≤ 0.9 (active: the optimum is
// the projection (0.2, 0.7, 0.5), objective 0.02).
TEST(Tuning, EveryAlgorithmFindsTheOptimumOfAKnownProblem) {
  for (const auto& [name, what] : algorithms()) {
    SCOPED_TRACE(name);
    detail::Problem p;
    p.dim = 3;
    p.constraints = 1;
    p.x0 = {0.1, 0.1, 0.1};
    p.seed = 7;
    const bool global = name.find(":GN_") != std::string::npos || name.rfind("pagmo:", 0) == 0 || name == "cmaes";
    p.max_evaluations = global ? 6000 : 2000;
    std::size_t evaluations = 0;
    double best = INFINITY;
    std::vector<double> best_x;
    p.batch = [&](const std::vector<std::vector<double>>& pts) {
      if (evaluations >= p.max_evaluations) throw detail::BudgetSpent{};
      std::vector<detail::PointValue> out;
      for (const auto& x : pts) {
        ++evaluations;
        const double f = std::pow(x[0] - 0.3, 2) + std::pow(x[1] - 0.8, 2) + 0.5 * std::pow(x[2] - 0.5, 2);
        const double c = x[0] + x[1] - 0.9;
        if (c <= 0 && f < best) {
          best = f;
          best_x = x;
        }
        out.push_back({f, {c}});
      }
      return out;
    };
    try {
      (void)detail::run_backend(name, p);
    } catch (const detail::BudgetSpent&) {
    }
    ASSERT_FALSE(best_x.empty()) << "no feasible point";
    const double tol = global ? 0.03 : 0.01;
    EXPECT_NEAR(best_x[0], 0.2, tol);
    EXPECT_NEAR(best_x[1], 0.7, tol);
    EXPECT_NEAR(best_x[2], 0.5, 2 * tol);
    EXPECT_NEAR(best, 0.02, global ? 2e-3 : 2e-4);
    EXPECT_LE(evaluations, p.max_evaluations);
  }
}

// A real one-gain tuning (the STA's surface slope on the smoke cases): each family's optimum is
// within 5 % of the best of a 121-point sweep of the same objective. (The objective is rugged in
// λ, as sliding-mode costs are: chattering makes it jump by a few per cent
// between neighbouring gains, so a budget of 100 need not find the sweep's narrowest dip.)
TEST(Tuning, OneGainTuningMatchesABruteForceSweep) {
  const std::vector<std::pair<std::string, std::string>> one = {{"  - {key: k1, min: 1, max: 100, scale: log}\n", ""}};
  Tuning t = smoke(one);
  ASSERT_EQ(t.variables.size(), 1u);
  std::vector<std::vector<double>> grid;
  for (int i = 0; i <= 120; ++i) grid.push_back({i / 120.0});
  double sweep = INFINITY;
  for (const auto& e : evaluate(t, grid, 2))
    if (e.feasible()) sweep = std::min(sweep, e.objective);
  for (const std::string algo : {"nlopt:LN_BOBYQA", "nlopt:GN_CRS2_LM", "pagmo:cmaes", "cmaes"}) {
    SCOPED_TRACE(algo);
    Tuning ta =
        smoke({one[0], {"algorithm: nlopt:LN_BOBYQA", "algorithm: " + algo}, {"evaluations: 30", "evaluations: 100"}});
    const fs::path d = scratch("sweep-" + slug(algo));
    const TuneReport r = run_tuning(ta, options(d / "out"));
    ASSERT_TRUE(r.complete);
    ASSERT_TRUE(r.found);
    EXPECT_LE(r.best, sweep * 1.05) << "sweep minimum " << sweep;
    EXPECT_TRUE(fs::exists(d / "out/tuned.yaml"));
  }
}

TEST(Tuning, TunedResultBeatsTheDefaultAndRunsAsAScenario) {
  const fs::path d = scratch("smoke");
  const Tuning t = load_tuning(kSmoke);
  const TuneReport r = run_tuning(t, options(d / "out"));
  ASSERT_TRUE(r.complete && r.found);
  EXPECT_EQ(r.evaluations, 30u);
  // Evaluation 0 is the default (BOBYQA starts there): the tuned objective is below it.
  const std::string hist = slurp(d / "out/history.csv");
  std::istringstream h(hist);
  std::string header, first;
  std::getline(h, header);
  std::getline(h, first);
  EXPECT_EQ(std::count(hist.begin(), hist.end(), '\n'), 31);
  const std::vector<double> x0 = {t.variables[0].unit(2.0), t.variables[1].unit(10.0)};
  const auto def = evaluate(t, {x0}, 2).at(0);
  EXPECT_LT(r.best, 0.5 * def.objective);
  // tuned.yaml reads back as a scenario with the tuned gains and keeps its provenance.
  const Scenario s = load_scenario(d / "out/tuned.yaml");
  EXPECT_NE(s.effective_yaml.find("provenance:"), std::string::npos);
  EXPECT_NE(s.effective_yaml.find("algorithm: nlopt:LN_BOBYQA"), std::string::npos);
  const std::string summary = slurp(d / "out/summary.md");
  EXPECT_NE(summary.find("On the held-out cases"), std::string::npos);
  EXPECT_NE(summary.find("| light |"), std::string::npos);
}

TEST(Tuning, SameSeedSameTunedYaml) {
  for (const std::string algo : {"pagmo:cmaes", "cmaes"}) {
    SCOPED_TRACE(algo);
    const fs::path d = scratch("seed-" + slug(algo));
    const Tuning t = smoke({{"algorithm: nlopt:LN_BOBYQA", "algorithm: " + algo}, {"seed: 1", "seed: 5"}});
    (void)run_tuning(t, options(d / "a"));
    (void)run_tuning(t, options(d / "b"));
    EXPECT_EQ(slurp(d / "a/tuned.yaml"), slurp(d / "b/tuned.yaml"));
    EXPECT_EQ(slurp(d / "a/history.csv"), slurp(d / "b/history.csv"));
    // Another seed explores other points.
    const Tuning t2 = smoke({{"algorithm: nlopt:LN_BOBYQA", "algorithm: " + algo}, {"seed: 1", "seed: 6"}});
    (void)run_tuning(t2, options(d / "c"));
    EXPECT_NE(slurp(d / "a/history.csv"), slurp(d / "c/history.csv"));
  }
}

TEST(Tuning, ResumeEqualsAnUninterruptedRun) {
  for (const std::string algo : {"nlopt:LN_BOBYQA", "pagmo:pso", "cmaes"}) {
    SCOPED_TRACE(algo);
    const fs::path d = scratch("resume-" + slug(algo));
    const Tuning t = smoke({{"algorithm: nlopt:LN_BOBYQA", "algorithm: " + algo}});
    (void)run_tuning(t, options(d / "straight"));

    TuneOptions cut = options(d / "cut");
    cut.on_evaluation = [](std::size_t done) {
      if (done == 13) request_interrupt();  // Ctrl-C after 13 evaluations
    };
    const TuneReport part = run_tuning(t, cut);
    clear_interrupt();
    EXPECT_FALSE(part.complete);
    EXPECT_GE(part.evaluations, 13u);
    EXPECT_LT(part.evaluations, 30u);
    EXPECT_FALSE(fs::exists(d / "cut/tuned.yaml"));
    EXPECT_TRUE(fs::exists(d / "cut/journal.csv"));
    // Not replaced without --resume; continued with it.
    EXPECT_THROW((void)run_tuning(t, options(d / "cut")), InputError);
    TuneOptions ro = options(d / "cut");
    ro.resume = true;
    const TuneReport rest = run_tuning(t, ro);
    EXPECT_TRUE(rest.complete);
    EXPECT_EQ(rest.replayed, part.evaluations);
    EXPECT_EQ(slurp(d / "cut/tuned.yaml"), slurp(d / "straight/tuned.yaml"));
    EXPECT_EQ(slurp(d / "cut/history.csv"), slurp(d / "straight/history.csv"));
    // Another tuning cannot resume it.
    const fs::path d2 = scratch("resume-other-" + slug(algo));
    cut.out = d2 / "cut";
    (void)run_tuning(t, cut);
    clear_interrupt();
    TuneOptions other = options(d2 / "cut");
    other.resume = true;
    EXPECT_THROW((void)run_tuning(smoke({{"seed: 1", "seed: 2"}}), other), InputError);
  }
}

TEST(Tuning, ConstraintsAreConstraintsNotPenalties) {
  // Every point saturates more than 0 % of the time: nothing is feasible, and nothing is reported.
  const fs::path d = scratch("infeasible");
  const Tuning t = smoke({{"constraints: {no_abort: true, no_safe_state: true}",
                           "constraints: {no_abort: true, no_safe_state: true, max_saturated_share: 0}"},
                          {"base: ", "set: {actuator.torque_limit: 1}\nbase: "}});
  ASSERT_EQ(t.constraint_count(), 3u);
  const TuneReport r = run_tuning(t, options(d / "out"));
  EXPECT_TRUE(r.complete);
  EXPECT_FALSE(r.found);
  EXPECT_FALSE(fs::exists(d / "out/tuned.yaml"));
  EXPECT_NE(slurp(d / "out/summary.md").find("No evaluation met every constraint"), std::string::npos);
}

TEST(Tuning, BadFilesAreRefusedNamingTheKey) {
  const auto bad = [](const std::vector<std::pair<std::string, std::string>>& edits, const std::string& expect) {
    const std::string msg = error_of(smoke_with(edits));
    EXPECT_NE(msg.find(expect), std::string::npos) << msg;
  };
  // A key that is not a numeric parameter of the controller: named, with the allowed keys.
  bad({{"key: k1,", "key: k9,"}}, "bad.yaml:10: key 'parameters[1].key': 'k9' is not a numeric parameter of sta");
  bad({{"key: k1,", "key: k9,"}}, "allowed: lambda, A, k1, k2, v_max, estimate.P1");
  bad({{"key: k1,", "key: estimate.gravity,"}}, "is not a numeric parameter of sta");
  // Bounds outside the parameter's range.
  bad({{"{key: k1, min: 1,", "{key: k1, min: -1,"}, {"scale: log}\ncases", "scale: linear}\ncases"}},
      "the bound -1 is refused by sta");
  bad({{"{key: k1, min: 1,", "{key: k1, min: 0,"}}, "scale: log needs min > 0");
  bad({{"min: 1, max: 100", "min: 100, max: 1"}}, "min < max");
  // An empty case list, a case the scenario refuses, a case that sets the controller.
  bad({{"cases:\n  - {name: nominal, set: {simulation.duration: 4}}\n  - {name: heavy, set: {simulation.duration: 4, "
        "plant.P2: 3.6}}\n",
        "cases: []\n"}},
      "key 'cases': expected a non-empty list");
  bad({{"plant.P2: 3.6", "plant.P9: 3.6"}}, "case 'heavy' is refused by the scenario");
  bad({{"plant.P2: 3.6", "controller.k1: 3"}}, "not the controller being tuned");
  bad({{"name: light", "name: heavy"}}, "case name 'heavy' is used twice");
  bad({{"{simulation.duration: 4, plant.P2: 3.6}", "{[a, b]: 1}"}}, "cases[1].set: a key is a scenario key path");
  bad({{"{key: k1, min: 1, max: 100,", "{key: k1, min: 5e-324, max: 1e308,"}}, "overflows");
  // Objective, algorithm, controller, budget.
  bad({{"metric: rmse", "metric: rmsd"}}, "rmse, max_abs_e, iae, tv, energy");
  bad({{"algorithm: nlopt:LN_BOBYQA", "algorithm: nlopt:LN_NELDERMEAD"}}, "pagmo:cmaes");
  bad({{"algorithm: nlopt:LN_BOBYQA", "algorithm: nlopt:LN_NELDERMEAD"}}, ", cmaes, ");
  bad({{"controller: sta", "controller: lqr"}}, "allowed: smc");
  bad({{"evaluations: 30", "evaluations: 0"}}, "budget.evaluations");
}
