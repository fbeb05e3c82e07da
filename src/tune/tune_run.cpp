/// @file tune_run.cpp
/// `pamctl tune`'s driver: the optimiser backends (tune_internal.hpp) on the unit cube, every
/// evaluation journaled (exact numbers) so that `--resume` replays the optimiser to where it was
/// cut off and gives the same result, and the outputs: tuned.yaml, history.csv, summary.md and
/// the convergence figure.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/params.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/tune/tuning.hpp"
#include "pamctl/version.hpp"
#include "tune_internal.hpp"

namespace fs = std::filesystem;

namespace pamctl::tune {

namespace {

using io::csv_field;
using io::csv_split;
using io::exact;

constexpr const char* kJournal = "journal.csv";
constexpr const char* kHistory = "history.csv";
constexpr const char* kState = "tuning.json";

// The backends, one row each.
struct Backend {
  const char* name;
  const char* what;
  std::string (*run)(const std::string& algorithm, const detail::Problem& p);
};
const Backend kBackends[] = {
    {"nlopt:LN_BOBYQA", "NLopt BOBYQA: local, quadratic models (constraints through AUGLAG)", detail::run_nlopt},
    {"nlopt:LN_SBPLX", "NLopt Subplex: local, Nelder-Mead on subspaces (constraints through AUGLAG)",
     detail::run_nlopt},
    {"nlopt:LN_COBYLA", "NLopt COBYLA: local, linear models, constraints native", detail::run_nlopt},
    {"nlopt:GN_CRS2_LM", "NLopt CRS2 with local mutation: global (constraints through AUGLAG)", detail::run_nlopt},
    {"nlopt:GN_ISRES", "NLopt ISRES: global evolution strategy, constraints native", detail::run_nlopt},
    {"pagmo:cmaes", "pagmo2 CMA-ES: global, covariance matrix adaptation (Kuri's death penalty)", detail::run_pagmo},
    {"pagmo:pso", "pagmo2 generational PSO: global, a generation per batch (Kuri's death penalty)", detail::run_pagmo},
};

// ---- history.csv / journal.csv -------------------------------------------------------------

std::string csv_header(const Tuning& t) {
  std::string h = "eval";
  for (const auto& v : t.variables) h += ",unit:" + v.name();
  for (const auto& v : t.variables) h += "," + v.name();
  h += ",objective,feasible";
  for (const auto& c : t.constraint_names()) h += ",c:" + c;
  for (const auto& c : t.cases) {
    h += "," + c.name + ".status," + c.name + ".reason," + c.name + ".cost";
    for (std::size_t j = 0; j < t.dof; ++j) h += "," + c.name + ".rmse_j" + std::to_string(j + 1);
    for (std::size_t j = 0; j < t.dof; ++j) h += "," + c.name + ".max_abs_e_j" + std::to_string(j + 1);
    h += "," + c.name + ".saturated_share";
  }
  return h;
}

std::string csv_row(const Tuning& t, std::size_t k, const Evaluation& e) {
  std::string r = std::to_string(k);
  for (const double x : e.x) r += "," + exact(x);
  for (std::size_t i = 0; i < e.x.size(); ++i) r += "," + exact(t.variables[i].value(e.x[i]));
  r += "," + exact(e.objective) + "," + (e.feasible() ? "1" : "0");
  for (const double c : e.constraints) r += "," + exact(c);
  for (const auto& c : e.cases) {
    r += "," + csv_field(c.status) + "," + csv_field(c.reason) + "," + exact(c.cost);
    for (std::size_t j = 0; j < t.dof; ++j) r += "," + (c.rmse.empty() ? std::string() : exact(c.rmse[j]));
    for (std::size_t j = 0; j < t.dof; ++j) r += "," + (c.max_abs_e.empty() ? std::string() : exact(c.max_abs_e[j]));
    r += "," + exact(c.saturated_share);
  }
  return r;
}

double parse_number(const std::string& s, const std::string& where) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size()) throw InputError(where + ": '" + s + "' is not a number");
  return v;
}

