#pragma once
/// @file run.hpp
/// One scenario run end to end: build → simulate → metrics → files. Output goes through an
/// OutputDir (output.hpp): the target is checked and locked before any work, the files are
/// staged beside it and put in place only when complete, and only pamctl's own previous
/// results are ever replaced (with `force`).

#include <filesystem>
#include <memory>
#include <string>

#include "pamctl/analysis/lyapunov.hpp"
#include "pamctl/analysis/metrics.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl {

class Progress;

struct RunOptions {
  bool plots = true;             ///< PNG figures by gnuplot
  bool svg = false;              ///< SVG copies of the figures
  bool mat = false;              ///< log.mat beside log.csv (MATLAB / Simulink / Octave; io/mat.hpp)
  bool lyapunov = true;          ///< EAFSMC: a-posteriori Lyapunov check (costs a second run)
  bool force = false;            ///< replace a previous pamctl result at the target (never anything else)
  std::string command = "run";   ///< recorded in the result's marker
  Progress* progress = nullptr;  ///< simulated time as progress (long runs: soak); per run in compare
  /// `--fuzzy-snapshots`: times [s] in (0, duration] at which the controller's fuzzy systems are
  /// also written, to DIR/fuzzy/at-<T>s/ (the final ones go to DIR/fuzzy/). See check_fuzzy_snapshots.
  std::vector<double> fuzzy_snapshots;
  /// Sees every sample of the run (not of an EAFSMC run's Lyapunov repeat): `--live`
  /// (live/feed.hpp: SimFeed). Not owned.
  SimObserver* live = nullptr;
};

struct RunOutcome {
  SimulationResult sim;
  LyapunovCheck lyapunov;
  Metrics metrics;         ///< empty joints when the run aborted
  std::string controller;  ///< controller name
  std::size_t rule_count = 0;
  std::filesystem::path dir;                     ///< where the files are
  std::shared_ptr<Controller> final_controller;  ///< the controller after the run (adapted state)
};

/// Simulates a scenario without writing anything.
/// With `lyapunov` (default) a run of a controller with a Lyapunov monitor (EAFSMC; the hook
/// Controller::lyapunov_rerun) is repeated once with θ* = the final θ to log V_j
/// of eq 38 (the loop is deterministic, so both runs are the same trajectory).
/// `observer` sees the simulated time (progress); an interrupt throws Interrupted.
RunOutcome simulate_scenario(const Scenario& s, bool lyapunov = true, SimObserver* observer = nullptr);

/// The control samples of the `--fuzzy-snapshots` times (the sample nearest each time), sorted;
/// InputError naming the option, the time and the run's span when a time is not finite or not in
/// (0, simulation.duration].
std::vector<std::size_t> check_fuzzy_snapshots(const Scenario& s, const std::vector<double>& times);
/// The folder name of a snapshot at time t: "at-2.5s".
std::string fuzzy_snapshot_folder(double t);

/// Metrics as JSON text (the metrics.json written by run_scenario).
std::string metrics_json(const Scenario& s, const RunOutcome& r);

/// Runs and writes DIR/{log.csv, metrics.json, config.yaml, plots/*.png}. When the run aborts
/// (divergence, NaN, controller fault) it writes DIR/{log.aborted.csv, aborted.json,
/// config.yaml} instead, so nothing aborted can be mistaken for a result, and returns with
/// outcome.sim.aborted set. Throws InputError / std::runtime_error on I/O trouble (nothing left
/// behind).
/// The target is checked and locked before the simulation starts (InputError when refused).
RunOutcome run_scenario(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt = {});

/// The same files written straight into `dir` (created; no staging, no marker, no lock): for
/// studies (compare, reproduce) that stage their own output folder and write runs inside it.
RunOutcome run_scenario_in(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt = {});

/// The figures a controller has beyond the run plots, from its study hooks (controller.hpp):
/// its membership functions (EAFSMC: Figure 8) and its adapted estimates over the (s1, s2) plane
/// (EAFSMC: F̂_j(s), b̂_jk(s)), CSV data in dir, PNG (and SVG) in dir/plots. Returns the figure
/// files written (none, and no plots folder, for a controller without such figures).
std::vector<std::filesystem::path> write_controller_figures(const Controller& ctrl, const std::filesystem::path& dir,
                                                            const std::string& title, bool svg);

/// Writes text to a file; throws std::runtime_error naming the file on failure.
void write_text_file(const std::filesystem::path& p, const std::string& text);
/// As write_text_file, but written beside `p` and renamed over it: whoever reads `p`, even after
/// the process was stopped at any instant, sees the whole old or the whole new text.
void write_text_file_atomic(const std::filesystem::path& p, const std::string& text);

}  // namespace pamctl
