#pragma once
/// @file reproduce.hpp
/// `pamctl reproduce`: the paper's whole simulation study (SPEC §8) in one call — every figure
/// (4–13), Table 2 with measured numbers, the paper's claims checked against the measurements,
/// and a self-contained report (report.md, report.html); and, not in the paper, the
/// noise-robustness study on the PAM rig (study/noise_robustness.hpp), a robustness campaign and a
/// fault campaign on the rig with the diagnosis's targets judged (evaluate_fault_claims).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pamctl/study/campaign.hpp"
#include "pamctl/study/noise_robustness.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {

class Progress;

struct ReproduceOptions {
  bool figures = true;           ///< render PNG + SVG figures (gnuplot)
  bool force = false;            ///< replace a previous pamctl result at the target
  bool paper = true;             ///< the paper study (Table 2, claims, Figures 4-13); false: the noise study alone
  bool noise_robustness = true;  ///< the noise-robustness study on the PAM rig (study/noise_robustness.hpp)
  NoiseRobustnessOptions noise;  ///< its grid (default: the whole one); its progress is `progress`
  /// With `paper`: the robustness campaign on the PAM rig (study/campaign.hpp) of this many samples
  /// per controller (the first samples of scenarios/campaigns/rig-robustness.yaml); 0: none.
  std::size_t campaign_samples = 8;
  /// With `paper`: the fault campaign on the PAM rig (docs/campaigns.md "Fault campaigns") of this
  /// many samples per fault kind and controller (the first samples of
  /// scenarios/campaigns/faults-small.yaml) and its section "Fault diagnosis"; 0: none.
  std::size_t fault_samples = 3;
  Progress* progress = nullptr;  ///< runs and figures done / total
};

/// One controller configuration of the study (a type plus optional settings).
struct StudyController {
  std::string label;       ///< row name in Table 2 (e.g. "asofsmc (e,ė all joints)")
  std::string controller;  ///< the scenario's controller section, YAML ("{type: asofsmc, input_set: e-de-all}")
  std::string source;      ///< "paper", "reconstruction of Chang [27]", "baseline", ...
};

/// A study scenario (paper-steps, paper-ellipse) with the study controller's section: its
/// effective_yaml (the run's config.yaml) says exactly what ran.
Scenario study_scenario(const std::string& reference, const StudyController& sc);

/// The controllers of the study: SMC, EAFSMC, FSMC, SOFSMC, ASOFSMC (both input sets),
/// hybrid fuzzy-CMAC + SMC, PID, computed torque, and super-twisting (not in the paper); one
/// Table 2 row each, in this order
/// (src/study/study_list.cpp: a new row is one entry there; say "not in the paper" in its source).
std::vector<StudyController> study_controllers();

struct Table2Row {
  std::string label, source, reference, status, adapts;
  std::size_t rules_per_joint = 0, rules_total = 0;
  double step_ns = 0;
  std::vector<double> rmse, max_e, max_e_after5, tv, hfr;
  /// The late window t ≥ late_from (paper-steps: 5 s, after the transient; paper-ellipse: the last
  /// lap), computed from the log: RMSE and max |e| of e_j, TV of the input (sum of |Δτ_j|).
  double late_from = 0;
  std::vector<double> rmse_late, max_e_late, tv_late;
  std::string abort_reason;
};

/// The marks of a verdict: confirmed, partly, not confirmed (the verdict text starts with one).
inline constexpr const char* kClaimConfirmed = "✓";
inline constexpr const char* kClaimPartly = "partly";
inline constexpr const char* kClaimRefuted = "✗";
inline constexpr const char* kClaimNotJudged = "–";  ///< no data (a study part was not run)

struct Claim {
  std::string claim;     ///< what the paper says (with figure/table)
  std::string evidence;  ///< what we measured (numbers)
  std::string verdict;   ///< "<mark> confirmed", "partly: <what holds, where>", "✗ not confirmed: <why>"
  std::string mark;      ///< kClaimConfirmed | kClaimPartly | kClaimRefuted | kClaimNotJudged
  std::string window;    ///< the reference(s) and time window(s) judged
};

/// The verdict text of a mark and what holds ("✓ confirmed: …", "partly: …", "✗ not confirmed: …").
std::string claim_verdict(const std::string& mark, const std::string& what);

