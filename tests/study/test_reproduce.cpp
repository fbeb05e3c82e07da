// `pamctl reproduce` (issue 5): every promised file, numbers in the report equal the metrics
// files, the claims are computed from measured values, the HTML is self-contained.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/reproduce.hpp"
#include "pamctl/study/reproduction_report.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
std::string g3(double v) { return format_number(v); }
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && std::ispunct(static_cast<unsigned char>(line[i + 1]))) {
      cur += line[i + 1];
      ++i;
    } else if (line[i] == '|') {
      out.push_back(cur.substr(cur.find_first_not_of(' '), cur.find_last_not_of(' ') - cur.find_first_not_of(' ') + 1));
      cur.clear();
    } else {
      cur += line[i];
    }
  }
  return out;
}

// The study runs once (CTest starts every TEST in its own process); the checks below share it.
fs::path dir_;
const ReproduceResult* result_ = nullptr;
}  // namespace

static void EveryPromisedFileExistsAndIsNonEmpty() {
  std::vector<std::string> files{"report.md",
                                 "report.html",
                                 "table2.md",
                                 "table2.csv",
                                 "table2-ellipse.md",
                                 "noise_robustness.csv",
                                 "noise_robustness.md",
                                 "fault_campaign.yaml",
                                 "fault_campaign.csv",
                                 "fault_campaign.md",
                                 "fault_campaign_faults.csv",
                                 "fault_campaign_false_alarms.csv"};
  for (const char* stem :
       {"noise_robustness", "fig04_smc_tracking_joint1", "fig05_smc_control_joint1", "fig06_smc_tracking_joint2",
        "fig07_smc_control_joint2", "fig08_membership", "fig09_eafsmc_tracking_joint1", "fig10_eafsmc_control_joint1",
        "fig11_eafsmc_tracking_joint2", "fig12_eafsmc_control_joint2", "fig13_ellipse", "fig13b_ellipse_error",
        "adapted_F1", "adapted_B22", "compare_paper-steps_error_1", "compare_paper-ellipse_error_2"})
    for (const char* ext : {".png", ".svg"}) files.push_back(std::string("figures/") + stem + ext);
  for (const auto& sc : study_controllers())
    for (const char* ref : {"paper-steps", "paper-ellipse"})
      for (const char* f : {"log.csv", "metrics.json", "config.yaml"})
        files.push_back(std::string("runs/") + ref + "/" + sc.label + "/" + f);
  files.push_back("runs/paper-steps/eafsmc-paper-literal/aborted.json");
  for (const auto& f : files) {
    ASSERT_TRUE(fs::exists(dir_ / f)) << f;
    EXPECT_GT(fs::file_size(dir_ / f), 50u) << f;
  }
  EXPECT_FALSE(fs::exists(dir_ / "runs/paper-steps/eafsmc-paper-literal/metrics.json"));  // aborted: no result
  EXPECT_GT(result_->compute_s, 0.0);
  EXPECT_GT(result_->figures_s, 0.0);
}

static void ReportNumbersEqualTheMetricsFiles() {
  const std::string report = slurp(dir_ / "report.md");
  std::istringstream in(report);
  std::string line;
  std::size_t checked = 0;
  bool in_steps = false;
  while (std::getline(in, line)) {
    if (line.rfind("## Table 2, regenerated: paper-steps", 0) == 0) in_steps = true;
    if (line.rfind("## Table 2 on the ellipse", 0) == 0) in_steps = false;
    if (!in_steps || line.rfind("| ", 0) != 0 || line.rfind("| controller", 0) == 0) continue;
    const auto c = cells(line);
    const fs::path mj = dir_ / "runs/paper-steps" / c[0] / "metrics.json";
    ASSERT_TRUE(fs::exists(mj)) << c[0];
    std::ifstream f(mj);
    const auto j = nlohmann::json::parse(f);
    if (j["status"] != "ok") continue;
    const auto& J = j["joints"];
    EXPECT_EQ(c[3], std::to_string(j["rule_count"].get<std::size_t>())) << c[0];
    EXPECT_EQ(c[5], g3(J[0]["total_variation"].get<double>()) + " / " + g3(J[1]["total_variation"].get<double>()))
        << c[0];
    EXPECT_EQ(c[6], format_share(J[0]["hf_ratio"].get<double>()) + " / " + format_share(J[1]["hf_ratio"].get<double>()))
        << c[0];
    EXPECT_EQ(c[7], g3(j["controller_median_ns"].get<double>())) << c[0];
    EXPECT_EQ(c[8], g3(J[0]["rmse_rad"].get<double>()) + " / " + g3(J[1]["rmse_rad"].get<double>())) << c[0];
    EXPECT_EQ(c[9], g3(J[0]["max_abs_e_rad"].get<double>()) + " / " + g3(J[1]["max_abs_e_rad"].get<double>())) << c[0];
    ++checked;
  }
  EXPECT_EQ(checked, study_controllers().size());
}

static void HtmlIsSelfContained() {
  const std::string html = slurp(dir_ / "report.html");
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(html.find("src='figures/"), std::string::npos);
  EXPECT_EQ(html.find("src=\"figures/"), std::string::npos);
  EXPECT_NE(html.find("<table>"), std::string::npos);
  EXPECT_NE(html.find("Claims checked"), std::string::npos);
}

