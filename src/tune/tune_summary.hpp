#pragma once
/// @file tune_summary.hpp
/// A finished tuning's outputs: history.csv, summary.md (default vs tuned on the cases and the
/// held-out cases), tuned.yaml and the convergence figure. Internal to `pamctl tune`.

#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/tune/evaluate.hpp"
#include "pamctl/tune/tune_run.hpp"

namespace pamctl::tune::detail {

inline constexpr const char* kHistory = "history.csv";

/// A number for summary.md and the progress line (4 significant digits, "—" when not finite).
std::string cell(double v);

/// Writes history.csv, summary.md, tuned.yaml (when a feasible point was found) and figures/
/// into `dir` (the default and tuned gains re-run on `exec`); fills rep.found, best, best_x and
/// tables.
void write_complete(const Tuning& t, const std::vector<Evaluation>& evals, const std::string& stop,
                    const std::filesystem::path& dir, const TuneOptions& opt, const CaseExecutor& exec,
                    TuneReport& rep);

}  // namespace pamctl::tune::detail
