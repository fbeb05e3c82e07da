#pragma once
/// @file reproduction_report.hpp
/// The report of `pamctl reproduce` (report.md; report.html is markdown_to_html of it) and the
/// regenerated Table 2 (table2_markdown and table2_csv, declared in study/reproduce.hpp, and
/// noise_robustness_markdown, declared in study/noise_robustness.hpp, are defined in
/// src/study/reproduction_report.cpp). Pure text from measured values: nothing here runs a
/// simulation or draws a figure. It lives in study/ because it words the study's results
/// (Table2Row, Claim, NoiseRobustnessResult); report/ below keeps the generic writers it uses
/// (markdown.hpp, html.hpp, plot.hpp) and includes nothing of study/.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pamctl/study/noise_robustness.hpp"
#include "pamctl/study/reproduce.hpp"

namespace pamctl {

/// A figure of the report: file stem (figures/<stem>.png), name ("Figure 8") and caption.
struct FigureCaption {
  std::string stem, name, text;
};

/// One effective configuration listed at the end of the report.
struct ReportConfig {
  std::string heading;  ///< "paper-steps (SMC)"
  std::string yaml;     ///< the run's config.yaml as written
};

/// What the report says besides the tables and claims of `result`.
struct ReproductionReport {
  const ReproduceResult* result = nullptr;   ///< Table 2 rows, claims, timings
  const Scenario* setup = nullptr;           ///< paper-steps: the Setup line (q(0), Ts, RK4, window)
  const RunOutcome* literal = nullptr;       ///< the paper-literal EAFSMC run (expected to abort)
  bool figures = false;                      ///< list the figures (false: no Figures section)
  std::vector<FigureCaption> captions;       ///< in the report's order
  std::vector<std::filesystem::path> drawn;  ///< every figure file drawn (checked against captions)
  std::filesystem::path figures_dir;         ///< where `drawn` lie (the report links figures/<stem>.png)
  std::vector<ReportConfig> configs;
  const NoiseRobustnessResult* noise = nullptr;  ///< the noise-robustness study (null: not run, no section)
  std::optional<FigureCaption> noise_figure;     ///< its figure (drawn into figures_dir with the others)
  std::string robustness_section;                ///< the robustness campaign's section (markdown; empty: none)
  std::vector<std::string> robustness_stems;     ///< its figures (drawn into figures_dir with the others)
  std::string fault_section;                     ///< the fault campaign's section (markdown; empty: none)
};

/// The caption of the noise-robustness figure (stem kNoiseFigureStem).
FigureCaption noise_robustness_caption(const NoiseRobustnessResult& r);

/// The report section "Noise robustness on the PAM rig": what ran, the figure (when given) with
/// its caption, the table (noise_robustness_markdown) and the runs that did not complete.
std::string noise_robustness_section(const NoiseRobustnessResult& r, const FigureCaption* figure);

/// A claims table (markdown): claim, verdict, window, measured.
std::string claims_markdown(const std::vector<Claim>& claims);

/// The note under the ellipse table when FSMC, SOFSMC and ASOFSMC give identical rows.
std::string fsmc_family_note_markdown(const FsmcFamilyNote& n);

/// "The paper's claims on the PAM rig model": the per-controller numbers the rig verdicts use
/// (noise study, campaign) and the verdicts (result.rig_claims).
std::string rig_claims_section(const NoiseRobustnessResult* noise, const ReproduceResult& result);

/// report.md. Throws std::logic_error when a PNG in `drawn` has no caption or a caption names a
/// figure that was not drawn (figures only). With `noise`, its section follows the figures.
std::string reproduction_report_markdown(const ReproductionReport& r);

}  // namespace pamctl