static void ClaimsAreComputedFromTheMeasuredValues() {
  ASSERT_GE(result_->claims.size(), 6u);
  const auto& first = result_->claims[0];
  EXPECT_NE(first.claim.find("0.005"), std::string::npos);
  // Every claim has a mark, the verdict starts with it, and it says over which window it was judged.
  for (const auto* list : {&result_->claims, &result_->rig_claims})
    for (const auto& c : *list) {
      EXPECT_TRUE(c.mark == kClaimConfirmed || c.mark == kClaimPartly || c.mark == kClaimRefuted) << c.claim;
      EXPECT_EQ(c.verdict.rfind(c.mark, 0), 0u) << c.verdict;
      EXPECT_FALSE(c.window.empty()) << c.claim;
      EXPECT_FALSE(c.evidence.empty()) << c.claim;
      if (c.mark == kClaimPartly) {  // a partial verdict says which part holds and which does not
        EXPECT_NE(c.verdict.find("holds: "), std::string::npos) << c.verdict;
        EXPECT_NE(c.verdict.find("Does not hold: "), std::string::npos) << c.verdict;
      }
    }
  // The chattering and precision claims are judged on both references, the latter on a late
  // window too, against the comparator the claim names (FSMC).
  const Claim& chat = result_->claims[1];
  EXPECT_NE(chat.evidence.find("paper-steps"), std::string::npos);
  EXPECT_NE(chat.evidence.find("paper-ellipse"), std::string::npos);
  const Claim& ell = result_->claims[4];
  EXPECT_NE(ell.claim.find("FSMC on the ellipse"), std::string::npos);
  EXPECT_NE(ell.evidence.find("FSMC "), std::string::npos);
  EXPECT_NE(ell.window.find("last lap t ≥ 10 s"), std::string::npos) << ell.window;
  const Table2Row* e_ea = nullptr;
  for (const auto& r : result_->ellipse)
    if (r.label == "eafsmc") e_ea = &r;
  ASSERT_NE(e_ea, nullptr);
  EXPECT_DOUBLE_EQ(e_ea->late_from, 10.0);
  EXPECT_NE(ell.evidence.find("last lap: EAFSMC " + g3(e_ea->rmse_late[0]) + " / " + g3(e_ea->rmse_late[1])),
            std::string::npos)
      << ell.evidence;
  // Re-evaluate with a doctored EAFSMC row: the verdict follows the numbers.
  auto steps = result_->steps;
  auto ellipse = result_->ellipse;
  for (auto& r : steps)
    if (r.label == "eafsmc") r.max_e_late = {0.02, 0.03};
  RunOutcome literal;
  literal.sim.aborted = true;
  literal.sim.abort_reason = "test";
  const auto doctored = evaluate_claims(steps, ellipse, literal, RunOutcome{});
  EXPECT_NE(doctored[0].mark, kClaimConfirmed);
  EXPECT_NE(doctored[0].verdict.find("Does not hold: tuned gains on paper-steps (0.03 rad)"), std::string::npos)
      << doctored[0].verdict;
  EXPECT_NE(doctored[0].evidence.find("0.02 / 0.03"), std::string::npos) << doctored[0].evidence;
  EXPECT_EQ(doctored[5].mark, kClaimRefuted);  // the literal run aborted
  for (auto& r : steps)
    if (r.label == "eafsmc") r.max_e_late = {0.001, 0.002};
  for (auto& r : steps)
    if (r.label == "eafsmc-printed-gains") r.max_e_late = {0.001, 0.001};
  for (auto& r : ellipse)
    if (r.label == "eafsmc") r.max_e_late = r.max_e_after5 = {0.001, 0.001};
  EXPECT_EQ(evaluate_claims(steps, ellipse, literal, RunOutcome{})[0].mark, kClaimConfirmed);
  for (auto& r : ellipse)  // EAFSMC worse than every comparator everywhere: refuted
    if (r.label == "eafsmc") r.rmse = r.rmse_late = {1.0, 1.0};
  EXPECT_EQ(evaluate_claims(steps, ellipse, literal, RunOutcome{})[4].mark, kClaimRefuted);
  // The report lists the claims with the verdicts computed here, marks and windows included.
  const std::string report = slurp(dir_ / "report.md");
  for (const auto* list : {&result_->claims, &result_->rig_claims})
    for (const auto& c : *list)
      EXPECT_NE(report.find(markdown_row({c.claim, c.verdict, c.window, c.evidence})), std::string::npos) << c.claim;
  // The rule-count formula with superscripts, not carets.
  EXPECT_EQ(report.find("k^"), std::string::npos);
  EXPECT_NE(report.find("(m+1)kᵐ + k against m k²ᵐ"), std::string::npos);
}

