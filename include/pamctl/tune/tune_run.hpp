#pragma once
/// @file tune_run.hpp
/// `pamctl tune`'s driver: the optimiser on the unit cube, every evaluation journaled so that an
/// interrupted tuning resumes to the same result, and the outputs (tuned.yaml, history.csv,
/// summary.md, figures/).

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pamctl/tune/evaluate.hpp"
#include "pamctl/tune/tuning_file.hpp"

namespace pamctl {

class Progress;

namespace tune {

struct TuneOptions {
  std::filesystem::path out;
  bool force = false, resume = false, plots = true;
  unsigned threads = 0;  ///< the executor's threads when `executor` is empty (0: every hardware thread)
  /// What runs each batch's (point, case) pairs, a whole generation at once (empty: this
  /// process's `threads`; pamctl-mpi: MPI ranks). The results do not depend on it.
  CaseExecutor executor;
  Progress* progress = nullptr;
  /// Called after each evaluation with the count so far (tests: an interrupt at a chosen point).
  std::function<void(std::size_t)> on_evaluation;
};

struct TuneReport {
  std::size_t evaluations = 0, replayed = 0;  ///< replayed: read back from the journal (resume)
  bool complete = false;                      ///< false: interrupted (a resumable result)
  bool found = false;                         ///< a feasible point was found
  double best = 0;
  std::vector<double> best_x;
  std::string stop_reason;
  double wall_s = 0;
  std::string tables;  ///< summary.md's tables (Markdown): the tuned parameters, default vs tuned per case
};

/// Runs the tuning and writes `out` (tuned.yaml, history.csv, summary.md, figures/); an interrupt
/// leaves a result that `resume` continues to the same tuned.yaml.
TuneReport run_tuning(const Tuning& t, const TuneOptions& opt);

}  // namespace tune
}  // namespace pamctl