/// The claims of the paper, judged from measured Table 2 rows (pure function: the claims
/// section is generated from these values, never written by hand). `literal` is the
/// paper-literal EAFSMC run (expected to abort). src/study/claims.cpp.
std::vector<Claim> evaluate_claims(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse,
                                   const RunOutcome& literal, const RunOutcome& eafsmc_steps);

/// The paper's claims that have a meaning on the PAM rig model (precision, chattering,
/// robustness against SMC and FSMC, rule count, time cost), judged from the noise-robustness study
/// (null: not run) and the robustness campaign's rows and stats (empty: not run) of the same
/// reproduction; `tolerance` is the campaign's [rad]. Pure function (src/study/claims.cpp).
std::vector<Claim> evaluate_rig_claims(const NoiseRobustnessResult* noise, const std::vector<CampaignRow>& rows,
                                       const std::vector<CampaignStats>& stats, double tolerance);

/// The fault diagnosis's targets (docs/fault-diagnosis.md), judged from a fault campaign's rows
/// (a campaign with a `faults:` section): for every abrupt fault kind detection delay p95 ≤ 20 ms
/// with no run missed, isolation correct in ≥ 95 % of the detected runs, excursion beyond the
/// pre-fault envelope p95 ≤ 0.05 rad; the incipient kinds (encoder-gain, a muscle-leak with a ramp)
/// detected before the tracking error doubles; zero false alarms over the healthy time. One part
/// per fault kind (claim_verdict: which kinds hold, which do not). Pure function
/// (src/study/fault_claims.cpp).
std::vector<Claim> evaluate_fault_claims(const Campaign& c, const std::vector<CampaignRow>& rows);

/// Why FSMC, SOFSMC and ASOFSMC give identical rows on a reference (empty when they differ):
/// from the runs' final controllers (no rule consequent changed) and the largest |s_j| of the logs.
/// Defined in src/study/reproduce.cpp.
struct FsmcFamilyNote {
  bool identical = false;         ///< the three rows are equal
  bool tables_unchanged = false;  ///< SOFSMC's and ASOFSMC's final rule tables equal FSMC's fixed one
  double max_abs_s = 0;           ///< largest |s_j| over the three runs [rad/s]
};

struct ReproduceResult {
  std::vector<Table2Row> steps, ellipse;
  std::vector<Claim> claims;
  std::vector<Claim> rig_claims;               ///< the claims judged on the PAM rig (noise study and campaign)
  FsmcFamilyNote fsmc_family_ellipse;          ///< why the FSMC family's ellipse rows are equal (if they are)
  std::vector<CampaignRow> campaign_rows;      ///< the robustness campaign's rows (empty: not run)
  std::vector<CampaignStats> campaign_stats;   ///< and its stats
  double campaign_tolerance = 0;               ///< its tolerance [rad]
  std::optional<NoiseRobustnessResult> noise;  ///< the noise-robustness study (when run)
  std::size_t campaign_runs = 0;               ///< the robustness campaign's runs (0: not run)
  double campaign_s = 0;                       ///< its wall time
  std::vector<CampaignRow> fault_rows;         ///< the fault campaign's rows (empty: not run)
  std::vector<Claim> fault_claims;             ///< the diagnosis's targets judged on them (evaluate_fault_claims)
  double fault_s = 0;                          ///< its wall time
  double compute_s = 0;                        ///< the paper study's simulations + metrics + data files, no figures
  double figures_s = 0;                        ///< figure rendering
  std::vector<std::filesystem::path> files;    ///< every file written (relative to the folder)
};

/// Runs the study and writes DIR (staged; replaced when complete): with the noise-robustness
/// study also noise_robustness.csv, noise_robustness.md, figures/noise_robustness.{png,svg} and
/// its report section; with the campaigns robustness_campaign.{yaml,csv,md} and
/// fault_campaign.{yaml,csv,md}, fault_campaign_faults.csv, fault_campaign_false_alarms.csv and
/// their sections; with `paper` false only the noise study's (and a report of that section).
/// InputError when both parts are off.
ReproduceResult reproduce(const std::filesystem::path& dir, const ReproduceOptions& opt);

/// Table 2 as markdown / CSV (the report writer, src/study/reproduction_report.cpp).
std::string table2_markdown(const std::vector<Table2Row>& rows);
std::string table2_csv(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse);

}  // namespace pamctl
