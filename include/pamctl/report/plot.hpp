#pragma once
/// @file plot.hpp
/// Figures by gnuplot (computing and plotting apart: these functions read written logs).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pamctl {

struct RunPlotSpec {
  std::filesystem::path csv;      ///< log written by SignalLog::write_csv
  std::filesystem::path out_dir;  ///< PNG (and SVG) files go here
  std::string title;              ///< e.g. "SMC, paper-steps"
  std::size_t dof = 2;
  std::string input;                      ///< input signal prefix in the log ("tau", "u"); empty: from the log's header
  std::string input_label;                ///< y label of the control input; empty: input_axis_label(input, j)
  std::optional<double> safe_state_time;  ///< marked on every figure; unset: from the log's loop.safe column
  bool svg = false;                       ///< also write SVG copies
};

/// A gnuplot script and the files it writes.
struct PlotScript {
  std::string text;
  std::vector<std::filesystem::path> outputs;
};

/// Writes, per joint j: tracking_j, error_j, control_j, surface_j (.png, optionally .svg),
/// each titled, with units and legends (dashed = desired, solid = actual) and, for a run that
/// entered the safe state, a vertical line labelled "safe state". Returns the paths written.
/// Throws std::runtime_error when gnuplot is missing or fails.
std::vector<std::filesystem::path> plot_run(const RunPlotSpec& spec);

/// The script plot_run runs (reads the log's header, and its loop.safe column when needed).
PlotScript run_plot_script(const RunPlotSpec& spec);

/// The plant input a log records: "u" (valve voltages) when it has u1 and no tau1, else "tau".
std::string log_input_name(const std::vector<std::string>& signal_names);

/// Y-axis label of input `input` of joint `joint` (gnuplot enhanced text): "valve voltage u_1 [V]"
/// for "u", "torque {/Symbol t}_1 [N m]" for "tau", the bare name otherwise.
std::string input_axis_label(const std::string& input, const std::string& joint);

/// Line style of the i-th curve of an overlay (colour, dash pattern, width): the first
/// overlay_styles are pairwise distinct in colour and in dash pattern, then they repeat.
inline constexpr std::size_t overlay_styles = 12;
std::string overlay_style(std::size_t i);

/// One curve of an overlay plot.
struct OverlaySeries {
  std::filesystem::path csv;              ///< a log written by the simulator
  std::string title;                      ///< legend entry (shown as written)
  std::optional<double> safe_state_time;  ///< marked with a vertical line in the curve's colour
};

/// Gnuplot lines for an overlay of `column` (e.g. "e1") from every series, the i-th in
/// overlay_style(i): the safe-state markers, the plot command (`prefix` plotted first, e.g. the
/// desired curve, then every `every`-th sample of each log) and the markers' reset.
std::string overlay_plot(const std::vector<OverlaySeries>& series, const std::string& column,
                         const std::string& prefix = "", unsigned every = 1);

/// Gnuplot lines that mark time t with a vertical dotted line labelled `label` on its left at
/// height `y` (graph fraction, low: clear of a top-right key); reset by `unset arrow; unset label`.
std::string safe_state_marker(double t, const std::string& label, const std::string& colour = "#444444",
                              double y = 0.04);

/// Figure 8: the membership functions of a partition, from a CSV with columns s, <mf names>.
std::vector<std::filesystem::path> plot_membership(const std::filesystem::path& csv,
                                                   const std::filesystem::path& out_dir,
                                                   const std::vector<std::string>& names, const std::string& title,
                                                   const std::string& stem, bool svg);

/// The script plot_membership runs (its outputs in out_dir).
PlotScript membership_plot_script(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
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

/// Runs several independent gnuplot scripts on up to `jobs` gnuplot processes at once, each
/// drawing its share of them one after the other (`reset session` between two: each script
/// draws as in a process of its own; a process's start-up and font set-up cost once per share),
/// the shares balanced by an estimate of their work (data bytes, figure files). `done` (if set)
/// is called for each script once its process has ended, from the worker threads. An interrupt
/// stops the running gnuplot processes and throws Interrupted.
void run_gnuplot_parallel(const std::vector<std::string>& scripts, const std::filesystem::path& work_dir,
                          unsigned jobs = 2, const std::function<void()>& done = {});

/// True when a gnuplot executable is on PATH.
bool gnuplot_available();

/// The script plot_surfaces runs (reads the header of the log.csv beside `csv` for the input's unit).
PlotScript surfaces_plot_script(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                const std::vector<std::string>& outputs, const std::string& title, bool svg);

}  // namespace pamctl
