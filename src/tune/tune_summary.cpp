/// @file tune_summary.cpp
/// A finished tuning's outputs (tune_summary.hpp).

#include "tune_summary.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "pamctl/params.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/version.hpp"
#include "tune_journal.hpp"

namespace fs = std::filesystem;

namespace pamctl::tune::detail {

using io::exact;

std::string cell(double v) {
  if (!std::isfinite(v)) return "—";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
namespace {

std::size_t best_index(const std::vector<Evaluation>& evals) {
  std::size_t best = evals.size();
  for (std::size_t k = 0; k < evals.size(); ++k)
    if (evals[k].feasible() && (best == evals.size() || evals[k].objective < evals[best].objective)) best = k;
  return best;
}

std::string describe_objective(const Tuning& t) {
  static const char* names[] = {"RMSE", "max|e|", "IAE", "TV", "energy"};
  std::string s = t.objective.worst ? "worst case of " : "mean over the cases of ";
  for (std::size_t i = 0; i < t.objective.terms.size(); ++i) {
    const Term& term = t.objective.terms[i];
    s += (i ? " + " : "") + number_text(term.weight) + " × Σ_j " + names[static_cast<int>(term.metric)] +
         (term.after >= 0 ? " after " + number_text(term.after) + " s" : "");
  }
  return s;
}

double worst_joint(const std::vector<double>& v) { return v.empty() ? NAN : *std::max_element(v.begin(), v.end()); }

// default vs tuned on a set of cases.
std::string comparison_table(const Tuning& t, const std::vector<Case>& cases, const Evaluation& def,
                             const Evaluation& tuned) {
  std::ostringstream o;
  o << "| case | cost default | cost tuned | RMSE default [rad] | RMSE tuned [rad] | max \\|e\\| default [rad] | max "
       "\\|e\\| tuned [rad] | status default / tuned |\n|---|---:|---:|---:|---:|---:|---:|---|\n";
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto &a = def.cases[c], &b = tuned.cases[c];
    o << "| " << cases[c].name << " | " << (a.rmse.empty() ? "—" : cell(a.cost)) << " | "
      << (b.rmse.empty() ? "—" : cell(b.cost)) << " | " << cell(worst_joint(a.rmse)) << " | "
      << cell(worst_joint(b.rmse)) << " | " << cell(worst_joint(a.max_abs_e)) << " | " << cell(worst_joint(b.max_abs_e))
      << " | " << a.status << " / " << b.status << " |\n";
  }
  o << "| **objective** (" << (t.objective.worst ? "worst" : "mean") << ") | " << cell(def.objective) << " | "
    << cell(tuned.objective) << " | | | | | " << (def.feasible() ? "feasible" : "infeasible") << " / "
    << (tuned.feasible() ? "feasible" : "infeasible") << " |\n";
  return o.str();
}

PlotScript convergence_script(const std::vector<Evaluation>& evals, const fs::path& fig, const std::string& name) {
  PlotScript ps;
  std::ostringstream g;
  g << "$ok << EOD\n";
  for (std::size_t k = 0; k < evals.size(); ++k)
    if (evals[k].feasible()) g << k << " " << exact(std::max(evals[k].objective, 1e-300)) << "\n";
  g << "EOD\n$bad << EOD\n";
  for (std::size_t k = 0; k < evals.size(); ++k)
    if (!evals[k].feasible() && evals[k].objective < kFailedCaseCost)
      g << k << " " << exact(std::max(evals[k].objective, 1e-300)) << "\n";
  g << "EOD\n$best << EOD\n";
  double best = INFINITY;
  for (std::size_t k = 0; k < evals.size(); ++k) {
    if (evals[k].feasible()) best = std::min(best, evals[k].objective);
    if (std::isfinite(best)) g << k << " " << exact(std::max(best, 1e-300)) << "\n";
  }
  g << "EOD\n";
  for (const bool svg : {false, true}) {
    const fs::path f = fig / (std::string("convergence") + (svg ? ".svg" : ".png"));
    ps.outputs.push_back(f);
    g << "reset\nset terminal " << (svg ? "svg dynamic" : "pngcairo") << " size 1000,600 font 'Sans,10'\nset output "
      << gnuplot_quote(f) << "\nset title " << gnuplot_quote("Tuning " + name + ": objective per evaluation")
      << " noenhanced\nset logscale y\nset grid\nset xlabel 'evaluation'\nset ylabel 'objective'\n"
      << "set key top right\nplot $ok using 1:2 with points pt 7 ps 0.6 lc rgb '#4477aa' title 'feasible', "
      << "$bad using 1:2 with points pt 2 ps 0.8 lc rgb '#cc3311' title 'infeasible (a constraint violated)', "
      << "$best using 1:2 with steps lw 2 lc rgb '#222222' title 'best feasible so far'\nunset output\n";
  }
  ps.text = g.str();
  return ps;
}

std::string tuned_yaml(const Tuning& t, const Evaluation& best, std::size_t evaluations, const std::string& stop) {
  Case none;
  none.name = "tuned";
  const Scenario s = case_scenario(t, none, best.x);
  YAML::Node root = YAML::Load(s.effective_yaml);
  root["name"] = t.base_name + "-tuned";
  YAML::Node p(YAML::NodeType::Map);
  p["tool"] = "pamctl tune (" + version_string() + ")";
  p["tuning_file"] = t.source;
  p["fingerprint"] = t.fingerprint();
  p["controller"] = t.controller;
  p["algorithm"] = t.algorithm;
  p["seed"] = t.seed;
  p["objective"] = describe_objective(t);
  std::string cases;
  for (const auto& c : t.cases) cases += (cases.empty() ? "" : ", ") + c.name;
  p["cases"] = cases;
  p["evaluations"] = evaluations;
  p["best_objective"] = exact(best.objective);
  p["stopped"] = stop;
  p["built"] = __DATE__;  // the build date of this pamctl
  YAML::Node out(YAML::NodeType::Map);
  for (const auto& kv : root) {
    out[kv.first.as<std::string>()] = kv.second;
    if (kv.first.as<std::string>() == "description" || (kv.first.as<std::string>() == "name" && !root["description"]))
      out["provenance"] = p;
  }
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << out;
  return std::string("# Written by pamctl tune from ") + t.source + ": the base scenario with the tuned gains.\n" +
         e.c_str() + "\n";
}

}  // namespace

void write_complete(const Tuning& t, const std::vector<Evaluation>& evals, const std::string& stop, const fs::path& dir,
                    const TuneOptions& opt, const CaseExecutor& exec, TuneReport& rep) {
  std::ostringstream hist;
  hist << csv_header(t) << "\n";
  for (std::size_t k = 0; k < evals.size(); ++k) hist << csv_row(t, k, evals[k]) << "\n";
  write_text_file(dir / kHistory, hist.str());
  const std::size_t b = best_index(evals);
  rep.found = b < evals.size();
  std::vector<double> x0;
  for (const auto& v : t.variables) x0.push_back(v.unit(v.initial));

  std::ostringstream md;
  md << "# Tuning " << t.name << "\n\n";
  if (!t.description.empty()) md << t.description << "\n\n";
  md << "Controller **" << t.controller << "** on base scenario **" << t.base_name << "**; algorithm `" << t.algorithm
     << "`, seed " << t.seed << "; " << evals.size() << " evaluations of " << t.cases.size() << " case"
     << (t.cases.size() == 1 ? "" : "s") << " (stopped: " << stop << ").\n\nObjective: " << describe_objective(t)
     << ". Constraints: ";
  const auto cn = t.constraint_names();
  for (std::size_t i = 0; i < cn.size(); ++i) md << (i ? ", " : "") << cn[i];
  if (t.constraints.max_saturated_share < 1.0) md << " (≤ " << number_text(t.constraints.max_saturated_share) << ")";
  md << (cn.empty() ? "none" : "") << ".\n\n";
  std::size_t feasible = 0;
  for (const auto& e : evals) feasible += e.feasible() ? 1 : 0;
  md << feasible << " of " << evals.size() << " evaluations met every constraint.\n\n";
  if (!rep.found) {
    md << "**No evaluation met every constraint: there is no tuned result.**\n";
    write_text_file(dir / "summary.md", md.str());
    return;
  }
  const Evaluation& best = evals[b];
  rep.best = best.objective;
  rep.best_x = best.x;
  const auto tables_from = md.tellp();
  md << "| parameter | bounds | scale | default | tuned |\n|---|---|---|---:|---:|\n";
  for (std::size_t i = 0; i < t.variables.size(); ++i) {
    const auto& v = t.variables[i];
    md << "| `" << v.name() << (v.shared ? "` (every joint)" : "`") << " | [" << number_text(v.lo) << ", "
       << number_text(v.hi) << "] | " << (v.log ? "log" : "linear") << " | " << number_text(v.initial)
       << (v.initial < v.lo || v.initial > v.hi ? " (outside: starts at the bound)" : "") << " | "
       << cell(v.value(best.x[i])) << " |\n";
  }
  // Default and tuned, re-run on the tuning cases and on the held-out ones.
  md << "\nRMSE and max |e|: of the worst joint over the metrics window.\n";
  const auto pair = evaluate(t, {x0, best.x}, exec);
  md << "\n## On the tuning cases\n\n" << comparison_table(t, t.cases, pair[0], pair[1]);
  if (!t.held_out.empty()) {
    Tuning h = t;
    h.cases = t.held_out;
    const auto ho = evaluate(h, {x0, best.x}, exec);
    md << "\n## On the held-out cases (not in the objective)\n\n" << comparison_table(h, h.cases, ho[0], ho[1]);
  } else {
    md << "\n(No held-out cases: over-fitting to the tuning cases is not checked.)\n";
  }
  rep.tables = md.str().substr(static_cast<std::size_t>(tables_from));
  md << "\n`tuned.yaml` is the base scenario with the tuned gains (`pamctl run tuned.yaml`); `history.csv` has "
        "every evaluation.\n";
  if (opt.plots) {
    const PlotScript ps = convergence_script(evals, dir / "figures", t.name);
    fs::create_directories(dir / "figures");
    run_gnuplot(ps.text, dir);
    md << "\n![convergence](figures/convergence.png)\n";
  }
  write_text_file(dir / "summary.md", md.str());
  write_text_file(dir / "tuned.yaml", tuned_yaml(t, best, evals.size(), stop));
}

}  // namespace pamctl::tune::detail
