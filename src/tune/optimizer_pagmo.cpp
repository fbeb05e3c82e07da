/// @file optimizer_pagmo.cpp
/// pagmo2 backend of `pamctl tune` (Debian libpagmo-dev 2.18, built with Eigen, so CMA-ES is
/// there): CMA-ES and the generational PSO on the unit cube, one generation per evolve() with the
/// algorithm's memory on, until the driver's budget is spent.
///
/// Constraints: CMA-ES and PSO take none, so an infeasible point's fitness is Kuri's death
/// penalty (tune_internal.hpp: penalised(); not pagmo's unconstrain, so that the generation can
/// still be evaluated in one batch). The driver reports the best feasible evaluation, never a
/// penalised one. Parallel: the PSO evaluates a whole generation at once (a pagmo batch fitness
/// evaluator that calls the driver's batch); pagmo's CMA-ES evaluates its offspring one by one
/// (2.18 has no batch evaluation for it), so there only the cases of one evaluation run in
/// parallel: backend `cmaes` (optimizer_cmaes.cpp) is the CMA-ES that batches its generations.

#include <algorithm>
#include <cmath>
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/pso_gen.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <random>
#include <stdexcept>

#include "tune_internal.hpp"

namespace pamctl::tune::detail {

namespace {

double fitness_of(const PointValue& v) { return penalised(v); }

struct Udp {
  const Problem* p = nullptr;
  [[nodiscard]] pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    return {fitness_of(p->batch({x}).at(0))};
  }
  [[nodiscard]] std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(p->dim, 0.0), pagmo::vector_double(p->dim, 1.0)};
  }
  [[nodiscard]] std::string get_name() const { return "pamctl tuning"; }
};

// pagmo's batch fitness evaluation through the driver's parallel batch.
struct Batch {
  const Problem* p = nullptr;
  pagmo::vector_double operator()(const pagmo::problem&, const pagmo::vector_double& dvs) const {
    std::vector<std::vector<double>> points;
    for (std::size_t i = 0; i < dvs.size(); i += p->dim)
      points.emplace_back(dvs.begin() + static_cast<long>(i), dvs.begin() + static_cast<long>(i + p->dim));
    pagmo::vector_double f;
    for (const auto& v : p->batch(points)) f.push_back(fitness_of(v));
    return f;
  }
  [[nodiscard]] std::string get_name() const { return "pamctl threads"; }
};

}  // namespace

std::string run_pagmo(const std::string& name, const Problem& p) {
  if (name != "cmaes" && name != "pso") throw std::invalid_argument("pagmo: unknown algorithm " + name);
  const auto seed = static_cast<unsigned>(p.seed);
  const std::size_t np =
      p.population > 0 ? p.population
      : name == "cmaes"
          ? std::max<std::size_t>(5, 4 + static_cast<std::size_t>(3.0 * std::log(static_cast<double>(p.dim))))
          : 12;
  pagmo::problem prob{Udp{&p}};
  // The first generation: the base's gains and np − 1 uniform points, evaluated as one batch.
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<double>> first{p.x0};
  while (first.size() < np) {
    std::vector<double> x(p.dim);
    for (double& xi : x) xi = u(rng);
    first.push_back(std::move(x));
  }
  const std::vector<PointValue> values = p.batch(first);
  pagmo::population pop(prob, 0u, seed);
  for (std::size_t i = 0; i < first.size(); ++i) pop.push_back(first[i], {fitness_of(values[i])});

  pagmo::algorithm algo;
  if (name == "cmaes") {
    algo = pagmo::algorithm(pagmo::cmaes(1u, -1, -1, -1, -1, 0.3, 1e-9, 1e-9, true, true, seed));
  } else {
    pagmo::pso_gen pso(1u, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, true, seed);
    pso.set_bfe(pagmo::bfe{Batch{&p}});
    algo = pagmo::algorithm(pso);
  }
  // The driver's budget (BudgetSpent) ends it; a generation that evaluates nothing is the
  // algorithm's own stop (CMA-ES: step and objective tolerances met).
  for (;;) {
    const auto before = pop.get_problem().get_fevals();
    pop = algo.evolve(pop);
    if (pop.get_problem().get_fevals() == before) return "converged (" + name + ": tolerances met)";
  }
}

}  // namespace pamctl::tune::detail
