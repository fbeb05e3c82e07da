#include "pamctl/study/compare.hpp"

#include <fstream>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/text_hints.hpp"

namespace pamctl {

bool CompareResult::any_aborted() const noexcept {
  for (const auto& e : entries)
    if (e.outcome.sim.aborted) return true;
  return false;
}

std::vector<std::string> parse_controller_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  const auto& types = controller_types();
  std::string allowed;
  for (const auto& t : types) allowed += (allowed.empty() ? "" : ", ") + t;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) {
      if (list.find_first_not_of(',') == std::string::npos) break;  // nothing but commas: "empty list"
      throw InputError("--controllers '" + list + "': an empty item (write e.g. smc,eafsmc)");
    }
    if (std::find(types.begin(), types.end(), item) == types.end())
      throw InputError("--controllers: unknown controller '" + item + "' (allowed: " + allowed + ")" +
                       value_hint(item, types));
    if (std::find(out.begin(), out.end(), item) != out.end())
      throw InputError("--controllers: '" + item + "' listed twice");
    out.push_back(item);
  }
  if (out.empty()) throw InputError("--controllers: empty list (allowed: " + allowed + ")");
  return out;
}

namespace {
std::string num(double v) { return format_number(v, 4); }

void make_tables(CompareResult& res) {
  std::ostringstream md, csv;
  const std::vector<std::string> header{"controller",  "joint",         "RMSE [rad]",  "max |e| [rad]",
                                        "IAE [rad s]", "ITAE [rad s²]", "energy",      "TV(u)",
                                        "HFR(u)",      "RMS s",         "rules/joint", "step [ns]"};
  md << markdown_header(header);
  csv << "controller,joint,status,rmse_rad,max_abs_e_rad,iae,itae,energy,total_variation,hf_ratio,rms_s,rules_per_"
         "joint,"
         "step_median_ns\n";
  for (const auto& e : res.entries) {
    const auto& o = e.outcome;
    if (o.sim.aborted) {
      std::vector<std::string> row(header.size(), "–");
      row[0] = e.controller;
      row[1] = "all";
      row[2] = "aborted: " + o.sim.abort_reason;
      md << markdown_row(row);
      csv << e.controller << ",all,aborted,,,,,,,,,,"
          << "\n";
      continue;
    }
    for (std::size_t j = 0; j < o.metrics.joints.size(); ++j) {
      const auto& m = o.metrics.joints[j];
      md << markdown_row({e.controller, std::to_string(j + 1), num(m.rmse), num(m.max_abs_e), num(m.iae), num(m.itae),
                          num(m.energy), num(m.total_variation), format_share(m.hf_ratio), num(m.rms_s),
                          std::to_string(o.rule_count), num(o.sim.controller_median_ns)});
      csv << e.controller << "," << j + 1 << ",ok," << m.rmse << "," << m.max_abs_e << "," << m.iae << "," << m.itae
          << "," << m.energy << "," << m.total_variation << "," << m.hf_ratio << "," << m.rms_s << "," << o.rule_count
          << "," << o.sim.controller_median_ns << "\n";
    }
  }
  res.table_markdown = md.str();
  res.table_csv = csv.str();
}

}  // namespace