// The journal's evaluations (x and the case results; the objective is recombined and checked).
std::vector<Evaluation> read_journal(const Tuning& t, const fs::path& f) {
  // A journal holds at most max_evaluations rows of a fixed width: the caps follow from the file.
  const std::size_t n = t.variables.size(), m = t.constraint_count();
  const std::size_t per_case = 4 + 2 * t.dof, width = 1 + 2 * n + 2 + m + per_case * t.cases.size();
  const std::size_t max_line = 64 * 1024 + 96 * width;
  check_input_file(f, "tuning journal", static_cast<std::uintmax_t>(max_line) * (t.max_evaluations + 1));
  std::ifstream in(f, std::ios::binary);
  if (!in) throw InputError(f.string() + ": cannot open the tuning journal");
  std::string line;
  if (read_line(in, line, max_line) != LineRead::Ok || line != csv_header(t))
    throw InputError(f.string() + ":1: the journal's columns are not this tuning's (file or cases changed)");
  std::vector<Evaluation> out;
  for (std::size_t ln = 2;; ++ln) {
    const LineRead got = read_line(in, line, max_line);
    if (got == LineRead::End) break;
    const std::string where = f.string() + ":" + std::to_string(ln);
    if (got == LineRead::TooLong)
      throw InputError(where + ": a journal row longer than " + std::to_string(max_line) + " characters");
    bool ok = true;
    const auto fields = csv_split(line, ok);
    // The last row, cut short by a process that was stopped while writing it: not evaluated.
    if (in.eof() && (!ok || fields.size() != width)) break;
    if (out.size() >= t.max_evaluations)
      throw InputError(where + ": more rows than the tuning's max_evaluations (" + std::to_string(t.max_evaluations) +
                       ")");
    if (!ok || fields.size() != width)
      throw InputError(where + ": a malformed journal row (" + std::to_string(fields.size()) + " fields, expected " +
                       std::to_string(width) + ")");
    if (fields[0] != std::to_string(out.size()))
      throw InputError(where + ": evaluation " + fields[0] + " out of order");
    std::vector<double> x;
    for (std::size_t i = 0; i < n; ++i) x.push_back(parse_number(fields[1 + i], where));
    std::vector<CaseResult> cases;
    std::size_t p = 1 + 2 * n + 2 + m;
    for (std::size_t c = 0; c < t.cases.size(); ++c) {
      CaseResult r;
      r.status = fields[p];
      r.reason = fields[p + 1];
      r.cost = parse_number(fields[p + 2], where);
      const bool metrics = !fields[p + 3].empty();
      for (std::size_t j = 0; j < t.dof && metrics; ++j) r.rmse.push_back(parse_number(fields[p + 3 + j], where));
      for (std::size_t j = 0; j < t.dof && metrics; ++j)
        r.max_abs_e.push_back(parse_number(fields[p + 3 + t.dof + j], where));
      r.saturated_share = parse_number(fields[p + 3 + 2 * t.dof], where);
      cases.push_back(std::move(r));
      p += per_case;
    }
    Evaluation e = combine(t, x, cases);
    if (exact(e.objective) != fields[1 + 2 * n])
      throw InputError(where + ": the objective does not follow from the row's case results");
    out.push_back(std::move(e));
  }
  return out;
}

// ---- outputs -------------------------------------------------------------------------------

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

