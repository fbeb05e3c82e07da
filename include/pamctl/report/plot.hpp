#pragma once
/// @file plot.hpp
/// Figures by gnuplot (computing and plotting apart: these functions read written logs).

#include <filesystem>
#include <string>
#include <vector>

namespace pamctl {

struct RunPlotSpec {
  std::filesystem::path csv;      ///< log written by SignalLog::write_csv
  std::filesystem::path out_dir;  ///< PNG (and SVG) files go here
  std::string title;              ///< e.g. "SMC, paper-steps"
  std::size_t dof = 2;
  std::string input = "tau";  ///< input signal prefix in the log
  std::string input_label = "torque {/Symbol t} [N m]";
  bool svg = false;  ///< also write SVG copies
};

/// Writes, per joint j: tracking_j, error_j, control_j, surface_j (.png, optionally .svg),
/// each titled, with units and legends (dashed = desired, solid = actual). Returns the paths
/// written. Throws std::runtime_error when gnuplot is missing or fails.
std::vector<std::filesystem::path> plot_run(const RunPlotSpec& spec);

/// Runs gnuplot on a script; throws std::runtime_error with gnuplot's stderr on failure.
void run_gnuplot(const std::string& script, const std::filesystem::path& work_dir);

/// True when a gnuplot executable is on PATH.
bool gnuplot_available();

}  // namespace pamctl
