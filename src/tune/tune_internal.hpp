#pragma once
/// @file tune_internal.hpp
/// The seam between `pamctl tune`'s driver (tune_run.cpp) and the optimiser backends
/// (optimizer_nlopt.cpp, optimizer_pagmo.cpp, optimizer_cmaes.cpp): a backend sees the unit cube,
/// a batch evaluator and the budget hints, never a scenario. Adding a backend: its own file and
/// one row in backends.cpp's table. A population method asks for a whole generation per batch:
/// the driver evaluates its points × cases on the executor's threads (or MPI ranks) at once.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pamctl::tune::detail {

/// Objective and constraints (c_k ≤ 0 met) of one point.
struct PointValue {
  double objective = 0;
  std::vector<double> constraints;
};

/// Kuri's death penalty for the methods without constraints (CMA-ES, PSO): an infeasible point's
/// fitness is kInfeasible (1 + v/m) for v of m constraints violated, above every feasible
/// objective.
inline constexpr double kInfeasible = 1e12;
inline double penalised(const PointValue& v) {
  std::size_t violated = 0;
  for (const double c : v.constraints) violated += c > 0.0 ? 1 : 0;
  if (violated == 0) return v.objective;
  return kInfeasible * (1.0 + static_cast<double>(violated) / static_cast<double>(v.constraints.size()));
}

/// Thrown by Problem::batch when the budget is spent (or the run was interrupted): the backend
/// lets it pass, the driver catches it.
struct BudgetSpent {};

struct Problem {
  std::size_t dim = 0, constraints = 0;
  std::vector<double> x0;  ///< start (the base's gains), in [0, 1]^dim
  std::uint64_t seed = 1;
  std::size_t max_evaluations = 100;
  std::size_t population = 0;  ///< 0: the backend's default
  /// Evaluates points in [0, 1]^dim (all at once, in parallel); throws BudgetSpent.
  std::function<std::vector<PointValue>(const std::vector<std::vector<double>>&)> batch;
};

/// Runs the backend of `algorithm` ("nlopt:LN_BOBYQA", a row of backends.cpp). Returns why it
/// stopped.
std::string run_backend(const std::string& algorithm, const Problem& p);
/// `algorithm` without its "nlopt:" prefix (LN_BOBYQA, …). Returns why it stopped.
std::string run_nlopt(const std::string& algorithm, const Problem& p);
/// `algorithm` without its "pagmo:" prefix (cmaes, pso). Returns why it stopped.
std::string run_pagmo(const std::string& algorithm, const Problem& p);
/// pamctl's own CMA-ES ("cmaes", optimizer_cmaes.cpp), a generation per batch. Returns why it stopped.
std::string run_cmaes(const std::string& algorithm, const Problem& p);
/// The CMA-ES's λ: p.population, or max(5, 4 + ⌊3 ln n⌋) when that is 0.
std::size_t cmaes_population(const Problem& p);

}  // namespace pamctl::tune::detail
