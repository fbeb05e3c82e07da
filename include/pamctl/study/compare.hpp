#pragma once
/// @file compare.hpp
/// One scenario, several controllers: every metric per controller in one table (markdown and
/// CSV), each run's files in its own folder, and overlay plots.

#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/report/plot.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {

struct CompareEntry {
  std::string controller;
  RunOutcome outcome;
};

struct CompareResult {
  std::vector<CompareEntry> entries;
  std::string table_markdown;
  std::string table_csv;
  [[nodiscard]] bool any_aborted() const noexcept;
};

/// Runs `s` with each controller type (Scenario::controllers entries or defaults).
CompareResult compare_controllers(const Scenario& s, const std::vector<std::string>& controllers);

/// Runs and writes DIR/{comparison.md, comparison.csv, <controller>/..., plots/*.png}
/// (staged, moved into place when complete).
CompareResult run_compare(const Scenario& s, const std::vector<std::string>& controllers,
                          const std::filesystem::path& dir, const RunOptions& opt);

/// The overlay figures of run_compare as a gnuplot script: for every joint of the arm, tracking
/// (desired dashed black), error and the plant's input (torque [N m] or valve voltage [V]), one
/// curve per controller that completed, in overlay_style order, fault runs' safe-state times
/// marked. Empty when every run aborted. Reads the logs of `res`, writes nothing.
PlotScript overlay_plot_script(const CompareResult& res, const Scenario& s, const std::filesystem::path& dir, bool svg);

/// Splits "a,b,c" and checks every name against controller_types() (InputError otherwise).
std::vector<std::string> parse_controller_list(const std::string& list);

}  // namespace pamctl
