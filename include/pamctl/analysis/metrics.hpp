#pragma once
/// @file metrics.hpp
/// Tracking and chattering metrics per joint over a time window
/// (research/comparators-and-pam-models.md §5; e = q − q_d as in the paper).

#include <string>
#include <vector>

#include "pamctl/sim/log.hpp"

namespace pamctl {

struct MetricsConfig {
  double t_from = 0.0;        ///< window start [s]
  double t_to = 1e300;        ///< window end [s] (clipped to the log)
  double hf_cutoff_hz = 5.0;  ///< high-frequency ratio cut-off f_c [Hz]
  double u_offset = 0.0;      ///< subtract from u before energy/HFR (5 V for valve commands)
};

struct JointMetrics {
  double rmse = 0;             ///< sqrt(mean e²) [rad]
  double max_abs_e = 0;        ///< max |e| [rad]
  double iae = 0;              ///< Σ |e| Ts [rad s]
  double itae = 0;             ///< Σ t |e| Ts [rad s²]  (t measured from the window start)
  double energy = 0;           ///< Σ ũ² Ts [N² m² s] (or V² s)
  double total_variation = 0;  ///< Σ |u_{k+1} − u_k| [N m] (or V)
  double tv_rate = 0;          ///< total_variation / window length [N m/s]
  double hf_ratio = 0;         ///< Σ_{f>f_c} |U|² / Σ_{f>0} |U|², U = DFT of Hann-windowed ũ
  double rms_s = 0;            ///< sqrt(mean s²)
};

struct Metrics {
  MetricsConfig config;
  double window_from = 0, window_to = 0;
  std::size_t samples = 0;
  std::vector<JointMetrics> joints;
};

/// Computes metrics from a log with signals e<i>, s<i> and <input><i>. Throws
/// std::invalid_argument when the window holds fewer than two samples.
Metrics compute_metrics(const SignalLog& log, const MetricsConfig& cfg, const std::string& input = "tau");

/// High-frequency ratio of a uniformly sampled signal (mean removed, Hann window, zero-padded
/// radix-2 FFT).
double high_frequency_ratio(const std::vector<double>& x, double dt, double cutoff_hz);

}  // namespace pamctl
