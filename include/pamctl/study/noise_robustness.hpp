#pragma once
/// @file noise_robustness.hpp
/// The noise-robustness study of `pamctl reproduce` (issue 16): every registered controller type
/// on the PAM rig, with its rig defaults, on two references (the rig's default steps and a
/// sinusoid) and for several levels of white angle noise σ, given in encoder counts; RMSE per
/// joint, or the run's fate (aborted, safe state). Every run is a scenario parsed from YAML text
/// (`plant: {type: pam-rig}`, `controller: {type: X}`, `sensors: {noise_std: σ, noise_seed: 1}`),
/// so the defaults are the registry's and the rig's as a scenario file gets them. Runs in memory:
/// nothing is written per run.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/report/plot.hpp"

namespace pamctl {

class Progress;

struct NoiseRobustnessOptions {
  std::vector<std::string> controllers;               ///< empty: every tracking type (tracking_controller_types())
  std::vector<double> sigma_counts{0, 0.5, 1, 2, 3};  ///< noise levels [encoder counts]
  double steps_duration = 0;                          ///< [s]; 0: the rig scenario's default duration
  double sinusoid_duration = 60;                      ///< [s]
  double sinusoid_metrics_from = 10;                  ///< metrics window start on the sinusoid [s]
  std::uint64_t noise_seed = 1;                       ///< sensors.noise_seed of every run
  unsigned threads = 0;                               ///< worker threads; 0: min(4, hardware threads)
  Progress* progress = nullptr;                       ///< runs done / total
};

/// The study's references, in this order: "steps" (the rig scenario's default reference, no
/// reference section) and "sinusoid".
[[nodiscard]] std::vector<std::string> noise_references();

/// The scenario text of one run (σ in rad); parse_scenario of it is the run.
[[nodiscard]] std::string noise_scenario_yaml(const std::string& controller, const std::string& reference,
                                              double sigma_rad, const NoiseRobustnessOptions& opt);

/// The rig's encoder resolution [rad] (SensorConfig::resolution() of `plant: {type: pam-rig}`).
[[nodiscard]] double rig_encoder_resolution();

struct NoiseRun {
  std::string controller, reference;
  double sigma_counts = 0, sigma_rad = 0;
  std::string status;        ///< "ok", "aborted" or "safe state"
  std::string detail;        ///< abort reason or the fault that led to the safe state
  std::vector<double> rmse;  ///< per joint [rad]; empty unless status is "ok"
  /// Not in noise_robustness.csv (the rig claims use them): per joint max |e| [rad] and TV of the
  /// command (empty unless ok); the controller's rules per joint and median step [ns].
  std::vector<double> max_abs_e, tv;
  std::size_t rules_per_joint = 0;
  double step_ns = 0;
};

struct NoiseRobustnessResult {
  std::vector<std::string> controllers, references;
  std::vector<double> sigma_counts;
  double resolution = 0;  ///< encoder resolution [rad]: σ_rad = counts × resolution
  double steps_duration = 0, steps_metrics_from = 0, steps_metrics_to = 0;
  double sinusoid_duration = 0, sinusoid_metrics_from = 0;
  std::uint64_t noise_seed = 1;
  std::vector<NoiseRun> runs;  ///< controller-major, then reference, then σ (in the orders above)
  double wall_s = 0;           ///< wall time of the whole study
  unsigned threads = 0;        ///< threads it ran on
  /// The run of controller c, reference r, noise level k (indices into the lists above).
  [[nodiscard]] const NoiseRun& at(std::size_t c, std::size_t r, std::size_t k) const {
    return runs[(c * references.size() + r) * sigma_counts.size() + k];
  }
};

/// Runs the whole grid on a small thread pool; the result does not depend on the thread count.
/// Throws InputError for an unknown controller type, Interrupted on an interrupt.
NoiseRobustnessResult run_noise_robustness(const NoiseRobustnessOptions& opt = {});

/// noise_robustness.csv: controller, reference, sigma_counts, sigma_rad, rmse_j1, rmse_j2, status
/// (one row per run; the RMSE cells are empty unless status is ok).
[[nodiscard]] std::string noise_robustness_csv(const NoiseRobustnessResult& r);

/// The table (markdown): one row per controller and reference, one column per σ, cells
/// "j1 / j2" RMSE [rad], or the run's status. Defined in src/study/reproduction_report.cpp.
[[nodiscard]] std::string noise_robustness_markdown(const NoiseRobustnessResult& r);

/// The figure's stem (figures/<stem>.png, .svg).
inline constexpr const char* kNoiseFigureStem = "noise_robustness";

/// The figure as a gnuplot script (data inline): two panels (steps, sinusoid), worst-joint RMSE
/// against σ [counts], log y, one line per controller; runs that did not complete are left out.
[[nodiscard]] PlotScript noise_robustness_plot_script(const NoiseRobustnessResult& r,
                                                      const std::filesystem::path& fig_dir);

}  // namespace pamctl
