#include "pamctl/study/reproduction_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "pamctl/report/markdown.hpp"

namespace pamctl {

namespace {
std::string fmt(double v) { return format_number(v); }
}  // namespace

std::string table2_markdown(const std::vector<Table2Row>& rows) {
  const std::vector<std::string> header{"controller",
                                        "source",
                                        "tuning (what adapts)",
                                        "rules per joint",
                                        "rules total",
                                        "TV(τ) j1 / j2 [N m]",
                                        "HFR(τ) j1 / j2",
                                        "step [ns]",
                                        "RMSE j1 / j2 [rad]",
                                        "max |e| j1 / j2 [rad]",
                                        "max |e|, t ≥ 5 s [rad]"};
  std::string md = markdown_header(header);
  for (const auto& r : rows) {
    std::vector<std::string> cells{r.label, r.source, r.adapts, std::to_string(r.rules_per_joint),
                                   std::to_string(r.rules_total)};
    if (r.status != "ok") {
      cells.push_back("aborted: " + r.abort_reason);
      cells.resize(header.size(), "–");
    } else {
      auto pair = [](const std::vector<double>& v, std::string (*f)(double)) { return f(v[0]) + " / " + f(v[1]); };
      const auto share = [](double v) { return format_share(v); };
      for (std::string c : {pair(r.tv, fmt), pair(r.hfr, share), fmt(r.step_ns), pair(r.rmse, fmt), pair(r.max_e, fmt),
                            pair(r.max_e_after5, fmt)})
        cells.push_back(std::move(c));
    }
    md += markdown_row(cells);
  }
  return md;
}

std::string table2_csv(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse) {
  std::ostringstream c;
  c.precision(17);
  c << "reference,controller,status,rules_per_joint,rules_total,step_median_ns,joint,rmse_rad,max_abs_e_rad,"
       "max_abs_e_after5_rad,total_variation,hf_ratio\n";
  for (const auto* rows : {&steps, &ellipse}) {
    for (const auto& r : *rows) {
      if (r.status != "ok") {
        c << r.reference << "," << r.label << ",aborted," << r.rules_per_joint << "," << r.rules_total << ",,,,,,,\n";
        continue;
      }
      for (std::size_t j = 0; j < r.rmse.size(); ++j)
        c << r.reference << "," << r.label << ",ok," << r.rules_per_joint << "," << r.rules_total << "," << r.step_ns
          << "," << j + 1 << "," << r.rmse[j] << "," << r.max_e[j] << "," << r.max_e_after5[j] << "," << r.tv[j] << ","
          << r.hfr[j] << "\n";
    }
  }
  return c.str();
}

std::string noise_robustness_markdown(const NoiseRobustnessResult& r) {
  std::vector<std::string> header{"controller", "reference"};
  for (const double k : r.sigma_counts)
    header.push_back("σ = " + fmt(k) + " counts (" + fmt(k * r.resolution) + " rad)");
  std::string md = markdown_header(header);
  for (std::size_t c = 0; c < r.controllers.size(); ++c)
    for (std::size_t ri = 0; ri < r.references.size(); ++ri) {
      std::vector<std::string> cells{r.controllers[c], r.references[ri]};
      for (std::size_t k = 0; k < r.sigma_counts.size(); ++k) {
        const NoiseRun& run = r.at(c, ri, k);
        std::string cell;
        for (std::size_t j = 0; j < run.rmse.size(); ++j) cell += (j ? " / " : "") + fmt(run.rmse[j]);
        cells.push_back(run.status == "ok" ? cell : run.status);
      }
      md += markdown_row(cells);
    }
  return md;
}

std::string claims_markdown(const std::vector<Claim>& claims) {
  // The verdict next to the claim (its mark readable at a glance), the numbers last.
  std::string md = markdown_header({"claim", "verdict", "window", "measured"});
  for (const auto& c : claims) md += markdown_row({c.claim, c.verdict, c.window, c.evidence});
  return md;
}

std::string fsmc_family_note_markdown(const FsmcFamilyNote& n) {
  std::string md =
      "FSMC, SOFSMC and ASOFSMC give identical rows here, and that is what the laws do on this reference, not a "
      "bug: the three share the same rule table, input scales and output gains, and differ only in learning "
      "(SOFSMC adapts the rule consequents, ASOFSMC also its learning rate and weighting). The learning is "
      "skipped while |s_n| = |sat(G_s s_j)| is below the learning dead zone (`dead_zone`, config.yaml of each "
      "run). paper-ellipse starts on the path, so s stays small: the largest |s_j| of the three runs is " +
      fmt(n.max_abs_s) + " rad/s";
  md += n.tables_unchanged
            ? ", and SOFSMC's and ASOFSMC's final rule tables equal FSMC's fixed one (checked in this run): no rule "
              "was ever updated, so the three are the same controller on this run. On paper-steps (0.5 rad start) "
              "they learn and differ.\n\n"
            : "; their final rule tables differ from FSMC's, yet the measured rows coincide to the printed digits.\n\n";
  return md;
}

namespace {
std::string window_text(double from, double to) { return "t ∈ [" + fmt(from) + ", " + fmt(to) + "] s"; }
}  // namespace

FigureCaption noise_robustness_caption(const NoiseRobustnessResult& r) {
  return {kNoiseFigureStem, "Noise robustness",
          "not in the paper: RMSE of the worse joint [rad, log scale] against the angle noise σ [encoder counts] on "
          "the PAM rig, (a) the rig's default steps (" +
              window_text(r.steps_metrics_from, r.steps_metrics_to) + "), (b) the sinusoid (" +
              window_text(r.sinusoid_metrics_from, r.sinusoid_duration) +
              "); one line per controller with its rig defaults (colours, dash patterns and point shapes in the key). "
              "Runs that aborted or entered the safe state are left out (see the table)."};
}

std::string noise_robustness_section(const NoiseRobustnessResult& r, const FigureCaption* figure) {
  std::ostringstream md;
  const long counts_per_rev = std::lround(2 * 3.141592653589793 / r.resolution);
  std::string list;
  for (std::size_t c = 0; c < r.controllers.size(); ++c) list += (c ? ", " : "") + r.controllers[c];
  md << "## Noise robustness on the PAM rig\n\n"
     << "Not in the paper. Every registered controller type (" << markdown_text(list)
     << ") on the PAM rig (`plant.type: pam-rig`) with its rig defaults, each run a plain scenario: white Gaussian "
        "noise of standard deviation σ on the measured joint angles before the encoder (`sensors.noise_std`, seed "
     << r.noise_seed << "), σ in counts of the rig's " << counts_per_rev
     << "-count encoder (1 count = " << fmt(r.resolution)
     << " rad); everything else (velocity estimate, supervisor, D/A) as the rig scenario has it. "
     << "References: steps, the rig scenario's default reference (" << fmt(r.steps_duration)
     << " s, the default metrics window " << window_text(r.steps_metrics_from, r.steps_metrics_to)
     << "), and the sinusoid of amplitude 0.6 rad at 0.1 Hz (joint 1) and 0.13 Hz (joint 2) ("
     << fmt(r.sinusoid_duration) << " s, metrics " << window_text(r.sinusoid_metrics_from, r.sinusoid_duration)
     << "). Data: noise_robustness.csv.\n\n";
  if (figure)
    md << "![" << markdown_text(figure->name) << "](figures/" << figure->stem << ".png)\n\n*"
       << markdown_text(figure->name + ": " + figure->text) << "*\n\n";
  md << "RMSE joint 1 / joint 2 [rad] against the angle noise σ; \"aborted\" or \"safe state\" for a run that did not "
        "complete (no number).\n\n"
     << noise_robustness_markdown(r) << "\n";
  bool any = false;
  for (const auto& run : r.runs)
    if (run.status != "ok") {
      if (!any) md << "Runs that did not complete:\n\n";
      any = true;
      md << "- "
         << markdown_text(run.controller + " on " + run.reference + ", σ = " + fmt(run.sigma_counts) +
                          " counts: " + run.status + (run.detail.empty() ? "" : " (" + run.detail + ")"))
         << "\n";
    }
  if (any) md << "\n";
  return md.str();
}

std::string rig_claims_section(const NoiseRobustnessResult* noise, const ReproduceResult& res) {
  std::ostringstream md;
  md << "## The paper's claims on the PAM rig model\n\n"
     << "The paper's claims, judged again on the PAM rig model from the two studies above (the verdicts are in "
        "\"Claims checked\" at the top). Every controller runs with its rig defaults; nothing here is tuned for "
        "this table. Per controller, the numbers the verdicts use:\n\n";
  std::vector<std::string> header{"controller"};
  const bool nz = noise && !noise->sigma_counts.empty();
  const std::size_t kmax = nz ? noise->sigma_counts.size() - 1 : 0;
  if (nz) {
    const std::string s0 = fmt(noise->sigma_counts.front()), sm = fmt(noise->sigma_counts[kmax]);
    header.push_back("noise study: steps RMSE, σ = " + s0 + " counts [rad]");
    if (kmax > 0) header.push_back("steps RMSE, σ = " + sm + " counts [rad]");
    if (noise->references.size() > 1) header.push_back("sinusoid RMSE, σ = " + s0 + " counts [rad]");
    header.push_back("steps TV(u), σ = " + s0 + " counts [V]");
    header.push_back("rules per joint");
    header.push_back("step, σ = 0 steps run [ns]");
  }
  const bool camp = !res.campaign_stats.empty();
  if (camp) {
    header.push_back("campaign: within ±" + fmt(res.campaign_tolerance) + " rad");
    header.push_back("p50 RMSE [rad]");
    header.push_back("p95 max |e| [rad]");
    header.push_back("p50 TV(u) [V]");
  }
  std::vector<std::string> names;
  if (nz) names = noise->controllers;
  for (const auto& s : res.campaign_stats)
    if (std::find(names.begin(), names.end(), s.controller) == names.end()) names.push_back(s.controller);
  md << markdown_header(header);
  auto worst = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  for (const auto& name : names) {
    std::vector<std::string> cells{name};
    if (nz) {
      const auto it = std::find(noise->controllers.begin(), noise->controllers.end(), name);
      const std::size_t ci = static_cast<std::size_t>(it - noise->controllers.begin());
      const bool has = it != noise->controllers.end();
      auto cell = [&](std::size_t ref, std::size_t k, bool tv) -> std::string {
        if (!has) return "–";
        const NoiseRun& r = noise->at(ci, ref, k);
        if (r.status != "ok") return r.status;
        if (!tv) return fmt(worst(r.rmse));
        double t = 0;
        for (double x : r.tv) t += x;
        return fmt(t);
      };
      cells.push_back(cell(0, 0, false));
      if (kmax > 0) cells.push_back(cell(0, kmax, false));
      if (noise->references.size() > 1) cells.push_back(cell(1, 0, false));
      cells.push_back(cell(0, 0, true));
      cells.push_back(has ? std::to_string(noise->at(ci, 0, 0).rules_per_joint) : "–");
      cells.push_back(has ? fmt(noise->at(ci, 0, 0).step_ns) : "–");
    }
    if (camp) {
      const CampaignStats* st = nullptr;
      for (const auto& s : res.campaign_stats)
        if (s.controller == name && s.grid == 0) st = &s;
      if (st && st->runs) {
        char b[48];
        std::snprintf(b, sizeof b, "%.1f %% of %zu",
                      100.0 * static_cast<double>(st->within) / static_cast<double>(st->runs), st->runs);
        cells.push_back(b);
        cells.push_back(st->ok ? fmt(st->quantiles[0][1]) : "–");
        cells.push_back(st->ok ? fmt(st->quantiles[1][2]) : "–");
        cells.push_back(st->ok ? fmt(st->quantiles[2][1]) : "–");
      } else {
        cells.resize(header.size(), "–");
      }
    }
    md << markdown_row(cells);
  }
  md << "\nRMSE and max |e| are of the worse joint; TV(u) is the total variation of the valve command summed over "
        "the joints; the noise study's columns are its steps run without added noise (and at the largest σ), the "
        "campaign's are over its sampled rigs (a run that aborted or entered the safe state has no metrics and "
        "never counts as within). Verdicts:\n\n";
  for (const auto& c : res.rig_claims) md << "- " << markdown_text(c.claim + ": " + c.verdict) << "\n";
  md << "\n";
  return md.str();
}

namespace {

// The Figures section: every PNG drawn has a caption (the noise study's and the campaign's are
// theirs) and every caption names a drawn figure (std::logic_error otherwise).
void write_figures(std::ostringstream& md, const ReproductionReport& r) {
  md << "## Figures\n\nPaper figures 4 to 13 in the paper's order, then figures the paper does not have.\n\n";
  const auto& shown = r.captions;
  for (const auto& f : r.drawn)  // every figure drawn is shown, with its caption
    if (f.extension() == ".png" &&
        std::none_of(shown.begin(), shown.end(), [&](const FigureCaption& c) { return c.stem == f.stem().string(); }) &&
        !(r.noise && r.noise_figure && r.noise_figure->stem == f.stem().string()) &&
        std::find(r.robustness_stems.begin(), r.robustness_stems.end(), f.stem().string()) == r.robustness_stems.end())
      throw std::logic_error("reproduce: no caption for the figure " + f.stem().string());
  for (const auto& f : shown) {
    if (std::find(r.drawn.begin(), r.drawn.end(), r.figures_dir / (f.stem + ".png")) == r.drawn.end())
      throw std::logic_error("reproduce: the report names a figure that was not drawn: " + f.stem);
    md << "![" << markdown_text(f.name) << "](figures/" << f.stem << ".png)\n\n*"
       << markdown_text(f.name + ": " + f.text) << "*\n\n";
  }
}

}  // namespace

std::string reproduction_report_markdown(const ReproductionReport& r) {
  if (!r.result || !r.setup || !r.literal)
    throw std::logic_error("reproduction report: result, setup or literal run missing");
  const ReproduceResult& res = *r.result;
  const Scenario& steps = *r.setup;
  const RunOutcome& literal = *r.literal;
  auto joint_values = [](const std::vector<double>& v, const char* unit) {
    std::string o;
    for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + fmt(v[i]);
    return (v.size() > 1 ? "(" + o + ")" : o) + " " + unit;
  };
  std::ostringstream md;
  md << "# pamctl: reproduction of the EAFSMC paper's simulation study\n\n"
     << "Anh, Kien, Son & Nam, \"New approach of sliding mode control for nonlinear uncertain pneumatic artificial "
        "muscle manipulator enhanced with adaptive fuzzy estimator\". Every number below was measured by this run "
        "(`pamctl reproduce`); nothing is copied from the paper. Errata and reconstructions: docs/paper.md.\n\n"
     << "Setup: two-link arm P1 = 1, P2 = 2 kg m² (SMC/CTC estimates 1.5, 3), q(0) = "
     << joint_values(steps.plant.q0, "rad") << ", Ts = " << fmt(1e3 * steps.simulation.period) << " ms, RK4 ("
     << steps.simulation.substeps << " substeps), " << fmt(steps.simulation.duration) << " s. Metrics window t ∈ ["
     << fmt(steps.metrics.t_from) << ", " << fmt(std::min(steps.metrics.t_to, steps.simulation.duration))
     << "] s unless stated; TV = total variation of τ, HFR = share of τ's "
        "power above 5 Hz (below 1e-6 shown as < 1e-6); step = median wall time of one controller update, measured "
        "in-process during the run.\n\n"
     << "## Claims checked\n\n"
     << "Each verdict starts with its mark: " << kClaimConfirmed << " (confirmed: every part holds), " << kClaimPartly
     << " (some parts hold: the verdict lists which, where), " << kClaimRefuted
     << " (not confirmed: no part holds). The window column says over which reference and time span the numbers "
        "were taken.\n\n"
     << "### In the paper's simulation (the two-link arm of Table 2)\n\n"
     << claims_markdown(res.claims);
  if (!res.rig_claims.empty())
    md << "\n### On the PAM rig model (the noise-robustness study and the robustness campaign below)\n\n"
       << "The same claims where they have a meaning on the pneumatic-muscle rig (`plant.type: pam-rig`, every "
          "controller with its rig defaults), judged from the noise-robustness study and the Monte Carlo campaign of "
          "this run (section \"The paper's claims on the PAM rig model\").\n\n"
       << claims_markdown(res.rig_claims);
  md << "\nErrata applied (docs/paper.md): E1 (M12 = P2(1 + cos q2)), E2 (prefilter K = 4), E3 (adaptation sign "
        "+χ s ξ), E4 (τ_k in the B̂ law), G1 (projection keeps B̂ invertible), G2 (no premise law exists in the "
        "paper; none is adapted).\n\n";
  md << "## Table 2, regenerated: paper-steps\n\n" << table2_markdown(res.steps) << "\n";
  md << "## Table 2 on the ellipse (Figure 13)\n\n" << table2_markdown(res.ellipse) << "\n";
  if (res.fsmc_family_ellipse.identical) md << fsmc_family_note_markdown(res.fsmc_family_ellipse);
  md << "The paper-literal EAFSMC (printed eq 31, printed gains, no projection): "
     << (literal.sim.aborted ? "**aborted**: " + markdown_text(literal.sim.abort_reason) : std::string("completed"))
     << ".\n\n";
  if (r.figures) write_figures(md, r);
  if (r.noise) {
    const FigureCaption* nf = r.figures && r.noise_figure ? &*r.noise_figure : nullptr;
    if (nf && std::find(r.drawn.begin(), r.drawn.end(), r.figures_dir / (nf->stem + ".png")) == r.drawn.end())
      throw std::logic_error("reproduce: the report names a figure that was not drawn: " + nf->stem);
    md << noise_robustness_section(*r.noise, nf);
  }
  for (const auto& stem : r.robustness_stems)
    if (std::find(r.drawn.begin(), r.drawn.end(), r.figures_dir / (stem + ".png")) == r.drawn.end())
      throw std::logic_error("reproduce: the report names a figure that was not drawn: " + stem);
  md << r.robustness_section;
  if (!res.rig_claims.empty()) md << rig_claims_section(r.noise, res);
  md << r.fault_section;
  md << "## Effective configurations\n\n";
  for (const auto& c : r.configs) md << "### " << c.heading << "\n\n```yaml\n" << c.yaml << "```\n\n";
  md << "Every run's configuration is in runs/<reference>/<controller>/config.yaml.\n\n";
  md << "## Timing\n\nSimulations, metrics and data files: " << fmt(res.compute_s)
     << " s; figures: " << fmt(res.figures_s) << " s";
  if (r.noise)
    md << "; noise robustness: " << fmt(r.noise->wall_s) << " s (" << r.noise->runs.size() << " runs on "
       << r.noise->threads << " threads)";
  if (res.campaign_runs)
    md << "; robustness campaign: " << fmt(res.campaign_s) << " s (" << res.campaign_runs << " runs)";
  if (!res.fault_rows.empty())
    md << "; fault campaign: " << fmt(res.fault_s) << " s (" << res.fault_rows.size() << " runs)";
  md << ".\n";
  return md.str();
}

}  // namespace pamctl
