/// @file reproduce.cpp
/// `pamctl reproduce` put together: the study list's runs (study_list.cpp) on all cores, Table 2
/// from them, the claims (claims.cpp), the noise-robustness study (noise_robustness.cpp), the
/// figures (figures.cpp), the robustness and fault campaigns (reproduce_campaign.cpp,
/// reproduce_faults.cpp) and the report (study/reproduction_report.hpp), staged in one output folder.

#include "pamctl/study/reproduce.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <sstream>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/report/html.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/reproduction_report.hpp"
#include "reproduce_parts.hpp"

namespace pamctl {

namespace fs = std::filesystem;

namespace {

// A file of the result being written (a run's config.yaml).
std::string read_text(const fs::path& p) { return read_input_bytes(p, "run configuration", 1u << 30); }

double max_after(const SignalLog& log, const std::string& sig, double t0) {
  double m = 0;
  const std::size_t c = log.index(sig);
  for (std::size_t r = 0; r < log.rows(); ++r)
    if (log.at(r, 0) >= t0) m = std::max(m, std::abs(log.at(r, c)));
  return m;
}

/// RMSE and max |e| of e_j, TV of the input (Σ |Δ input_j| between samples inside) for t ≥ t0.
void late_window(const SignalLog& log, std::size_t joints, double t0, Table2Row& row) {
  const std::string input = log_input_name(log.names());
  for (std::size_t j = 0; j < joints; ++j) {
    const std::size_t ce = log.index("e" + std::to_string(j + 1)), cu = log.index(input + std::to_string(j + 1));
    double sq = 0, mx = 0, tv = 0;
    std::size_t n = 0;
    bool have_prev = false;
    double prev = 0;
    for (std::size_t r = 0; r < log.rows(); ++r) {
      if (log.at(r, 0) < t0) continue;
      const double e = log.at(r, ce), u = log.at(r, cu);
      sq += e * e;
      mx = std::max(mx, std::abs(e));
      ++n;
      if (have_prev) tv += std::abs(u - prev);
      prev = u;
      have_prev = true;
    }
    row.rmse_late.push_back(n ? std::sqrt(sq / static_cast<double>(n)) : 0.0);
    row.max_e_late.push_back(mx);
    row.tv_late.push_back(tv);
  }
}

Table2Row make_row(const StudyController& sc, const std::string& reference, const RunOutcome& o, double late_from) {
  Table2Row row;
  row.label = sc.label;
  row.source = sc.source;
  row.reference = reference;
  row.adapts = o.final_controller ? std::string(introspect(*o.final_controller).adapts()) : "";
  row.rules_per_joint = o.rule_count;
  row.rules_total = o.final_controller ? introspect(*o.final_controller).rules_total() : 0;
  row.step_ns = o.sim.controller_median_ns;
  if (o.sim.aborted) {
    row.status = "aborted";
    row.abort_reason = o.sim.abort_reason;
    return row;
  }
  row.status = "ok";
  for (std::size_t j = 0; j < o.metrics.joints.size(); ++j) {
    const auto& m = o.metrics.joints[j];
    row.rmse.push_back(m.rmse);
    row.max_e.push_back(m.max_abs_e);
    row.tv.push_back(m.total_variation);
    row.hfr.push_back(m.hf_ratio);
    row.max_e_after5.push_back(max_after(o.sim.log, "e" + std::to_string(j + 1), 5.0));
  }
  row.late_from = late_from;
  late_window(o.sim.log, o.metrics.joints.size(), late_from, row);
  return row;
}

/// The late window of a reference: paper-steps from 5 s (after the transient, the window of the
/// ±0.005 rad claim); a periodic reference (the ellipse) its last period.
double late_from_of(const Scenario& s) {
  if (s.reference.type == "ellipse" && s.reference.ellipse.period > 0 &&
      s.simulation.duration > s.reference.ellipse.period)
    return s.simulation.duration - s.reference.ellipse.period;
  return 5.0;
}

/// Whether FSMC, SOFSMC and ASOFSMC gave equal rows, and why.
FsmcFamilyNote fsmc_family_note(const std::vector<Table2Row>& rows, const std::map<std::string, RunOutcome>& outs) {
  FsmcFamilyNote n;
  const Table2Row *f = nullptr, *so = nullptr, *aso = nullptr;
  for (const auto& r : rows) {
    if (r.status != "ok") continue;
    if (r.label == "fsmc") f = &r;
    if (r.label == "sofsmc") so = &r;
    if (r.label == "asofsmc") aso = &r;
  }
  if (!f || !so || !aso) return n;
  auto same = [](const Table2Row& a, const Table2Row& b) {
    return a.rmse == b.rmse && a.max_e == b.max_e && a.tv == b.tv && a.hfr == b.hfr;
  };
  n.identical = same(*f, *so) && same(*f, *aso);
  auto tables = [&](const std::string& label) {
    std::vector<double> t;
    const auto it = outs.find(label);
    if (it == outs.end() || !it->second.final_controller) return t;
    for (const auto& fs : introspect(*it->second.final_controller).fuzzy_systems())
      t.insert(t.end(), fs.consequents.begin(), fs.consequents.end());
    return t;
  };
  const auto tf = tables("fsmc");
  n.tables_unchanged = !tf.empty() && tables("sofsmc") == tf && tables("asofsmc") == tf;
  for (const char* label : {"fsmc", "sofsmc", "asofsmc"}) {
    const SignalLog& log = outs.at(label).sim.log;
    for (std::size_t j = 1; log.has("s" + std::to_string(j)); ++j)
      n.max_abs_s = std::max(n.max_abs_s, max_after(log, "s" + std::to_string(j), 0.0));
  }
  return n;
}

/// The noise-robustness study with the reproduction's progress, its data files written to root.
const NoiseRobustnessResult& noise_study(const fs::path& root, const ReproduceOptions& opt, ReproduceResult& res) {
  NoiseRobustnessOptions no = opt.noise;
  no.progress = opt.progress;
  const NoiseRobustnessResult& n = res.noise.emplace(run_noise_robustness(no));
  write_text_file(root / "noise_robustness.csv", noise_robustness_csv(n));
  write_text_file(root / "noise_robustness.md", noise_robustness_markdown(n));
  return n;
}

/// `reproduce` with the noise-robustness study alone: its files, figure and a report of its section.
void reproduce_noise_only(const fs::path& root, const ReproduceOptions& opt, ReproduceResult& res) {
  const NoiseRobustnessResult& n = noise_study(root, opt, res);
  const fs::path F = root / "figures";
  fs::create_directories(F);
  std::optional<FigureCaption> cap;
  if (opt.figures) {
    const auto t1 = std::chrono::steady_clock::now();
    if (opt.progress) opt.progress->begin("reproduce: figures", 1, "figure scripts");
    run_gnuplot(noise_robustness_plot_script(n, F).text, F);
    if (opt.progress) {
      opt.progress->advance("noise robustness");
      opt.progress->end();
    }
    res.figures_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    cap = noise_robustness_caption(n);
  }
  const std::string md =
      "# pamctl: noise robustness on the PAM rig\n\nThe noise-robustness study of `pamctl "
      "reproduce` alone (the paper study was not run). Every number below was measured by this "
      "run.\n\n" +
      noise_robustness_section(n, cap ? &*cap : nullptr) + "## Timing\n\nNoise robustness: " + format_number(n.wall_s) +
      " s (" + std::to_string(n.runs.size()) + " runs on " + std::to_string(n.threads) +
      " threads); figures: " + format_number(res.figures_s) + " s.\n";
  write_text_file(root / "report.md", md);
  write_text_file(root / "report.html", markdown_to_html(md, root, "pamctl noise robustness"));
}

}  // namespace

namespace {

/// The paper study's runs: every (reference, controller) pair, in Table 2's order, and the
/// paper-literal EAFSMC.
struct PaperRuns {
  std::map<std::string, RunOutcome> steps, ellipse;  // by study label
  RunOutcome literal;
};

/// Runs every (reference, controller) pair (independent and deterministic: on all cores) and the
/// paper-literal EAFSMC into root/runs/, and puts their Table 2 rows into res.
PaperRuns run_paper_study(const fs::path& root, const ReproduceOptions& opt, const std::vector<StudyController>& scs,
                          const Scenario& steps, const Scenario& ellipse, ReproduceResult& res) {
  PaperRuns out;
  RunOptions no_plots;
  no_plots.plots = false;
  struct Job {
    std::string ref;
    const StudyController* sc;
    RunOutcome out;
  };
  std::vector<Job> jobs;
  for (const std::string& ref : reproduce_detail::study_references())
    for (const auto& sc : scs) jobs.push_back({ref, &sc, {}});
  const Scenario lit = reproduce_detail::literal_scenario();
  if (opt.progress) opt.progress->begin("reproduce: simulations", static_cast<double>(jobs.size() + 1), "runs");
  // The paper-literal run (it diverges, the shortest) last, on the cores with the others.
  parallel_for(
      jobs.size() + 1, std::max(1u, std::min(4u, std::thread::hardware_concurrency())), [&](std::size_t i, unsigned) {
        if (i == jobs.size()) {
          out.literal =
              run_scenario_in(lit, root / "runs" / "paper-steps" / reproduce_detail::literal_run_label(), no_plots);
          if (opt.progress) opt.progress->advance("paper-literal EAFSMC");
          return;
        }
        const Scenario s = study_scenario(jobs[i].ref, *jobs[i].sc);
        // Every EAFSMC run with its V_j columns gets the a-posteriori Lyapunov check, as
        // `pamctl run` of its config.yaml does, so re-running that config gives the same log.
        jobs[i].out = run_scenario_in(s, root / "runs" / jobs[i].ref / jobs[i].sc->label, no_plots);
        if (opt.progress) opt.progress->advance(jobs[i].sc->label + " on " + jobs[i].ref);
      });
  if (opt.progress) opt.progress->end();
  for (auto& j : jobs) {
    auto& rows = j.ref == "paper-steps" ? res.steps : res.ellipse;
    auto& outs = j.ref == "paper-steps" ? out.steps : out.ellipse;
    rows.push_back(make_row(*j.sc, j.ref, j.out, late_from_of(j.ref == "paper-steps" ? steps : ellipse)));
    outs[j.sc->label] = std::move(j.out);
  }
  return out;
}

/// The robustness campaign on the PAM rig (opt.campaign_samples per controller): its files and
/// its numbers in res; nullopt when it is off.
std::optional<reproduce_detail::RobustnessCampaign> robustness_campaign(const fs::path& root,
                                                                        const ReproduceOptions& opt,
                                                                        ReproduceResult& res) {
  if (!opt.campaign_samples) return std::nullopt;
  auto campaign = reproduce_detail::run_robustness_campaign(opt.campaign_samples, opt.progress);
  write_text_file(root / "robustness_campaign.yaml", campaign.campaign.file_text);
  std::string csv = campaign_csv_header(campaign.campaign) + "\n";
  for (const auto& row : campaign.rows) csv += campaign_csv_row(campaign.campaign, row) + "\n";
  write_text_file(root / "robustness_campaign.csv", csv);
  write_text_file(root / "robustness_campaign.md", campaign_summary_markdown(campaign.campaign, campaign.stats));
  res.campaign_runs = campaign.rows.size();
  res.campaign_s = campaign.wall_s;
  res.campaign_rows = campaign.rows;
  res.campaign_stats = campaign.stats;
  res.campaign_tolerance = campaign.campaign.tolerance;
  return campaign;
}

/// The fault campaign on the PAM rig (opt.fault_samples per fault kind and controller): its files
/// (the campaign file, the runs, the summary with its fault tables, the per-fault table and the
/// false alarms as CSV), its verdicts and rows in res; nullopt when it is off.
std::optional<reproduce_detail::FaultCampaign> fault_campaign(const fs::path& root, const ReproduceOptions& opt,
                                                              ReproduceResult& res) {
  if (!opt.fault_samples) return std::nullopt;
  auto fc = reproduce_detail::run_fault_campaign(opt.fault_samples, opt.progress);
  const Campaign& c = fc.campaign;
  write_text_file(root / "fault_campaign.yaml", c.file_text);
  std::string csv = campaign_csv_header(c) + "\n";
  for (const auto& row : fc.rows) csv += campaign_csv_row(c, row) + "\n";
  write_text_file(root / "fault_campaign.csv", csv);
  write_text_file(root / "fault_campaign.md",
                  campaign_summary_markdown(c, campaign_stats(c, fc.rows)) + campaign_fdi_markdown(c, fc.rows));
  write_text_file(root / "fault_campaign_faults.csv", campaign_fdi_csv(c, fc.rows));
  write_text_file(root / "fault_campaign_false_alarms.csv", campaign_false_alarms_csv(c, fc.rows));
  res.fault_claims = evaluate_fault_claims(c, fc.rows);
  res.fault_rows = fc.rows;
  res.fault_s = fc.wall_s;
  return fc;
}

/// report.md and report.html from the measured results, the figures drawn and the configs.
void write_report(const fs::path& root, const ReproduceOptions& opt, ReproduceResult& res, const Scenario& steps,
                  PaperRuns& runs, const std::optional<reproduce_detail::RobustnessCampaign>& campaign,
                  const std::optional<reproduce_detail::FaultCampaign>& faults, const std::vector<fs::path>& figs,
                  const fs::path& F) {
  ReproductionReport rep;
  rep.result = &res;
  rep.setup = &steps;
  rep.literal = &runs.literal;
  rep.figures = opt.figures;
  if (opt.figures) rep.captions = reproduce_detail::report_figures(*runs.steps["eafsmc"].final_controller);
  rep.drawn = figs;
  rep.figures_dir = F;
  if (res.noise) {
    rep.noise = &*res.noise;
    if (opt.figures) rep.noise_figure = noise_robustness_caption(*res.noise);
  }
  if (campaign) {
    rep.robustness_section = reproduce_detail::robustness_campaign_section(*campaign, opt.figures);
    if (opt.figures)
      for (const char* f : {"boxplots", "ecdf_max_abs_e"})
        rep.robustness_stems.push_back(std::string(reproduce_detail::kRobustnessFigurePrefix) + f);
  }
  if (faults) rep.fault_section = reproduce_detail::fault_campaign_section(*faults, res.fault_claims);
  for (const auto& c : reproduce_detail::report_configs())
    rep.configs.push_back({c.heading, read_text(root / "runs" / c.reference / c.label / "config.yaml")});
  const std::string md = reproduction_report_markdown(rep);
  write_text_file(root / "report.md", md);
  write_text_file(root / "report.html", markdown_to_html(md, root, "pamctl reproduction"));
}

/// Figures drawn while the rig studies run: each job on a thread of its own (it mostly waits on
/// its gnuplot), started as soon as its data is there.
class FigureJobs {
 public:
  explicit FigureJobs(fs::path dir) : dir_(std::move(dir)) {}
  void draw(std::function<std::vector<fs::path>()> job) {
    jobs_.push_back(std::async(std::launch::async, [job = std::move(job)] {
      const auto t = std::chrono::steady_clock::now();
      std::vector<fs::path> files = job();
      return std::pair(std::move(files), std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count());
    }));
  }
  /// A self-contained script (its data inline).
  void draw(PlotScript ps) {
    draw([dir = dir_, ps = std::move(ps)] {
      run_gnuplot_parallel({ps.text}, dir, 1);
      return ps.outputs;
    });
  }
  /// Waits for every job (one progress unit each); returns the files drawn and puts the jobs'
  /// drawing times, summed, into `seconds` (they overlap the studies and each other).
  std::vector<fs::path> wait(Progress* progress, double& seconds) {
    std::vector<fs::path> files;
    if (jobs_.empty()) return files;
    if (progress) progress->begin("reproduce: figures", static_cast<double>(jobs_.size()), "figure sets");
    seconds = 0;
    for (auto& j : jobs_) {
      auto [f, s] = j.get();
      files.insert(files.end(), f.begin(), f.end());
      seconds += s;
      if (progress) progress->advance();
    }
    jobs_.clear();
    if (progress) progress->end();
    return files;
  }