/// The rig claims: a section in the report and rows at the top, every number the noise study's
/// or the campaign's of the same run.
static void RigClaimsUseTheRunsNumbers() {
  ASSERT_TRUE(result_->noise.has_value());
  const auto& n = *result_->noise;
  ASSERT_EQ(result_->rig_claims.size(), 6u);
  // A pure function of the run's data.
  const auto again =
      evaluate_rig_claims(&n, result_->campaign_rows, result_->campaign_stats, result_->campaign_tolerance);
  ASSERT_EQ(again.size(), result_->rig_claims.size());
  for (std::size_t i = 0; i < again.size(); ++i) {
    EXPECT_EQ(again[i].evidence, result_->rig_claims[i].evidence);
    EXPECT_EQ(again[i].verdict, result_->rig_claims[i].verdict);
  }
  const std::size_t ea =
      static_cast<std::size_t>(std::find(n.controllers.begin(), n.controllers.end(), "eafsmc") - n.controllers.begin());
  ASSERT_LT(ea, n.controllers.size());
  const NoiseRun& r0 = n.at(ea, 0, 0);
  ASSERT_EQ(r0.status, "ok");
  const CampaignStats* st = nullptr;
  for (const auto& s : result_->campaign_stats)
    if (s.controller == "eafsmc") st = &s;
  ASSERT_NE(st, nullptr);
  const Claim& precision = result_->rig_claims[1];
  EXPECT_NE(precision.evidence.find("worst-joint RMSE EAFSMC " + g3(std::max(r0.rmse[0], r0.rmse[1]))),
            std::string::npos)
      << precision.evidence;
  EXPECT_NE(precision.evidence.find("campaign p50 worst-joint RMSE: EAFSMC " + g3(st->quantiles[0][1])),
            std::string::npos)
      << precision.evidence;
  const Claim& chat = result_->rig_claims[2];
  EXPECT_NE(chat.evidence.find("campaign p50 TV(u) summed over joints: EAFSMC " + g3(st->quantiles[2][1])),
            std::string::npos)
      << chat.evidence;
  const Claim& robust = result_->rig_claims[3];
  char share[32];
  std::snprintf(share, sizeof share, "%.1f %%",
                100.0 * static_cast<double>(st->within) / static_cast<double>(st->runs));
  EXPECT_NE(robust.evidence.find(std::string("EAFSMC ") + share + " of " + std::to_string(st->runs) + " rigs"),
            std::string::npos)
      << robust.evidence;
  EXPECT_NE(result_->rig_claims[4].evidence.find("EAFSMC " + std::to_string(r0.rules_per_joint)), std::string::npos);
  // Doctored data: an EAFSMC that beats every rival over the sampled rigs and in the noise study.
  auto stats = result_->campaign_stats;
  for (auto& s : stats)
    if (s.controller == "eafsmc") {
      s.quantiles[0][1] = 1e-9;
      s.quantiles[2][1] = 1e-9;
    }
  NoiseRobustnessResult nd = n;
  for (auto& run : nd.runs)
    if (run.controller == "eafsmc" && run.status == "ok") {
      run.rmse.assign(run.rmse.size(), 1e-9);
      run.tv.assign(run.tv.size(), 1e-9);
    }
  const auto best = evaluate_rig_claims(&nd, result_->campaign_rows, stats, result_->campaign_tolerance);
  EXPECT_EQ(best[1].mark, kClaimConfirmed) << best[1].verdict;
  EXPECT_EQ(best[2].mark, kClaimConfirmed) << best[2].verdict;
  // Time cost: judged by the per-cell ratios of runs taken side by side. Doctored steps: EAFSMC
  // half of every comparator's in each cell, while the machine's speed drifts ×5 over the cells.
  NoiseRobustnessResult nt = n;
  for (auto& run : nt.runs) {
    const double drift = 1.0 + 4.0 * run.sigma_counts / n.sigma_counts.back() + (run.reference == "steps" ? 0.5 : 0.0);
    run.step_ns = (run.controller == "eafsmc" ? 100.0 : 200.0) * drift;
  }
  const auto cheap = evaluate_rig_claims(&nt, result_->campaign_rows, stats, result_->campaign_tolerance);
  EXPECT_EQ(cheap[5].mark, kClaimConfirmed) << cheap[5].verdict;
  EXPECT_NE(cheap[5].verdict.find("EAFSMC / fsmc 0.5 side by side, the median of"), std::string::npos)
      << cheap[5].verdict;
  // FSMC 10 % cheaper than EAFSMC in every cell: that part does not hold, the others still do.
  for (auto& run : nt.runs)
    if (run.controller == "fsmc") run.step_ns *= 0.45;
  const auto dear = evaluate_rig_claims(&nt, result_->campaign_rows, stats, result_->campaign_tolerance);
  EXPECT_EQ(dear[5].mark, kClaimPartly) << dear[5].verdict;
  EXPECT_NE(dear[5].verdict.find("Does not hold: against fsmc"), std::string::npos) << dear[5].verdict;
  EXPECT_NE(dear[5].verdict.find("EAFSMC / fsmc 1.11 side by side"), std::string::npos) << dear[5].verdict;
  // The report: rows at the top (before Table 2) and the section after the campaign's.
  const std::string md = slurp(dir_ / "report.md");
  const auto top = md.find("### On the PAM rig model");
  const auto section = md.find("## The paper's claims on the PAM rig model");
  ASSERT_NE(top, std::string::npos);
  ASSERT_NE(section, std::string::npos);
  EXPECT_LT(top, md.find("## Table 2, regenerated"));
  EXPECT_GT(section, md.find("## Robustness campaign on the PAM rig"));
  EXPECT_NE(md.find(markdown_row({result_->rig_claims[1].claim, result_->rig_claims[1].verdict,
                                  result_->rig_claims[1].window, result_->rig_claims[1].evidence})),
            std::string::npos);
  EXPECT_NE(md.find("| eafsmc | " + g3(std::max(r0.rmse[0], r0.rmse[1])) + " |", section), std::string::npos);
}

