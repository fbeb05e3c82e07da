#pragma once
/// @file reproduce_parts.hpp
/// The parts of `pamctl reproduce` that src/study/reproduce.cpp puts together (private to the
/// library): the study list (study_list.cpp: which runs make up the reproduction), the claims
/// (claims.cpp: evaluate_claims, declared in study/reproduce.hpp), the figures (figures.cpp);
/// the report writer is study/reproduction_report.hpp; the robustness campaign
/// (reproduce_campaign.cpp), the fault campaign (reproduce_faults.cpp) and its targets (fault_claims.cpp).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pamctl/report/plot.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/reproduce.hpp"
#include "pamctl/study/reproduction_report.hpp"

namespace pamctl {

class Progress;

namespace campaign_detail {
struct FaultGroup;  // campaign_fdi_stats.hpp
}

namespace reproduce_detail {

// ---- the study list (study_list.cpp) ------------------------------------------------------------

/// The references every study controller runs on: paper-steps (Table 2, Figures 4–12) and
/// paper-ellipse (Figure 13), in this order.
std::vector<std::string> study_references();

/// The one run outside Table 2: the printed law (paper-literal EAFSMC) on paper-steps, expected
/// to diverge; its run folder is runs/paper-steps/<literal_run_label()>.
Scenario literal_scenario();
std::string literal_run_label();

/// The effective configurations the report lists: heading, reference and study label.
struct ShownConfig {
  std::string heading, reference, label;
};
std::vector<ShownConfig> report_configs();

// ---- the figures (figures.cpp) ------------------------------------------------------------------

/// The runs the figures are drawn from.
struct FigureRuns {
  std::filesystem::path root;  ///< the reproduction folder (runs/<reference>/<label>/log.csv)
  const std::vector<StudyController>* controllers = nullptr;
  const ReproduceResult* result = nullptr;                     ///< Table 2 rows (which runs completed)
  const std::map<std::string, RunOutcome>* steps = nullptr;    ///< paper-steps outcomes by label
  const std::map<std::string, RunOutcome>* ellipse = nullptr;  ///< paper-ellipse outcomes by label
  const Scenario* ellipse_scenario = nullptr;                  ///< its link length
  std::vector<PlotScript> extra;                               ///< more figures (the noise study's), drawn alongside
};

/// The scripts of Figures 4–7 and 9–13 and the overlays (their data in them, thinned to the
/// figures' pixel columns), each with the files it draws into root/figures.
std::vector<PlotScript> paper_figure_scripts(const FigureRuns& runs);

/// Draws every figure of the report into root/figures (PNG and SVG): paper_figure_scripts, Figure 8
/// and the adapted surfaces, and runs.extra, on up to `workers` gnuplot processes; returns the
/// files drawn.
std::vector<std::filesystem::path> draw_figures(const FigureRuns& runs, unsigned workers, Progress* progress);

/// The report's figures in the paper's order (Figure 8 after 7), then the ones the paper does
/// not have; `eafsmc` is the adapted EAFSMC of paper-steps (its adapted estimates are figures).
std::vector<FigureCaption> report_figures(const Controller& eafsmc);

// ---- the robustness campaign (reproduce_campaign.cpp) -------------------------------------------

/// The campaign file: the first `samples` samples of scenarios/campaigns/rig-robustness.yaml.
std::string robustness_campaign_text(std::size_t samples);
struct RobustnessCampaign {
  Campaign campaign;
  std::vector<CampaignRow> rows;
  std::vector<CampaignStats> stats;
  double wall_s = 0;
  unsigned threads = 1;
};
RobustnessCampaign run_robustness_campaign(std::size_t samples, Progress* progress);
/// Its figures' stems start with this (figures/<prefix>boxplots.png, <prefix>ecdf_max_abs_e.png).
inline constexpr const char* kRobustnessFigurePrefix = "robustness_campaign_";
/// The report section (markdown), with its figures when drawn.
std::string robustness_campaign_section(const RobustnessCampaign& r, bool figures);

// ---- the fault campaign (reproduce_faults.cpp) and its targets (fault_claims.cpp) ---------------

/// The campaign file: the first `samples` samples of scenarios/campaigns/faults-small.yaml.
std::string fault_campaign_text(std::size_t samples);
struct FaultCampaign {
  Campaign campaign;
  std::vector<CampaignRow> rows;
  double wall_s = 0;
  unsigned threads = 1;
};
FaultCampaign run_fault_campaign(std::size_t samples, Progress* progress);
/// The report section (markdown): the per-fault table, the false alarms, the verdicts `claims`
/// (evaluate_fault_claims of the same rows).
std::string fault_campaign_section(const FaultCampaign& r, const std::vector<Claim>& claims);

/// The diagnosis's targets (docs/fault-diagnosis.md): per abrupt fault kind the detection delay's
/// p95 [ms] (and no run missed), the share isolated right of the detected runs, the excursion's
/// p95 [rad]; the incipient kinds detected before |e| doubles; no false alarm.
inline constexpr double kFaultDelayP95Ms = 20;
inline constexpr double kFaultIsolationShare = 0.95;
inline constexpr double kFaultExcursionP95Rad = 0.05;
/// Which targets a fault point's runs meet (a run that failed or alarmed before its onset fails
/// the delay, excursion and doubling targets).
struct FaultTargets {
  bool delay = false, isolation = false, excursion = false, before_doubling = false;
};
FaultTargets fault_targets(const campaign_detail::FaultGroup& g);
double fault_delay_p95_ms(const campaign_detail::FaultGroup& g);       ///< 0 when never detected
double fault_excursion_p95_rad(const campaign_detail::FaultGroup& g);  ///< 0 when no run completed

}  // namespace reproduce_detail
}  // namespace pamctl
