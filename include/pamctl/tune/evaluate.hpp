#pragma once
/// @file evaluate.hpp
/// One evaluation of `pamctl tune`: the gains at a point x on every case (in parallel), each
/// case's cost from the objective's terms, then the worst or mean cost and the constraint values.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/tune/tuning_file.hpp"

namespace pamctl::tune {

/// The settings (controller key path → YAML value) of the point x.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> settings_at(const Tuning& t,
                                                                           const std::vector<double>& x);
/// The scenario of case `c` at x (x empty: the base scenario's own gains).
[[nodiscard]] Scenario case_scenario(const Tuning& t, const Case& c, const std::vector<double>& x);

/// One case's run at a point.
struct CaseResult {
  std::string status;  ///< ok | safe state | aborted | error
  std::string reason;
  double cost = 0;  ///< the objective's case cost (0 when the run has no metrics)
  std::vector<double> rmse, max_abs_e;
  double saturated_share = 0;
};
[[nodiscard]] CaseResult run_case(const Tuning& t, const Case& c, const std::vector<double>& x);

/// An evaluation: the cases' results combined.
struct Evaluation {
  std::vector<double> x;
  std::vector<CaseResult> cases;
  double objective = 0;             ///< worst or mean case cost; with a failed case: the failed-case value
  std::vector<double> constraints;  ///< c_k ≤ 0 is met
  [[nodiscard]] bool feasible() const;
};
/// The objective's value for an evaluation in which a case has no metrics (aborted, refused): an
/// explicit, documented value, and such an evaluation also violates no_abort.
inline constexpr double kFailedCaseCost = 1e6;
[[nodiscard]] Evaluation combine(const Tuning& t, std::vector<double> x, std::vector<CaseResult> cases);

/// What runs a batch's (point, case) pairs: result k is run_case(t, t.cases[k % C], points[k / C])
/// for C = t.cases.size(), the results by index (so they do not depend on who ran what). `pamctl`
/// runs them on its threads (case_thread_executor); `pamctl-mpi` hands them out over MPI ranks
/// (apps/pamctl/tune_mpi.cpp). Throws Interrupted when an interrupt left pairs not run.
using CaseExecutor =
    std::function<std::vector<CaseResult>(const Tuning& t, const std::vector<std::vector<double>>& points)>;
/// The pairs on `threads` threads (0: every hardware thread), all of a batch's pairs at once.
[[nodiscard]] CaseExecutor case_thread_executor(unsigned threads);

/// Every (point, case) pair of the batch run by `exec`, combined per point.
[[nodiscard]] std::vector<Evaluation> evaluate(const Tuning& t, const std::vector<std::vector<double>>& points,
                                               const CaseExecutor& exec);
/// The same on `threads` threads (0: every hardware thread).
[[nodiscard]] std::vector<Evaluation> evaluate(const Tuning& t, const std::vector<std::vector<double>>& points,
                                               unsigned threads);

}  // namespace pamctl::tune
