/// @file campaign_plot.cpp
/// A campaign's figures (campaign_plot.hpp): one gnuplot script, the data inline.

#include "pamctl/study/campaign_plot.hpp"

#include <algorithm>
#include <map>
#include <sstream>

#include "../io/csv_fields.hpp"

namespace fs = std::filesystem;

namespace pamctl {

using io::exact;

namespace {

// The data blocks: $g<k> (the four metrics of each run with metrics) and $e<k> (the ECDF of the
// worst-joint max |e|) per group k.
void write_data(std::ostringstream& g, const std::vector<CampaignRow>& rows, const std::vector<CampaignStats>& stats) {
  const std::size_t n = stats.size();
  std::map<std::pair<std::size_t, std::string>, std::size_t> group_of;
  std::vector<std::vector<const CampaignRow*>> members(n);
  for (std::size_t k = 0; k < n; ++k) group_of[{stats[k].grid, stats[k].controller}] = k;
  for (const auto& r : rows) members[group_of.at({r.grid, r.controller})].push_back(&r);
  for (std::size_t k = 0; k < n; ++k) {
    g << "$g" << k << " << EOD\n";
    for (const auto* r : members[k])
      if (r->has_metrics()) {
        for (std::size_t m = 0; m < 4; ++m) g << (m ? " " : "") << exact(std::max(campaign_metric(*r, m), 1e-12));
        g << "\n";
      }
    g << "EOD\n";
    // ECDF of the worst-joint max |e|: a run without metrics counts as never within any bound.
    std::vector<double> e;
    for (const auto* r : members[k])
      if (r->has_metrics()) e.push_back(std::max(campaign_worst_joint(r->max_abs_e), 1e-12));
    std::sort(e.begin(), e.end());
    g << "$e" << k << " << EOD\n";
    for (std::size_t i = 0; i < e.size(); ++i)
      g << exact(e[i]) << " " << exact(static_cast<double>(i + 1) / static_cast<double>(members[k].size())) << "\n";
    g << "EOD\n";
  }
}

bool completed_any(const CampaignStats& s) { return s.runs > s.aborted + s.errors; }

// The box plots of the four metrics, one box per group.
void write_boxplots(std::ostringstream& g, const Campaign& c, const std::vector<CampaignStats>& stats, bool svg,
                    const fs::path& box) {
  const std::size_t n = stats.size();
  std::string xtics;
  for (std::size_t k = 0; k < n; ++k)
    xtics += (k ? ", " : "") + gnuplot_quote(campaign_group_name(c, stats[k].grid, stats[k].controller)) + " " +
             std::to_string(k + 1);
  const char* titles[] = {"RMSE, worst joint [rad]", "max |e|, worst joint [rad]", "TV of the command, sum of joints",
                          "energy of the command, sum of joints"};
  const double width = std::max(900.0, 90.0 * static_cast<double>(n) * 2 + 200);
  g << "reset\nset terminal " << (svg ? "svg dynamic" : "pngcairo") << " size " << static_cast<int>(width)
    << ",900 font 'Sans,10'\nset output " << gnuplot_quote(box) << "\nset multiplot layout 2,2 title "
    << gnuplot_quote("Campaign " + c.name + ": " + std::to_string(c.samples) + " samples per box") << " noenhanced\n"
    << "set style boxplot outliers pointtype 7\nset style data boxplot\nset style fill solid 0.25 border -1\n"
    << "set boxwidth 0.5\nset logscale y\nset grid ytics\nunset key\nset xtics (" << xtics
    << ") rotate by -30 noenhanced\nset xrange [0.3:" << n << ".7]\n";
  for (std::size_t m = 0; m < 4; ++m) {
    g << "set title " << gnuplot_quote(titles[m]) << "\nplot ";
    bool any = false;
    for (std::size_t k = 0; k < n; ++k)
      if (completed_any(stats[k])) {
        g << (any ? ", " : "") << "$g" << k << " using (" << k + 1 << "):" << m + 1 << " lc " << (k % 8 + 1);
        any = true;
      }
    if (!any) g << "keyentry title 'no run completed'";
    g << "\n";
  }
  g << "unset multiplot\nunset output\n";
}

// The ECDF of the worst-joint max |e|, one step line per group, the tolerance marked.
void write_ecdf(std::ostringstream& g, const Campaign& c, const std::vector<CampaignStats>& stats, bool svg,
                const fs::path& ecdf) {
  g << "set terminal " << (svg ? "svg dynamic" : "pngcairo") << " size 1000,640 font 'Sans,10'\nset output "
    << gnuplot_quote(ecdf) << "\nreset\nset title "
    << gnuplot_quote("Campaign " + c.name + ": ECDF of the worst-joint max |e|")
    << " noenhanced\nset logscale x\nset grid\nset yrange [0:1.02]\nset xlabel 'max |e| [rad]'\n"
    << "set ylabel 'share of runs with max |e| at most x'\nset key outside right noenhanced\n"
    << "set arrow from " << exact(c.tolerance) << ", graph 0 to " << exact(c.tolerance)
    << ", graph 1 nohead dt 2 lc rgb '#888888'\nplot ";
  bool any = false;
  for (std::size_t k = 0; k < stats.size(); ++k) {
    g << (any || k ? ", " : "");
    if (completed_any(stats[k]))
      g << "$e" << k << " using 1:2 with steps " << overlay_style(k) << " title "
        << gnuplot_quote(campaign_group_name(c, stats[k].grid, stats[k].controller));
    else
      g << "keyentry with steps " << overlay_style(k) << " title "
        << gnuplot_quote(campaign_group_name(c, stats[k].grid, stats[k].controller) + " (no run completed)");
    any = true;
  }
  g << "\nunset output\n";
}

}  // namespace

PlotScript campaign_plot_script(const Campaign& c, const std::vector<CampaignRow>& rows,
                                const std::vector<CampaignStats>& stats, const fs::path& fig,
                                const std::string& prefix) {
  PlotScript ps;
  std::ostringstream g;
  write_data(g, rows, stats);
  for (const bool svg : {false, true}) {
    const std::string ext = svg ? ".svg" : ".png";
    const fs::path box = fig / (prefix + "boxplots" + ext), ecdf = fig / (prefix + "ecdf_max_abs_e" + ext);
    ps.outputs.push_back(box);
    ps.outputs.push_back(ecdf);
    write_boxplots(g, c, stats, svg, box);
    write_ecdf(g, c, stats, svg, ecdf);
  }
  ps.text = g.str();
  return ps;
}

}  // namespace pamctl
