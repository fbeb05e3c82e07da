#pragma once
/// @file predict.hpp
/// Prediction with fixed parameters (private to src/identify/): the logs checked against the
/// rig, whether initial pressures are fitted, a fit's segment-wise trajectories, their RMSE.

#include <vector>

#include "model.hpp"

namespace pamctl::identify::detail {

/// Whether `log`'s segments start from fitted (nuisance) pressures rather than logged ones.
bool use_fitted(const IdentifyConfig& cfg, const RunLog& log);
/// InputError for a log whose joint count is not the rig's or that is shorter than 0.05 s.
void check_logs(const std::vector<RunLog>& logs, const IdentifyConfig& cfg);

/// Segment-wise trajectories of a fit's segments into q[j][k] of `log` (rows in order).
void trajectories(const Fit& f, const RunLog& log, const IdentifyConfig& cfg, const std::vector<double>& theta,
                  std::vector<std::vector<double>>& q);
/// Angle RMSE per joint of q against the log (NaN when a segment diverged).
std::vector<double> rmse(const RunLog& log, const std::vector<std::vector<double>>& q);
/// The segment-wise prediction of `log` with fixed parameters theta (nuisance pressures fitted
/// per segment when the log has none).
std::vector<std::vector<double>> predict_theta(const RunLog& log, const IdentifyConfig& cfg,
                                               const std::vector<double>& theta);

}  // namespace pamctl::identify::detail
