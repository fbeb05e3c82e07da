/// @file evaluate.cpp
/// One evaluation of `pamctl tune`: the gains at x on every case (in parallel), each case's cost
/// from the objective's terms, then the worst or mean cost and the constraint values.

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pamctl/analysis/metrics.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/tune/tuning.hpp"

namespace pamctl::tune {

namespace {

Scenario base_of(const Tuning& t) { return parse_scenario(t.base_yaml, t.source + " (base)", t.base_dir, t.base_name); }

double term_value(const Term& term, const JointMetrics& j, double after_max) {
  switch (term.metric) {
    case Metric::Rmse:
      return j.rmse;
    case Metric::MaxAbsE:
      return term.after >= 0 ? after_max : j.max_abs_e;
    case Metric::Iae:
      return j.iae;
    case Metric::TotalVariation:
      return j.total_variation;
    case Metric::Energy:
      return j.energy;
  }
  return 0;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> settings_at(const Tuning& t, const std::vector<double>& x) {
  // Group the variables by key, starting from the base's value: a per-joint key tuned per joint
  // is one list with the entries of its variables set.
  std::vector<const Variable*> first;  // each key's first variable
  std::vector<std::vector<double>> values;
  for (std::size_t i = 0; i < t.variables.size(); ++i) {
    const Variable& v = t.variables[i];
    auto it = std::find_if(first.begin(), first.end(), [&](const Variable* f) { return f->key == v.key; });
    const auto k = static_cast<std::size_t>(it - first.begin());
    if (it == first.end()) {
      first.push_back(&v);
      values.push_back(v.base);
    }
    const double value = v.value(x[i]);
    if (v.joint >= 0)
      values[k].at(static_cast<std::size_t>(v.joint)) = value;
    else
      std::fill(values[k].begin(), values[k].end(), value);
  }
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t k = 0; k < first.size(); ++k) {
    std::string text;
    if (first[k]->base_list) {
      text = "[";
      for (std::size_t j = 0; j < values[k].size(); ++j) text += (j ? ", " : "") + number_text(values[k][j]);
      text += "]";
    } else {
      text = number_text(values[k].front());
    }
    out.emplace_back("controller." + first[k]->key, text);
  }
  return out;
}

Scenario case_scenario(const Tuning& t, const Case& c, const std::vector<double>& x) {
  auto settings = t.fixed;
  settings.insert(settings.end(), c.set.begin(), c.set.end());
  if (!x.empty())
    for (auto& kv : settings_at(t, x)) settings.push_back(std::move(kv));
  return apply_scenario_settings(base_of(t), settings, "tuning " + t.name + " (case " + c.name + ")",
                                 t.base_name + "-" + c.name);
}

CaseResult run_case(const Tuning& t, const Case& c, const std::vector<double>& x) {
  CaseResult r;
  try {
    const Scenario sc = case_scenario(t, c, x);
    const RunOutcome o = simulate_scenario(sc, false);
    r.status = o.sim.aborted ? "aborted" : o.sim.safe_state ? "safe state" : "ok";
    r.reason = o.sim.aborted ? o.sim.abort_reason : o.sim.safe_state ? o.sim.fault_reason : "";
    r.saturated_share =
        o.sim.steps ? static_cast<double>(o.sim.saturated_samples) / static_cast<double>(o.sim.steps) : 0.0;
    if (!o.metrics.joints.empty()) {
      for (const auto& j : o.metrics.joints) {
        r.rmse.push_back(j.rmse);
        r.max_abs_e.push_back(j.max_abs_e);
      }
      double cost = 0;
      for (const Term& term : t.objective.terms) {
        std::vector<double> after(o.metrics.joints.size(), 0.0);
        if (term.metric == Metric::MaxAbsE && term.after >= 0) {
          MetricsConfig mc = sc.metrics;
          mc.t_from = std::max(mc.t_from, term.after);
          const Metrics m = compute_metrics(o.sim.log, mc, t.input);
          for (std::size_t j = 0; j < after.size(); ++j) after[j] = m.joints[j].max_abs_e;
        }
        double sum = 0;
        for (std::size_t j = 0; j < o.metrics.joints.size(); ++j)
          sum += term.joint_weights[j] * term_value(term, o.metrics.joints[j], after[j]);
        cost += term.weight * sum;
      }
      r.cost = cost;
    }
  } catch (const Interrupted&) {
    throw;
  } catch (const InputError& e) {  // gains the scenario refuses: a result, kept
    r.status = "error";
    r.reason = e.what();
  } catch (const NumericalError& e) {
    r.status = "aborted";
    r.reason = e.what();
  } catch (const std::invalid_argument& e) {  // compute_metrics: a window with < 2 samples
    r.status = "error";
    r.reason = e.what();
  }
  for (char& ch : r.reason)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return r;
}

bool Evaluation::feasible() const {
  return std::all_of(constraints.begin(), constraints.end(), [](double c) { return c <= 0.0; });
}

Evaluation combine(const Tuning& t, std::vector<double> x, std::vector<CaseResult> cases) {
  Evaluation e;
  e.x = std::move(x);
  e.cases = std::move(cases);
  std::size_t failed = 0, safe = 0;
  double worst = -1e300, sum = 0, sat = 0;
  for (const auto& c : e.cases) {
    const bool metrics = !c.rmse.empty() && std::isfinite(c.cost);
    failed += metrics ? 0 : 1;
    safe += c.status == "safe state" ? 1 : 0;
    sat = std::max(sat, c.saturated_share);
    worst = std::max(worst, c.cost);
    sum += c.cost;
  }
  e.objective = failed ? kFailedCaseCost : t.objective.worst ? worst : sum / static_cast<double>(e.cases.size());
  // c ≤ 0 is met: counts offset by ½ so that "none" is −½ and one case is +½.
  if (t.constraints.no_abort) e.constraints.push_back(static_cast<double>(failed) - 0.5);
  if (t.constraints.no_safe_state) e.constraints.push_back(static_cast<double>(safe) - 0.5);
  if (t.constraints.max_saturated_share < 1.0) e.constraints.push_back(sat - t.constraints.max_saturated_share);
  return e;
}

CaseExecutor case_thread_executor(unsigned threads) {
  return [threads](const Tuning& t, const std::vector<std::vector<double>>& points) {
    const std::size_t nc = t.cases.size();
    std::vector<CaseResult> results(points.size() * nc);
    parallel_for(results.size(), threads,
                 [&](std::size_t k, unsigned) { results[k] = run_case(t, t.cases[k % nc], points[k / nc]); });
    return results;
  };
}

std::vector<Evaluation> evaluate(const Tuning& t, const std::vector<std::vector<double>>& points,
                                 const CaseExecutor& exec) {
  const std::size_t nc = t.cases.size();
  const std::vector<CaseResult> results = points.empty() ? std::vector<CaseResult>{} : exec(t, points);
  throw_if_interrupted();
  if (results.size() != points.size() * nc) throw std::logic_error("tune: the executor lost results of a batch");
  std::vector<Evaluation> out;
  for (std::size_t p = 0; p < points.size(); ++p)
    out.push_back(combine(t, points[p],
                          std::vector<CaseResult>(results.begin() + static_cast<long>(p * nc),
                                                  results.begin() + static_cast<long>((p + 1) * nc))));
  return out;
}

std::vector<Evaluation> evaluate(const Tuning& t, const std::vector<std::vector<double>>& points, unsigned threads) {
  return evaluate(t, points, case_thread_executor(threads));
}

}  // namespace pamctl::tune