/// The error figures (4, 6, 9, 11) draw a panel after the transient with the claim's band.
static void ErrorFiguresDrawTheBandPanel() {
  for (const char* stem : {"fig04_smc_tracking_joint1", "fig06_smc_tracking_joint2", "fig09_eafsmc_tracking_joint1",
                           "fig11_eafsmc_tracking_joint2"}) {
    ASSERT_TRUE(fs::exists(dir_ / "figures" / (std::string(stem) + ".png"))) << stem;
    const std::string svg = slurp(dir_ / "figures" / (std::string(stem) + ".svg"));
    EXPECT_NE(svg.find("(c) tracking error after the transient"), std::string::npos) << stem;
    EXPECT_NE(svg.find("±0.005 rad (claim)"), std::string::npos) << stem;
  }
  // The torque figures are not error figures: no band there.
  EXPECT_EQ(slurp(dir_ / "figures/fig10_eafsmc_control_joint1.svg").find("(claim)"), std::string::npos);
}

/// FSMC, SOFSMC and ASOFSMC: equal ellipse rows come with the reason, from the run.
static void FsmcFamilyEllipseRowsAreExplained() {
  const auto& n = result_->fsmc_family_ellipse;
  const std::string md = slurp(dir_ / "report.md");
  const Table2Row *f = nullptr, *a = nullptr;
  for (const auto& r : result_->ellipse) {
    if (r.label == "fsmc") f = &r;
    if (r.label == "asofsmc") a = &r;
  }
  ASSERT_TRUE(f && a);
  EXPECT_EQ(n.identical, f->rmse == a->rmse && f->tv == a->tv);
  if (n.identical) {
    EXPECT_NE(md.find(fsmc_family_note_markdown(n)), std::string::npos);
    EXPECT_GT(n.max_abs_s, 0.0);
  } else {
    EXPECT_EQ(md.find("give identical rows here"), std::string::npos);
  }
}

namespace {
/// The text between every `open` and the next `close` removed (both included).
std::string without(std::string s, const std::string& open, const std::string& close) {
  for (auto a = s.find(open); a != std::string::npos; a = s.find(open, a)) {
    const auto b = s.find(close, a);
    s.erase(a, b == std::string::npos ? std::string::npos : b + close.size() - a);
  }
  return s;
}
bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
    i += n;
  }
  return true;
}
std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

/// report.md's tables have the header's number of cells on every row, so do report.html's, and
/// nothing but the rendered text is left: no markdown, no template words, no placeholders.
/// `noise`: with the rig's studies (the noise-robustness study and the robustness campaign).
static void ReportRendersRight(const fs::path& dir, bool figures, bool noise) {
  const std::string md = slurp(dir / "report.md"), html = slurp(dir / "report.html");
  {  // markdown: count the unescaped pipes of each table line (outside code blocks)
    std::istringstream in(md);
    std::string line;
    bool code = false;
    long header = -1;
    std::size_t tables = 0;
    while (std::getline(in, line)) {
      if (line.rfind("```", 0) == 0) code = !code;
      if (code || line.empty() || line[0] != '|') {
        header = -1;
        continue;
      }
      long pipes = 0;
      for (std::size_t i = 0; i < line.size(); ++i) {
        if (line[i] == '\\')
          ++i;
        else if (line[i] == '|')
          ++pipes;
      }
      if (header < 0) {
        header = pipes;
        ++tables;
      }
      EXPECT_EQ(pipes, header) << line;
    }
    // claims, Table 2 on both references; noise robustness, the campaign's keys and its summary
    // + the rig claims at the top and the rig section's table, the fault campaign's per-fault table
    EXPECT_EQ(tables, noise ? 9u : 3u);
  }
  std::size_t tables = 0;
  for (auto a = html.find("<table>"); a != std::string::npos; a = html.find("<table>", a + 1)) {
    const std::string table = html.substr(a, html.find("</table>", a) - a);
    std::size_t header = 0, rows = 0;
    for (auto r = table.find("<tr>"); r != std::string::npos; r = table.find("<tr>", r + 1)) {
      const std::string row = table.substr(r, table.find("</tr>", r) - r);
      const std::size_t n = count(row, "<th") + count(row, "<td");
      if (rows++ == 0) header = n;
      EXPECT_EQ(n, header) << row;
    }
    EXPECT_GE(header, 2u);  // the campaign's key table has two columns
    // header + 7 claims, header + 10 controllers, header + 2 × 9 controller types, header + 6 keys,
    // header + 11 fault kinds
    EXPECT_GE(rows, 7u);
    ++tables;
  }
  EXPECT_EQ(tables, noise ? 9u : 3u);
  EXPECT_EQ(md.find("## Noise robustness on the PAM rig") != std::string::npos, noise);
  // The visible text: no style sheet, no configuration listings (they are the files as written),
  // no image data.
  const std::string text = without(without(without(html, "<style>", "</style>"), "<pre>", "</pre>"), "data:", "\"");
  for (const char* left : {"**", "__", "gnuplot_quote", "SPEC", "{", "}", "\\|", "||", "e+0", "e-0"})
    EXPECT_EQ(text.find(left), std::string::npos)
        << "'" << left << "' at: " << text.substr(std::max<std::size_t>(text.find(left), 80) - 80, 160);
  // Not even the configuration listings cite a document the user does not have.
  EXPECT_EQ(without(html, "data:", "\"").find("SPEC"), std::string::npos);
  EXPECT_NE(text.find("q(0) = (0.5, 0.5) rad"), std::string::npos);
  EXPECT_NE(text.find("<td>eafsmc</td>"), std::string::npos);
  EXPECT_NE(text.find("<strong>aborted</strong>"), std::string::npos);  // the paper-literal run
  if (!figures) {
    EXPECT_EQ(html.find("<img"), std::string::npos);
    return;
  }
  // The SVG copies are text: valid UTF-8 (a Latin-1 byte in a gnuplot title once broke them).
  std::size_t svgs = 0;
  for (const auto& e : fs::directory_iterator(dir / "figures"))
    if (e.path().extension() == ".svg") {
      EXPECT_TRUE(valid_utf8(slurp(e.path()))) << e.path();
      ++svgs;
    }
  const std::size_t n_figs = noise ? 24u : 21u;  // + the noise figure and the campaign's two
  EXPECT_EQ(svgs, n_figs);
  // Every figure embedded with its caption, in the paper's order (Figure 8 between 7 and 9).
  EXPECT_EQ(count(html, "<img src=\"data:image/png;base64,"), n_figs);
  EXPECT_EQ(count(html, "<img"), n_figs);
  std::size_t last = 0;
  for (int n = 4; n <= 13; ++n) {
    const std::string fig = "<img src=\"data:image/png;base64,", cap = "<em>Figure " + std::to_string(n) + ": ";
    const auto at = html.find(cap);
    ASSERT_NE(at, std::string::npos) << cap;
    EXPECT_GT(at, last) << "Figure " << n << " out of order";
    EXPECT_NE(html.rfind(fig, at), std::string::npos);
    EXPECT_NE(html.find("alt=\"Figure " + std::to_string(n) + "\""), std::string::npos);
    last = at;
  }
  EXPECT_NE(html.find("Figure 10: EAFSMC (tuned gains, errata E3/E4, G1), joint 1 on paper-steps. (a) control torque"),
            std::string::npos);
  if (noise) {  // the noise figure in its own section, after the figures, before the configurations
    EXPECT_LT(html.find("<em>Figure 13 (b): "), html.find("<em>Noise robustness: not in the paper"));
  }
}

