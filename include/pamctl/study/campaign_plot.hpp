#pragma once
/// @file campaign_plot.hpp
/// A campaign's figures: box plots of the metrics and the ECDF of max |e| per controller.

#include <filesystem>
#include <string>
#include <vector>

#include "pamctl/report/plot.hpp"
#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/campaign_summary.hpp"

namespace pamctl {

/// The figures as one gnuplot script (data inline): `fig_dir`/<prefix>boxplots.png (RMSE, max |e|,
/// TV and energy per controller) and <prefix>ecdf_max_abs_e.png.
[[nodiscard]] PlotScript campaign_plot_script(const Campaign& c, const std::vector<CampaignRow>& rows,
                                              const std::vector<CampaignStats>& stats,
                                              const std::filesystem::path& fig_dir, const std::string& prefix = "");
}  // namespace pamctl
