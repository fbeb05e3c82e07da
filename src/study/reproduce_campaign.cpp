/// @file reproduce_campaign.cpp
/// `pamctl reproduce`'s robustness section (not in the paper): a small Monte Carlo campaign on the
/// PAM rig (study/campaign.hpp). Its file is the first samples of
/// scenarios/campaigns/rig-robustness.yaml: the same seed, parameters and base, so its runs are
/// that campaign's runs 0 to 9 × samples − 1 (tests/test_reproduce_campaign.cpp checks it).

#include <chrono>
#include <cstring>
#include <sstream>
#include <thread>

#include "pamctl/report/markdown.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"
#include "reproduce_parts.hpp"

namespace pamctl::reproduce_detail {

std::string robustness_campaign_text(std::size_t samples) {
  return "# pamctl reproduce's robustness section: the first " + std::to_string(samples) +
         " samples of scenarios/campaigns/rig-robustness.yaml\n"
         "# (run it again: pamctl campaign robustness_campaign.yaml -o DIR)\n"
         "name: reproduce-robustness\n"
         "description: >\n"
         "  Every tracking controller on the PAM rig's filtered steps, with the muscles' force, the payload,\n"
         "  the supply pressure, the sensor noise and the measurement delay drawn per sample.\n"
         "scenario: {plant: {type: pam-rig}}\n"
         "controllers: all\n"
         "samples: " +
         std::to_string(samples) +
         "\n"
         "seed: 19\n"
         "tolerance: 0.05\n"
         "parameters:\n"
         "  - {path: plant.muscle.force_scale, uniform: [0.7, 1.3]}\n"
         "  - {path: plant.payload, uniform: [0.0, 0.8]}\n"
         "  - {path: plant.supply_pressure, normal: {mean: 4.0e5, std: 0.2e5, min: 3.4e5, max: 4.6e5}}\n"
         "  - {path: sensors.noise_std, log_normal: {median: 3.0e-4, sigma: 0.7, max: 2.0e-3}}\n"
         "  - {path: sensors.pressure_noise_std, uniform: [0, 3000]}\n"
         "  - {path: sensors.delay, choice: [0, 1, 2, 3]}\n";
}

RobustnessCampaign run_robustness_campaign(std::size_t samples, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  RobustnessCampaign r{parse_campaign(robustness_campaign_text(samples), "<reproduce robustness campaign>", "."),
                       {},
                       {},
                       0,
                       std::max(1u, std::thread::hardware_concurrency())};
  r.rows = run_campaign_rows(r.campaign, thread_executor(r.threads), progress);
  r.stats = campaign_stats(r.campaign, r.rows);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string robustness_campaign_section(const RobustnessCampaign& r, bool figures) {
  std::ostringstream md;
  std::string summary = campaign_summary_markdown(r.campaign, r.stats);
  summary = summary.substr(summary.find("\n\n") + 2);  // without its own title
  // The varied keys with their units (the campaign's table names the keys alone).
  for (const auto& [key, unit] : {std::pair<const char*, const char*>{"plant.muscle.force_scale", "[–, a factor]"},
                                  {"plant.payload", "[kg]"},
                                  {"plant.supply_pressure", "[Pa]"},
                                  {"sensors.noise_std", "[rad]"},
                                  {"sensors.pressure_noise_std", "[Pa]"},
                                  {"sensors.delay", "[samples]"}}) {
    const std::string cell = "| `" + std::string(key) + "` |";
    if (const auto at = summary.find(cell); at != std::string::npos)
      summary.replace(at, cell.size(), "| `" + std::string(key) + "` " + unit + " |");
  }
  // The rig's command is the valve voltage u: TV in V, energy Σ (u − 5 V)² Ts in V² s.
  for (const auto& [from, to] :
       {std::pair<const char*, const char*>{" | TV | energy |", " | TV(u) [V] | energy [V² s] |"}})
    if (const auto at = summary.find(from); at != std::string::npos) summary.replace(at, std::strlen(from), to);
  md << "## Robustness campaign on the PAM rig (not in the paper)\n\n"
     << "A Monte Carlo campaign (`pamctl campaign`, docs/campaigns.md) of " << r.rows.size() << " runs: the first "
     << r.campaign.samples
     << " samples of `scenarios/campaigns/rig-robustness.yaml`, whose file is robustness_campaign.yaml here "
        "and whose rows are robustness_campaign.csv. Every controller sees the same "
     << r.campaign.samples
     << " draws. The full campaign (200 samples) is `pamctl campaign scenarios/campaigns/rig-robustness.yaml`.\n\n"
     << summary << "\n";
  if (figures)
    md << "![Robustness campaign: box plots](figures/" << kRobustnessFigurePrefix
       << "boxplots.png)\n\n*Robustness campaign: per controller, box plots (median, quartiles, 1.5 IQR "
          "whiskers, outliers) of the worst-joint RMSE and max |e|, and of the command's TV and energy, over the "
       << r.campaign.samples << " samples (log scale).*\n\n"
       << "![Robustness campaign: ECDF of max |e|](figures/" << kRobustnessFigurePrefix
       << "ecdf_max_abs_e.png)\n\n*Robustness campaign: share of the runs whose worst-joint max |e| is at most x; "
          "the dashed line is the tolerance "
       << format_number(r.campaign.tolerance) << " rad; a run without metrics never counts.*\n\n";
  return md.str();
}

}  // namespace pamctl::reproduce_detail
