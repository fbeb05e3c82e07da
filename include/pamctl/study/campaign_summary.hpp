#pragma once
/// @file campaign_summary.hpp
/// A campaign's summary (summary.md, summary.csv, the table `pamctl campaign` prints): the
/// statistics of each controller and grid point, made from the rows alone.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_rows.hpp"

namespace pamctl {

/// Summary statistics (exposed for tests and the reproduce report).
struct CampaignStats {
  std::string controller;
  std::size_t grid = 0;  ///< grid point
  std::size_t runs = 0, ok = 0, safe_state = 0, aborted = 0, errors = 0, within = 0;
  /// Per metric (worst-joint RMSE, worst-joint max |e|, TV summed over joints, energy summed):
  /// p5, p50, p95, max over the runs with metrics.
  std::vector<std::array<double, 4>> quantiles;
};
inline constexpr const char* kCampaignMetricNames[] = {"rmse", "max_abs_e", "tv", "energy"};
[[nodiscard]] std::vector<CampaignStats> campaign_stats(const Campaign& c, const std::vector<CampaignRow>& rows);
[[nodiscard]] std::string campaign_summary_markdown(const Campaign& c, const std::vector<CampaignStats>& s);
/// summary.md's result table alone (header, rule and one row per controller and grid point):
/// what `pamctl campaign` prints at the end.
[[nodiscard]] std::string campaign_summary_table(const Campaign& c, const std::vector<CampaignStats>& s);
[[nodiscard]] std::string campaign_summary_csv(const Campaign& c, const std::vector<CampaignStats>& s);
/// A row's metric m (kCampaignMetricNames): worst-joint RMSE, worst-joint max |e|, TV summed over
/// the joints, energy summed.
[[nodiscard]] double campaign_metric(const CampaignRow& r, std::size_t m);
/// The largest entry (0 for none): the worst joint.
[[nodiscard]] double campaign_worst_joint(const std::vector<double>& v);
/// "sta", or "sta @ plant.P2 = 3" with a grid: a group's name in the tables and figures.
[[nodiscard]] std::string campaign_group_name(const Campaign& c, std::size_t grid, const std::string& controller);
/// A campaign with fault columns (Campaign::fdi; docs/campaigns.md "Fault campaigns"):
/// summary.md's section "Fault diagnosis" (campaign_fdi_markdown), its two tables alone (per fault
/// case and magnitude; false alarms per controller over the healthy time: what `pamctl campaign`
/// prints), summary_faults.csv (the same per fault point, over all controllers and per
/// controller) and summary_false_alarms.csv.
[[nodiscard]] std::string campaign_fdi_markdown(const Campaign& c, const std::vector<CampaignRow>& rows);
[[nodiscard]] std::string campaign_fdi_table(const Campaign& c, const std::vector<CampaignRow>& rows);
[[nodiscard]] std::string campaign_fdi_csv(const Campaign& c, const std::vector<CampaignRow>& rows);
[[nodiscard]] std::string campaign_false_alarms_csv(const Campaign& c, const std::vector<CampaignRow>& rows);
/// Linear-interpolation quantile (type 7) of a sorted, non-empty sample.
[[nodiscard]] double sorted_quantile(const std::vector<double>& sorted, double p);

}  // namespace pamctl