namespace {
/// The noise-robustness study on a reduced grid (every controller type, two noise levels, short
/// runs): the full grid is the main job's (test_noise_robustness.cpp checks the study itself).
ReproduceOptions with_reduced_noise_grid() {
  ReproduceOptions opt;
  opt.noise.sigma_counts = {0, 2};
  opt.noise.steps_duration = 4;
  opt.noise.sinusoid_duration = 4;
  opt.noise.sinusoid_metrics_from = 1;
  opt.campaign_samples = 1;  // one rig per controller (the main job runs 8)
  opt.fault_samples = 1;     // one draw per fault kind and controller (the main job runs 3)
  return opt;
}
}  // namespace

static void RobustnessCampaignIsTheRigCampaignsFirstSamples() {
  EXPECT_EQ(result_->campaign_runs, tracking_controller_types().size());
  const Campaign small = load_campaign(dir_ / "robustness_campaign.yaml");
  const Campaign full = load_campaign(fs::path(PAMCTL_SOURCE_DIR) / "scenarios/campaigns/rig-robustness.yaml");
  ASSERT_EQ(small.controllers, full.controllers);
  ASSERT_EQ(campaign_csv_header(small), campaign_csv_header(full));
  for (std::size_t i = 0; i < small.run_count(); ++i)
    EXPECT_EQ(campaign_settings(small, i), campaign_settings(full, i));
  // Its rows are the full campaign's rows (the bases differ only in name and description).
  const std::string csv = slurp(dir_ / "robustness_campaign.csv");
  const std::size_t a = csv.find('\n') + 1;
  EXPECT_EQ(csv.substr(a, csv.find('\n', a) - a), campaign_csv_row(full, run_campaign_index(full, 0)));
  const std::string md = slurp(dir_ / "report.md");
  EXPECT_NE(md.find("## Robustness campaign on the PAM rig (not in the paper)"), std::string::npos);
  EXPECT_NE(md.find("figures/robustness_campaign_boxplots.png"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "figures/robustness_campaign_ecdf_max_abs_e.png"));
}

namespace {
/// A CSV file's rows (no quoted commas in the fault tables: the magnitudes are plain numbers).
std::vector<std::map<std::string, std::string>> csv_rows(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::string line;
  std::vector<std::string> head;
  std::vector<std::map<std::string, std::string>> out;
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::string cur;
    for (char ch : l)
      if (ch == ',') {
        v.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    v.push_back(cur);
    return v;
  };
  while (std::getline(in, line)) {
    if (head.empty()) {
      head = split(line);
      continue;
    }
    const auto v = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < head.size() && i < v.size(); ++i) row[head[i]] = v[i];
    out.push_back(row);
  }
  return out;
}
double num(const std::map<std::string, std::string>& row, const std::string& key) {
  const auto it = row.find(key);
  return it == row.end() || it->second.empty() ? NAN : std::strtod(it->second.c_str(), nullptr);
}
/// The label the tables give a fault row of summary_faults.csv.
std::string fault_label(const std::map<std::string, std::string>& r) {
  return r.at("fault") + (r.at("fault") == "supply-loss" ? std::string() : " j" + r.at("joint")) +
         (r.at("muscle").empty() ? "" : " " + r.at("muscle"));
}
/// Whether the verdict says `label` holds (in its "holds" part, or a ✓), does not (its "Does not
/// hold" part, or a ✗), or names it nowhere (-1).
int verdict_of(const Claim& c, const std::string& label) {
  const std::string key = label + " (";
  const auto at = c.verdict.find(key);
  if (at == std::string::npos) return -1;
  if (c.mark == kClaimConfirmed) return 1;
  if (c.mark == kClaimRefuted) return 0;
  const auto no = c.verdict.find("Does not hold: ");
  return at < no ? 1 : 0;
}
}  // namespace