 private:
  fs::path dir_;
  std::vector<std::future<std::pair<std::vector<fs::path>, double>>> jobs_;  // after dir_: joined first
};

}  // namespace

ReproduceResult reproduce(const fs::path& dir, const ReproduceOptions& opt) {
  using clock = std::chrono::steady_clock;
  if (!opt.paper && !opt.noise_robustness)
    throw InputError("reproduce: nothing to run (the paper study and the noise-robustness study are both off)");
  ReproduceResult res;
  OutputDir stage(dir, opt.force, "reproduce", opt.paper ? "paper study" : "noise robustness");
  const fs::path root = stage.path();
  if (!opt.paper) {
    reproduce_noise_only(root, opt, res);
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.is_regular_file()) res.files.push_back(fs::relative(e.path(), root));
    stage.commit();
    return res;
  }
  const auto t0 = clock::now();
  const auto scs = study_controllers();
  const Scenario steps = builtin_scenario("paper-steps");
  const Scenario ellipse = builtin_scenario("paper-ellipse");
  PaperRuns runs = run_paper_study(root, opt, scs, steps, ellipse, res);
  res.claims = evaluate_claims(res.steps, res.ellipse, runs.literal, runs.steps["eafsmc"]);
  res.fsmc_family_ellipse = fsmc_family_note(res.ellipse, runs.ellipse);
  write_text_file(root / "table2.md", table2_markdown(res.steps));
  write_text_file(root / "table2-ellipse.md", table2_markdown(res.ellipse));
  write_text_file(root / "table2.csv", table2_csv(res.steps, res.ellipse));
  res.compute_s = std::chrono::duration<double>(clock::now() - t0).count();