namespace {
/// The overlay figures as independent gnuplot scripts (one per figure, each with the common
/// header; log columns by number) and the files they write.
struct OverlayScripts {
  std::vector<std::string> scripts;
  std::vector<std::filesystem::path> outputs;
};

OverlayScripts overlay_scripts(const CompareResult& res, const Scenario& s, const std::filesystem::path& dir,
                               bool svg) {
  OverlayScripts out;
  std::vector<OverlaySeries> series;
  const SignalLog* log = nullptr;  // of a run that completed: the joints and the plant input
  for (const auto& e : res.entries) {
    if (e.outcome.sim.aborted) continue;
    if (!log) log = &e.outcome.sim.log;
    series.push_back({dir / e.controller / "log.csv", e.controller,
                      e.outcome.sim.safe_state ? std::optional(e.outcome.sim.safe_state_time) : std::nullopt});
  }
  if (!log) return out;  // every run aborted: nothing to draw
  std::size_t n = 0;
  while (log->has("q" + std::to_string(n + 1))) ++n;
  const std::string input = log_input_name(log->names());
  const std::string header =
      "set datafile separator ','\nset grid\nset key outside right noenhanced\nset xlabel 'time t [s]'\n";
  std::vector<std::pair<std::string, std::string>> terms{{"pngcairo size 1000,440 font 'Sans,10'", ".png"}};
  if (svg) terms.emplace_back("svg size 1000,440 font 'Sans,10' dynamic", ".svg");
  for (std::size_t j = 1; j <= n; ++j) {
    const std::string J = std::to_string(j);
    struct Fig {
      std::string stem, what, ylabel, col;
    };
    for (const Fig& f : {Fig{"tracking_" + J, "tracking", "q_" + J + " [rad]", "q" + J},
                         Fig{"error_" + J, "tracking error", "e_" + J + " [rad]", "e" + J},
                         Fig{"control_" + J, input == "u" ? "valve voltage" : "control input",
                             input_axis_label(input, J), input + J}}) {
      const std::string desired = f.col[0] == 'q' ? gnuplot_quote(series.front().csv) + " using 't':'qd" + J +
                                                        "' with lines dt 2 lw 2.5 lc rgb 'black' title 'desired'"
                                                  : "";
      std::ostringstream g;
      g << header;
      for (const auto& [term, ext] : terms) {
        out.outputs.push_back(dir / "plots" / (f.stem + ext));
        g << "set terminal " << term << "\nset output " << gnuplot_quote(out.outputs.back()) << "\n"
          << "set title " << gnuplot_quote(s.name + ": " + f.what + ", joint " + J + " (all controllers)")
          << " noenhanced\nset ylabel " << gnuplot_quote(f.ylabel) << "\n"
          << overlay_plot(series, f.col, desired) << "unset output\n";
      }
      out.scripts.push_back(numeric_log_columns(g.str(), n));
    }
  }
  return out;
}
}  // namespace

PlotScript overlay_plot_script(const CompareResult& res, const Scenario& s, const std::filesystem::path& dir,
                               bool svg) {
  const OverlayScripts o = overlay_scripts(res, s, dir, svg);
  PlotScript out;
  for (const auto& t : o.scripts) out.text += t;
  out.outputs = o.outputs;
  return out;
}

namespace {
/// The overlays, one gnuplot process per figure (two at a time), with progress per figure.
void overlay_plots(const CompareResult& res, const Scenario& s, const std::filesystem::path& dir, bool svg,
                   Progress* progress) {
  std::filesystem::create_directories(dir / "plots");
  const OverlayScripts o = overlay_scripts(res, s, dir, svg);
  if (o.scripts.empty()) return;
  if (progress) progress->begin("compare " + s.name + ": figures", static_cast<double>(o.scripts.size()), "figures");
  run_gnuplot_parallel(o.scripts, dir / "plots", 2, [&] {
    if (progress) progress->advance();
  });
  if (progress) progress->end();
}
}  // namespace

CompareResult compare_controllers(const Scenario& s, const std::vector<std::string>& controllers) {
  CompareResult res;
  for (const auto& c : controllers) res.entries.push_back({c, simulate_scenario(with_controller(s, c))});
  make_tables(res);
  return res;
}

CompareResult run_compare(const Scenario& s, const std::vector<std::string>& controllers,
                          const std::filesystem::path& dir, const RunOptions& opt) {
  std::vector<Scenario> scenarios;
  for (const auto& c : controllers) {
    scenarios.push_back(with_controller(s, c));
    check_log_budget(scenarios.back());  // limits before work
    (void)check_fuzzy_snapshots(scenarios.back(), opt.fuzzy_snapshots);
  }
  OutputDir stage(dir, opt.force, "compare", s.name);
  CompareResult res;
  if (opt.progress) opt.progress->begin("compare " + s.name, static_cast<double>(controllers.size()), "runs");
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const Scenario& sc = scenarios[i];
    const std::string& c = controllers[i];
    RunOptions sub = opt;
    sub.plots = false;  // overlays below; per-controller figures via `pamctl run`
    sub.progress = nullptr;
    res.entries.push_back({c, run_scenario_in(sc, stage.path() / c, sub)});
    if (opt.progress) opt.progress->advance(c);
  }
  if (opt.progress) opt.progress->end();
  make_tables(res);
  write_text_file(stage.path() / "comparison.md",
                  "# " + s.name + ": controller comparison\n\nMetrics window [" + num(s.metrics.t_from) + ", " +
                      num(std::min(s.metrics.t_to, s.simulation.duration)) +
                      "] s; step = median wall time of one controller update.\n\n" + res.table_markdown);
  write_text_file(stage.path() / "comparison.csv", res.table_csv);
  if (opt.plots) overlay_plots(res, s, stage.path(), opt.svg, opt.progress);
  stage.commit();
  for (auto& e : res.entries) e.outcome.dir = dir / e.controller;
  return res;
}

}  // namespace pamctl