static void FaultVerdictsFollowTheFalseAlarms(const std::string& md, std::size_t section);

/// The fault campaign is faults-small.yaml's first samples: the same runs.
static void FaultCampaignIsFaultsSmallsFirstSamples() {
  const Campaign small = load_campaign(dir_ / "fault_campaign.yaml");
  const Campaign full = load_campaign(fs::path(PAMCTL_SOURCE_DIR) / "scenarios/campaigns/faults-small.yaml");
  ASSERT_EQ(small.controllers, full.controllers);
  ASSERT_EQ(small.fault_points(), full.fault_points());
  ASSERT_EQ(campaign_csv_header(small), campaign_csv_header(full));
  EXPECT_EQ(result_->fault_rows.size(), small.run_count());
  // Run (fault f, sample k, controller c) is faults-small's run of the same fault, sample and controller.
  for (std::size_t i = 0; i < small.run_count(); ++i) {
    const CampaignRunId id = campaign_run_id(small, i);
    const std::size_t j = (id.fault * full.samples + id.sample) * full.controllers.size() + id.controller;
    EXPECT_EQ(campaign_settings(small, i), campaign_settings(full, j)) << i;
    EXPECT_EQ(campaign_fault_point(small, i).scenario_faults, campaign_fault_point(full, j).scenario_faults) << i;
  }
  const std::string runs = slurp(dir_ / "fault_campaign.csv");
  const std::size_t a = runs.find('\n') + 1;
  EXPECT_EQ(runs.substr(a, runs.find('\n', a) - a), campaign_csv_row(full, run_campaign_index(full, 0)));
  EXPECT_EQ(slurp(dir_ / "fault_campaign_faults.csv"), campaign_fdi_csv(small, result_->fault_rows));
}

/// The fault-diagnosis section: a row per fault kind with the per-fault table's numbers
/// (fault_campaign_faults.csv), and verdicts that follow them kind by kind.
static void FaultSectionFollowsItsTable() {
  const Campaign small = load_campaign(dir_ / "fault_campaign.yaml");
  std::vector<std::map<std::string, std::string>> kinds;
  for (const auto& r : csv_rows(dir_ / "fault_campaign_faults.csv"))
    if (r.at("controller") == "all") kinds.push_back(r);
  std::size_t cases = 0;
  for (const auto& f : small.faults) cases += f.type == "none" ? 0 : 1;
  ASSERT_EQ(kinds.size(), cases);
  const std::string md = slurp(dir_ / "report.md");
  const auto section = md.find("## Fault diagnosis on the PAM rig (not in the paper)");
  ASSERT_NE(section, std::string::npos);
  EXPECT_GT(section, md.find("## The paper's claims on the PAM rig model"));
  EXPECT_LT(section, md.find("## Effective configurations"));
  for (const auto& k : kinds) {
    const auto row = md.find("\n| " + fault_label(k) + " | ", section);
    ASSERT_NE(row, std::string::npos) << fault_label(k);
    const auto c = cells(md.substr(row + 1, md.find('\n', row + 1) - row - 1));
    ASSERT_EQ(c.size(), 7u);
    EXPECT_EQ(c[2].substr(0, c[2].find(' ')), k.at("runs"));
    EXPECT_EQ(c[3].substr(0, c[3].find(' ')), k.at("detected"));
    const std::string delay =
        k.at("delay_ms_p95").empty() ? "—" : g3(num(k, "delay_ms_p50")) + " / " + g3(num(k, "delay_ms_p95"));
    EXPECT_EQ(c[4], delay);
    if (!k.at("excursion_mrad_p95").empty()) {
      EXPECT_EQ(c[6], g3(1e-3 * num(k, "excursion_mrad_p50")) + " / " + g3(1e-3 * num(k, "excursion_mrad_p95")));
    }
  }

  // The verdicts, kind by kind, against the table's numbers.
  const auto& claims = result_->fault_claims;
  ASSERT_EQ(claims.size(), 5u);
  std::size_t judged = 0;
  for (const auto& k : kinds) {
    const bool incipient = !k.at("before_doubling_share").empty() || !k.at("neither_detected_nor_doubled").empty();
    const bool clean = k.at("failed") == "0" && k.at("alarm_before_onset") == "0";
    const std::string label = fault_label(k);
    if (incipient) {
      const int v = verdict_of(claims[3], label);
      ASSERT_NE(v, -1) << label << ": " << claims[3].verdict;
      EXPECT_EQ(v == 1, clean && num(k, "before_doubling_share") == 1.0 && k.at("neither_detected_nor_doubled") == "0")
          << claims[3].verdict;
      for (std::size_t t = 0; t < 3; ++t) EXPECT_EQ(verdict_of(claims[t], label), -1) << claims[t].verdict;
      ++judged;
      continue;
    }
    const bool delay = clean && k.at("missed") == "0" && num(k, "detected") > 0 && num(k, "delay_ms_p95") <= 20.0;
    const bool isolation = num(k, "detected") > 0 && num(k, "isolation_share") >= 0.95;
    const bool excursion = clean && num(k, "excursion_mrad_p95") <= 50.0;
    const int v0 = verdict_of(claims[0], label), v1 = verdict_of(claims[1], label), v2 = verdict_of(claims[2], label);
    ASSERT_TRUE(v0 != -1 && v1 != -1 && v2 != -1) << label;
    EXPECT_EQ(v0 == 1, delay) << label << ": " << claims[0].verdict;
    EXPECT_EQ(v1 == 1, isolation) << label << ": " << claims[1].verdict;
    EXPECT_EQ(v2 == 1, excursion) << label << ": " << claims[2].verdict;
    ++judged;
  }
  EXPECT_EQ(judged, kinds.size());
  FaultVerdictsFollowTheFalseAlarms(md, section);
}

