#pragma once
/// @file tune_internal.hpp
/// The seam between `pamctl tune`'s driver (tune_run.cpp) and the optimiser backends
/// (optimizer_nlopt.cpp, optimizer_pagmo.cpp): a backend sees the unit cube, a batch evaluator
/// and the budget hints, never a scenario. Adding a backend: its own file and one row in
/// backends.cpp's table.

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

}  // namespace pamctl::tune::detail
