#pragma once
/// @file mat.hpp
/// log.mat for MATLAB / Simulink / Octave users (docs/interop.md): a run's log as one Simulink
/// "structure with time" per signal group, the metrics as a struct and the effective
/// configuration as a string, written with matio (MAT 5).
///
/// Groups: a column named `<prefix>.<rest>` belongs to group `<prefix>` (ctrl, plant, meas, loop,
/// …), any other one to its name without the trailing joint number (q1, q2 → q; tau1 → tau); the
/// time column `t` is every group's `time`. Each group variable is
///   G.time               N × 1 double (the log's t)
///   G.signals.values     N × M double (the group's columns, in the log's order)
///   G.signals.dimensions M
///   G.signals.label      'G'
///   G.signals.labels     1 × M cell of the CSV's column names
///   G.blockName          'pamctl/<scenario>'
/// which Simulink's From Workspace block reads (time, signals.values, signals.dimensions; the
/// other fields are extra). Every number is the double the log holds, so log.mat and log.csv
/// agree bit for bit (tested with matio's reader).

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/analysis/metrics.hpp"
#include "pamctl/sim/log.hpp"

namespace pamctl {

/// The groups of a log's columns (name → column indices), in the order of their first column;
/// `t` is in none. Names are MATLAB identifiers (characters other than letters, digits and '_'
/// become '_', a leading digit gets an 's' in front).
[[nodiscard]] std::vector<std::pair<std::string, std::vector<std::size_t>>> mat_signal_groups(
    const std::vector<std::string>& names);

/// Writes `file` (replacing it): the groups, `metrics` (when given: window_from, window_to,
/// samples and per-joint rows rmse, max_abs_e, iae, itae, energy, total_variation, tv_rate,
/// hf_ratio, rms_s) and `config` (the effective configuration YAML, a char row). Throws
/// std::runtime_error naming the file when matio cannot write it.
void write_log_mat(const std::filesystem::path& file, const SignalLog& log, const Metrics* metrics,
                   const std::string& config_yaml, const std::string& scenario_name);

}  // namespace pamctl