/// The false alarms: the CSV's count and the claim's mark; the section lists every verdict; a
/// doctored campaign gets other verdicts.
static void FaultVerdictsFollowTheFalseAlarms(const std::string& md, std::size_t section) {
  const Campaign small = load_campaign(dir_ / "fault_campaign.yaml");
  const auto& claims = result_->fault_claims;
  // The false alarms: the CSV's count over all controllers, and the claim's mark with it.
  const auto fa = csv_rows(dir_ / "fault_campaign_false_alarms.csv");
  ASSERT_FALSE(fa.empty());
  ASSERT_EQ(fa[0].at("controller"), "all");
  const double alarms = num(fa[0], "false_alarms") + num(fa[0], "false_alarms_before_onset");
  EXPECT_EQ(claims[4].mark, alarms == 0 ? kClaimConfirmed : kClaimRefuted) << claims[4].verdict;
  const double hours = (num(fa[0], "healthy_s") + num(fa[0], "pre_onset_s")) / 3600.0;
  EXPECT_NE(md.find("False alarms: " + g3(alarms) + " in " + g3(hours) + " h of healthy time", section),
            std::string::npos);
  // Each verdict in the section, as computed; marks and windows as the paper's claims have them.
  for (const auto& c : claims) {
    EXPECT_NE(md.find("- " + markdown_text(c.claim + ": " + c.verdict), section), std::string::npos) << c.claim;
    EXPECT_EQ(c.verdict.rfind(c.mark, 0), 0u) << c.verdict;
    EXPECT_FALSE(c.window.empty());
    EXPECT_FALSE(c.evidence.empty());
  }

  // Doctored rows: every fault found 1 ms after its onset, named right, no excursion: the three
  // abrupt targets hold for every kind; one false alarm in a healthy run refutes the last.
  auto rows = result_->fault_rows;
  for (auto& r : rows) {
    const CampaignFaultPoint p = campaign_fault_point(small, r.index);
    if (!r.has_metrics() || p.type == "none") continue;
    r.fdi.detected = true;
    r.fdi.detection_s = p.onset_s + 1e-3;
    r.fdi.isolation_correct = 1;
    r.fdi.false_alarm = 0;
    r.fdi.excursion_rad = 1e-3;
  }
  for (auto& r : rows)
    if (r.has_metrics() && r.fault == "none") {
      r.fdi.detected = true;
      r.fdi.false_alarm = 1;
      break;
    }
  const auto doctored = evaluate_fault_claims(small, rows);
  ASSERT_EQ(doctored.size(), 5u);
  bool all_completed = true;
  for (const auto& r : result_->fault_rows) all_completed = all_completed && r.has_metrics();
  for (std::size_t t = 0; t < 3 && all_completed; ++t)
    EXPECT_EQ(doctored[t].mark, kClaimConfirmed) << doctored[t].verdict;
  EXPECT_EQ(doctored[4].mark, kClaimRefuted) << doctored[4].verdict;
}

static void NoiseFilesMatchTheReport() {
  ASSERT_TRUE(result_->noise.has_value());
  const auto& n = *result_->noise;
  EXPECT_EQ(n.controllers.size(), tracking_controller_types().size());
  EXPECT_EQ(slurp(dir_ / "noise_robustness.csv"), noise_robustness_csv(n));
  EXPECT_EQ(slurp(dir_ / "noise_robustness.md"), noise_robustness_markdown(n));
  EXPECT_NE(slurp(dir_ / "report.md").find(noise_robustness_markdown(n)), std::string::npos);
}

TEST(Reproduce, WholeStudy) {
  dir_ = fs::temp_directory_path() / "pamctl_reproduce_test";
  fs::remove_all(dir_);
  const ReproduceResult r = reproduce(dir_, with_reduced_noise_grid());
  result_ = &r;
  {
    SCOPED_TRACE("EveryPromisedFileExistsAndIsNonEmpty");
    EveryPromisedFileExistsAndIsNonEmpty();
  }
  {
    SCOPED_TRACE("ReportNumbersEqualTheMetricsFiles");
    ReportNumbersEqualTheMetricsFiles();
  }
  {
    SCOPED_TRACE("HtmlIsSelfContained");
    HtmlIsSelfContained();
  }
  {
    SCOPED_TRACE("ClaimsAreComputedFromTheMeasuredValues");
    ClaimsAreComputedFromTheMeasuredValues();
  }
  {
    SCOPED_TRACE("ReportRendersRight");
    ReportRendersRight(dir_, true, true);
  }
  {
    SCOPED_TRACE("NoiseFilesMatchTheReport");
    NoiseFilesMatchTheReport();
  }
  {
    SCOPED_TRACE("RobustnessCampaignIsTheRigCampaignsFirstSamples");
    RobustnessCampaignIsTheRigCampaignsFirstSamples();
  }
  {
    SCOPED_TRACE("RigClaimsUseTheRunsNumbers");
    RigClaimsUseTheRunsNumbers();
  }
  {
    SCOPED_TRACE("FaultCampaignIsFaultsSmallsFirstSamples");
    FaultCampaignIsFaultsSmallsFirstSamples();
  }
  {
    SCOPED_TRACE("FaultSectionFollowsItsTable");
    FaultSectionFollowsItsTable();
  }
  {
    SCOPED_TRACE("ErrorFiguresDrawTheBandPanel");
    ErrorFiguresDrawTheBandPanel();
  }
  {
    SCOPED_TRACE("FsmcFamilyEllipseRowsAreExplained");
    FsmcFamilyEllipseRowsAreExplained();
  }
  result_ = nullptr;
}