  // ---- figures: each set drawn by a gnuplot of its own as soon as its data is there, while
  // the rig studies run on the cores; the last study's end waits only for what is left.
  const fs::path F = root / "figures";
  fs::create_directories(F);
  const reproduce_detail::FigureRuns fr{root, &scs, &res, &runs.steps, &runs.ellipse, &ellipse, {}};
  FigureJobs drawing(F);
  if (opt.figures) drawing.draw([&fr] { return reproduce_detail::draw_figures(fr, 1, nullptr); });
  if (opt.noise_robustness) {
    const NoiseRobustnessResult& n = noise_study(root, opt, res);  // its own time (NoiseRobustnessResult::wall_s)
    if (opt.figures) drawing.draw(noise_robustness_plot_script(n, F));
  }
  const auto campaign = robustness_campaign(root, opt, res);
  if (campaign && opt.figures)
    drawing.draw(campaign_plot_script(campaign->campaign, campaign->rows, campaign->stats, F,
                                      reproduce_detail::kRobustnessFigurePrefix));
  const auto faults = fault_campaign(root, opt, res);
  if (res.noise || campaign)
    res.rig_claims = evaluate_rig_claims(res.noise ? &*res.noise : nullptr, res.campaign_rows, res.campaign_stats,
                                         res.campaign_tolerance);
  const std::vector<fs::path> figs = drawing.wait(opt.progress, res.figures_s);

  write_report(root, opt, res, steps, runs, campaign, faults, figs, F);
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) res.files.push_back(fs::relative(e.path(), root));
  stage.commit();
  return res;
}

}  // namespace pamctl
