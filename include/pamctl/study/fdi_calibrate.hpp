#pragma once
/// @file fdi_calibrate.hpp
/// `pamctl fdi calibrate RESULT` (docs/fault-diagnosis.md "Calibration"): the fault diagnosis's
/// CUSUM thresholds from a campaign's healthy runs for a target false-alarm rate.
///
/// Each healthy run (fault none) records each residual kind's largest CUSUM statistic (runs.csv
/// fdi_peak_encoder, fdi_peak_chamber, fdi_peak_torque). The maximum of a CUSUM over a run has an
/// exponential tail (Siegmund 1985: excursions above x come at a rate ∝ e^{−θx}, so
/// P(max > x) ≈ 1 − exp(−c e^{−θx}) ≈ c e^{−θx} far out), so the peaks above a high quantile u
/// are fitted by P(peak > x) = ζ e^{−(x − u)/β} (ζ: the share above u; β: their mean excess,
/// the exponential's maximum-likelihood fit) and the threshold is the x whose per-run probability
/// is the target: p = (R / kinds) × the run's length in hours, h = u + β ln(ζ / p); never below
/// `margin` × the largest peak seen.

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace pamctl {

struct FdiCalibrationOptions {
  double rate_per_hour = 0.01;       ///< R: false alarms per hour of healthy running, all residual kinds together
  double margin = 1.2;               ///< h ≥ margin × the largest healthy peak
  double tail_share = 0.1;           ///< the fitted tail: the largest this share of the peaks …
  std::size_t min_exceedances = 10;  ///< … and at least this many
};

/// One residual kind's threshold.
struct TailFit {
  std::size_t runs = 0;         ///< peaks given
  std::size_t exceedances = 0;  ///< fitted (0: too few runs to fit a tail)
  double largest = 0.0;         ///< the largest peak
  double u = 0.0;               ///< the tail's start (the largest peak not in the tail)
  double beta = 0.0;            ///< the mean excess above u (1/θ)
  double h_fit = 0.0;           ///< u + β ln(ζ / p) (the empirical (1 − p) quantile when p ≥ ζ)
  double h = 0.0;               ///< max(h_fit, margin × largest), rounded up to 3 significant digits
};

/// The threshold for the peaks at per-run false-alarm probability `p`; with fewer than
/// min_exceedances / tail_share peaks (100), no tail is fitted and h = margin × largest.
[[nodiscard]] TailFit fit_threshold(std::vector<double> peaks, double p, const FdiCalibrationOptions& o);

struct FdiCalibration {
  std::string campaign, source;         ///< the campaign's name; the result folder
  std::size_t healthy_runs = 0;         ///< fault none, with metrics
  std::size_t skipped = 0;              ///< healthy runs without metrics (aborted, refused)
  double hours = 0.0;                   ///< their simulated time
  double run_hours = 0.0;               ///< per run (the mean)
  double per_run_p = 0.0;               ///< (R / 3) × run_hours
  bool act = true;                      ///< fdi.act in the runs (base + set)
  std::vector<std::string> varied_fdi;  ///< fdi.* keys the campaign varies (the drifts written are the base's)
  std::array<double, 3> drift{}, threshold_before{};  ///< encoder, chamber, torque: as run
  std::array<TailFit, 3> fit;                         ///< encoder, chamber, torque
  std::array<std::size_t, 3> alarms_before{};         ///< healthy runs whose peak exceeded the threshold as run
};

/// Reads the campaign result folder `dir` (campaign.json, campaign.yaml, base.yaml, runs.csv, as
/// `pamctl campaign` wrote them) and calibrates. InputError naming the folder and what is wrong:
/// not a campaign result, an interrupted one, no fault-diagnosis columns, the diagnosis off,
/// no healthy runs.
[[nodiscard]] FdiCalibration calibrate_fdi(const std::filesystem::path& dir, const FdiCalibrationOptions& o);

/// The YAML `fdi:` block (enabled, the drifts as run, the thresholds) with comments giving the
/// data: runs, hours, the largest peaks, the fitted tails. A scenario's `fdi:` or, key by key, a
/// campaign's `set:` (the comment lists those lines) take it.
[[nodiscard]] std::string fdi_calibration_yaml(const FdiCalibration& c, const FdiCalibrationOptions& o);

}  // namespace pamctl