std::string cell(double v) {
  if (!std::isfinite(v)) return "—";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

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

nlohmann::ordered_json state_json(const Tuning& t, bool complete, std::size_t evals) {
  nlohmann::ordered_json j;
  j["tuning"] = t.name;
  j["fingerprint"] = t.fingerprint();
  j["complete"] = complete;
  j["evaluations"] = evals;
  return j;
}

void write_complete(const Tuning& t, const std::vector<Evaluation>& evals, const std::string& stop, const fs::path& dir,
                    const TuneOptions& opt, TuneReport& rep) {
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
  const auto pair = evaluate(t, {x0, best.x}, opt.threads);
  md << "\n## On the tuning cases\n\n" << comparison_table(t, t.cases, pair[0], pair[1]);
  if (!t.held_out.empty()) {
    Tuning h = t;
    h.cases = t.held_out;
    const auto ho = evaluate(h, {x0, best.x}, opt.threads);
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

}  // namespace

std::vector<std::pair<std::string, std::string>> algorithms() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& b : kBackends) out.emplace_back(b.name, b.what);
  return out;
}

TuneReport run_tuning(const Tuning& t, const TuneOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  TuneReport rep;
  std::vector<Evaluation> journal;
  const bool has_state = fs::is_regular_file(fs::symlink_status(opt.out / kState)) &&
                         fs::is_regular_file(fs::symlink_status(opt.out / kResultMarker));
  bool complete_before = false;
  if (has_state) {
    nlohmann::json st;
    try {
      std::ifstream in(opt.out / kState);
      st = nlohmann::json::parse(in);
      complete_before = st.at("complete").get<bool>();
      if (opt.resume && st.at("fingerprint").get<std::string>() != t.fingerprint())
        throw InputError((opt.out).string() + ": holds tuning '" + st.at("tuning").get<std::string>() +
                         "' with other settings (file or base scenario changed): --resume continues only the same "
                         "tuning; run it anew with --force");
    } catch (const nlohmann::json::exception& e) {
      throw InputError((opt.out / kState).string() + ": not a tuning state file (" + e.what() + ")");
    }
  }
  if (opt.resume) {
    if (!has_state)
      throw InputError(opt.out.string() + ": --resume continues an interrupted tuning, but this is not a pamctl " +
                       "tuning result (no " + kState + ")");
    if (complete_before) {
      rep.complete = true;
      return rep;
    }
    journal = read_journal(t, opt.out / kJournal);
  } else if (has_state && !complete_before && !opt.force) {
    throw InputError(opt.out.string() +
                     ": holds an interrupted tuning: continue it with --resume, or replace it "
                     "with --force");
  }

  OutputDir out(opt.out, opt.force || opt.resume, "tune", t.name);
  write_text_file(out.path() / "tuning.yaml", t.file_text);
  write_text_file(out.path() / "base.yaml", t.base_yaml);
  std::ofstream jf(out.path() / kJournal, std::ios::binary);
  jf << csv_header(t) << "\n";
  for (std::size_t k = 0; k < journal.size(); ++k) jf << csv_row(t, k, journal[k]) << "\n";
  jf.flush();
  // From here on the staging folder is a resumable result at every instant (its journal is
  // appended a whole row at a time): once it holds an evaluation, a second Ctrl-C keeps it
  // (OutputDir::keep_on_fast_exit).
  write_text_file_atomic(out.path() / kState, state_json(t, false, journal.size()).dump(2) + "\n");
  if (!journal.empty()) out.keep_on_fast_exit(true);

  std::vector<Evaluation> evals;
  double best = INFINITY;
  if (opt.progress) opt.progress->begin("tune " + t.name, static_cast<double>(t.max_evaluations), "evaluations");
  detail::Problem p;
  p.dim = t.variables.size();
  p.constraints = t.constraint_count();
  for (const auto& v : t.variables) p.x0.push_back(v.unit(v.initial));
  p.seed = t.seed;
  p.max_evaluations = t.max_evaluations;
  p.population = t.population;
  p.batch = [&](const std::vector<std::vector<double>>& points) {
    throw_if_interrupted();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (evals.size() >= t.max_evaluations || (t.max_wall_s > 0 && elapsed >= t.max_wall_s)) throw detail::BudgetSpent{};
    const std::size_t take = std::min(points.size(), t.max_evaluations - evals.size());
    std::vector<std::vector<double>> fresh;
    for (std::size_t i = 0; i < take; ++i) {
      const std::size_t k = evals.size() + i;
      if (k < journal.size()) {
        if (journal[k].x != points[i])
          throw InputError((opt.out / kJournal).string() + ": evaluation " + std::to_string(k) +
                           " of the journal is at another point than the optimiser asks for now (another build or "
                           "library version?): run the tuning anew with --force");
      } else {
        fresh.push_back(points[i]);
      }
    }
    const std::vector<Evaluation> computed = evaluate(t, fresh, opt.threads);
    std::vector<detail::PointValue> values;
    std::size_t next_fresh = 0;
    for (std::size_t i = 0; i < take; ++i) {
      const std::size_t k = evals.size();
      const bool replay = k < journal.size();
      Evaluation e = replay ? journal[k] : computed[next_fresh++];
      if (replay)
        ++rep.replayed;
      else {
        jf << csv_row(t, k, e) << "\n" << std::flush;
        if (!jf) throw std::runtime_error((out.path() / kJournal).string() + ": cannot write the journal");
        out.keep_on_fast_exit(true);
      }
      if (e.feasible()) best = std::min(best, e.objective);
      values.push_back({e.objective, e.constraints});
      evals.push_back(std::move(e));
      if (opt.progress)
        opt.progress->advance(std::isfinite(best) ? "best " + cell(best) : std::string("no feasible point yet"));
      if (opt.on_evaluation) opt.on_evaluation(evals.size());
    }
    if (take < points.size()) throw detail::BudgetSpent{};
    return values;
  };
  // What an interrupted (or failed) tuning leaves: the journal and a state that --resume accepts.
  const auto keep_incomplete = [&] {
    write_text_file_atomic(out.path() / kState, state_json(t, false, evals.size()).dump(2) + "\n");
    out.commit();
    rep.complete = false;
  };
  std::string stop;
  bool interrupted = false;
  try {
    const std::string a = t.algorithm.substr(t.algorithm.find(':') + 1);
    const auto* be = std::find_if(std::begin(kBackends), std::end(kBackends),
                                  [&](const Backend& b) { return t.algorithm == b.name; });
    if (be == std::end(kBackends)) throw InputError("unknown algorithm " + t.algorithm);
    stop = be->run(a, p);
  } catch (const detail::BudgetSpent&) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stop = evals.size() >= t.max_evaluations             ? "evaluation budget spent"
           : t.max_wall_s > 0 && elapsed >= t.max_wall_s ? "wall-time budget spent"
                                                         : "budget spent";
  } catch (const Interrupted&) {
    interrupted = true;
  } catch (const InputError&) {
    throw;  // a journal that does not match: nothing to keep
  } catch (...) {
    // Anything else (a bug, memory): the evaluations done so far stay resumable.
    if (opt.progress) opt.progress->end(false);
    jf.close();
    keep_incomplete();
    throw;
  }
  if (opt.progress) opt.progress->end(evals.size() >= t.max_evaluations);
  jf.close();
  rep.evaluations = evals.size();
  if (interrupted && evals.empty()) {
    // Interrupted before the first evaluation ended: nothing to keep (the staging folder goes,
    // the target stays as it was), as a campaign does.
    throw Interrupted("interrupted before the first evaluation ended");
  }
  if (interrupted) {
    keep_incomplete();
  } else {
    try {
      rep.stop_reason = stop;
      write_complete(t, evals, stop, out.path(), opt, rep);
      // The state first, then the journal goes: stopped in between, the result is complete.
      write_text_file_atomic(out.path() / kState, state_json(t, true, evals.size()).dump(2) + "\n");
      fs::remove(out.path() / kJournal);
      out.commit();
      rep.complete = true;
    } catch (const Interrupted&) {
      for (const char* f : {kHistory, "summary.md", "tuned.yaml"}) fs::remove(out.path() / f);
      fs::remove_all(out.path() / "figures");
      keep_incomplete();
    }
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace pamctl::tune