TEST(Reproduce, ReportRendersRightWithoutFigures) {
  const auto dir = fs::temp_directory_path() / "pamctl_reproduce_nofig";
  fs::remove_all(dir);
  ReproduceOptions opt;
  opt.figures = false;
  opt.noise_robustness = false;  // the study skipped: no section, no files
  opt.campaign_samples = 0;      // and the campaigns
  opt.fault_samples = 0;
  const ReproduceResult r = reproduce(dir, opt);
  ReportRendersRight(dir, false, false);
  EXPECT_FALSE(fs::exists(dir / "noise_robustness.csv"));
  EXPECT_FALSE(fs::exists(dir / "robustness_campaign.csv"));
  EXPECT_FALSE(fs::exists(dir / "fault_campaign.csv"));
  EXPECT_FALSE(fs::exists(dir / "fault_campaign_faults.csv"));
  EXPECT_TRUE(r.fault_claims.empty());
  EXPECT_EQ(slurp(dir / "report.md").find("Robustness campaign"), std::string::npos);
  EXPECT_EQ(slurp(dir / "report.md").find("Fault diagnosis"), std::string::npos);
}

TEST(Reproduce, NoiseStudyAlone) {
  const auto dir = fs::temp_directory_path() / "pamctl_reproduce_noise_only";
  fs::remove_all(dir);
  ReproduceOptions opt = with_reduced_noise_grid();
  opt.paper = false;
  const ReproduceResult r = reproduce(dir, opt);
  ASSERT_TRUE(r.noise.has_value());
  EXPECT_TRUE(r.steps.empty());
  for (const char* f : {"report.md", "report.html", "noise_robustness.csv", "noise_robustness.md",
                        "figures/noise_robustness.png", "figures/noise_robustness.svg"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  for (const char* f : {"table2.csv", "runs"}) EXPECT_FALSE(fs::exists(dir / f)) << f;
  const std::string md = slurp(dir / "report.md");
  EXPECT_NE(md.find("## Noise robustness on the PAM rig"), std::string::npos);
  EXPECT_NE(md.find("![Noise robustness](figures/noise_robustness.png)"), std::string::npos);
  EXPECT_NE(slurp(dir / "report.html").find("data:image/png;base64,"), std::string::npos);
  ReproduceOptions none;
  none.paper = false;
  none.noise_robustness = false;
  EXPECT_THROW((void)reproduce(fs::temp_directory_path() / "pamctl_reproduce_nothing", none), InputError);
  fs::remove_all(dir);
}

TEST(ReproduceCli, PrintsWhereTheReportIsAndTheTiming) {
  const auto dir = fs::temp_directory_path() / "pamctl_reproduce_cli";
  fs::remove_all(dir);
  const std::string cmd = std::string(PAMCTL_CLI) + " reproduce --no-figures --no-noise --no-campaign --no-faults -o " +
                          dir.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int st = pclose(p);
  ASSERT_EQ(WEXITSTATUS(st), 0) << out;
  EXPECT_NE(out.find("s paper study (simulations, metrics, data)"), std::string::npos) << out;
  EXPECT_NE(out.find("s total"), std::string::npos) << out;
  EXPECT_NE(out.find((dir / "report.md").string()), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "noise_robustness.csv"));  // --no-noise
  EXPECT_FALSE(fs::exists(dir / "fault_campaign.csv"));    // --no-faults
  EXPECT_EQ(out.find("Fault diagnosis against its targets"), std::string::npos) << out;
  // --noise-only and --no-noise together: a usage error.
  const std::string both =
      std::string(PAMCTL_CLI) + " reproduce --noise-only --no-noise -o " + dir.string() + "-x 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(both.c_str())), 2);
  EXPECT_FALSE(fs::exists(dir.string() + "-x"));
}

// The rig claims without data: each one says so (mark "–"), none is judged from nothing.
TEST(Claims, RigClaimsWithoutDataAreNotJudged) {
  const auto none = evaluate_rig_claims(nullptr, {}, {}, 0.05);
  ASSERT_EQ(none.size(), 6u);
  for (const auto& c : none) {
    EXPECT_EQ(c.mark, kClaimNotJudged) << c.claim;
    EXPECT_EQ(c.verdict.rfind(kClaimNotJudged, 0), 0u) << c.verdict;
    EXPECT_NE(c.claim.find("on the PAM rig"), std::string::npos);
  }
  NoiseRobustnessResult empty;  // a study with no noise level: as if not run
  EXPECT_EQ(evaluate_rig_claims(&empty, {}, {}, 0.05)[1].mark, kClaimNotJudged);
}

// The verdict text of each mark.
TEST(Claims, VerdictStartsWithItsMark) {
  EXPECT_EQ(claim_verdict(kClaimConfirmed, ""), "✓ confirmed");
  EXPECT_EQ(claim_verdict(kClaimPartly, "holds: a. Does not hold: b"), "partly: holds: a. Does not hold: b");
  EXPECT_EQ(claim_verdict(kClaimRefuted, "x"), "✗ not confirmed: x");
}
