#pragma once
/// @file plot.hpp
/// Figures by gnuplot (computing and plotting apart: these functions read written logs).

#include <filesystem>
#include <functional>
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

/// Figure 8: the membership functions of a partition, from a CSV with columns s, <mf names>.
std::vector<std::filesystem::path> plot_membership(const std::filesystem::path& csv,
                                                   const std::filesystem::path& out_dir,
                                                   const std::vector<std::string>& names, const std::string& title,
                                                   const std::string& stem, bool svg);

/// Adapted estimates over the (s1, s2) plane, from a CSV with columns s1, s2, <outputs>
/// written row by row on a grid (blank line between s1 values): one heat-map surface each.
std::vector<std::filesystem::path> plot_surfaces(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                                 const std::vector<std::string>& outputs, const std::string& title,
                                                 bool svg);

/// A path as a single-quoted gnuplot string (quotes doubled).
std::string gnuplot_quote(const std::filesystem::path& p);

/// Runs gnuplot on a script; throws std::runtime_error with gnuplot's stderr on failure.
void run_gnuplot(const std::string& script, const std::filesystem::path& work_dir);

/// Rewrites named references to the standard log signals of a dof-joint log (`using 't':'q1'`,
/// `column('q1')`) into column numbers, which gnuplot reads about twice as fast. Only for
/// scripts whose data files are logs written by the simulator.
std::string numeric_log_columns(const std::string& script, std::size_t dof);

/// Runs several independent gnuplot scripts concurrently (one process each, up to `jobs`);
/// `done` (if set) is called after each script, from the worker threads. An interrupt stops
/// the running gnuplot processes and throws Interrupted.
void run_gnuplot_parallel(const std::vector<std::string>& scripts, const std::filesystem::path& work_dir,
                          unsigned jobs = 2, const std::function<void()>& done = {});

/// True when a gnuplot executable is on PATH.
bool gnuplot_available();

}  // namespace pamctl
