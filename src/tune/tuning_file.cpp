/// @file tuning_file.cpp
/// The tuning file reader (docs/tuning.md "The file"): every key checked against the controller's
/// declared parameters and the scenario reader, so a typo or an out-of-range bound is an input
/// error naming the file, line and key before any run.

#include "pamctl/tune/tuning_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "../io/yaml_file.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/io/result_name.hpp"
#include "pamctl/params.hpp"
#include "pamctl/tune/backends.hpp"
#include "tune_internal.hpp"

namespace fs = std::filesystem;

namespace pamctl::tune {

namespace {

constexpr std::size_t kMaxEvaluations = 1'000'000;

std::string at_line(const std::string& source, const YAML::Node& n) {
  const auto m = n.Mark();
  return m.is_null() ? source + ": " : source + ":" + std::to_string(m.line + 1) + ": ";
}

int line_of(const YAML::Node& n) { return n.Mark().is_null() ? 0 : n.Mark().line + 1; }

std::string flow(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Flow << n;
  return e.c_str();
}

// The scenario reader's message without its "<source>:<line>: " prefix (it is about a scenario
// that exists only in memory here).
std::string complaint(const std::string& what) {
  const std::string key = "key '";
  const std::size_t k = what.find(key);
  return k == std::string::npos ? what : what.substr(k);
}

std::vector<std::pair<std::string, std::string>> read_set(ConfigSection& sec, const YAML::Node& node,
                                                          const std::string& source, const std::string& where) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!sec.has("set")) return out;
  sec.allow("set");
  const std::string label = where.empty() ? "set" : where + ".set";
  const YAML::Node sn = node["set"];
  if (!sn.IsMap())
    throw InputError(at_line(source, sn) + label + ": a mapping of scenario key paths to values (plant.payload: 0.5)");
  for (const auto& kv : sn) {
    if (!kv.first.IsScalar())
      throw InputError(at_line(source, kv.first) + label + ": a key is a scenario key path, not " + flow(kv.first));
    const std::string path = kv.first.as<std::string>();
    try {
      check_key_path(path);
    } catch (const InputError& e) {
      throw InputError(at_line(source, kv.first) + label + ": " + e.what());
    }
    if (path.rfind("controller.", 0) == 0 || path == "controller")
      throw InputError(at_line(source, kv.first) + label + ": '" + path +
                       "': a case varies the plant, sensors or reference, not the controller being tuned");
    out.emplace_back(path, flow(kv.second));
  }
  return out;
}

std::vector<Case> read_cases(ConfigSection& top, const YAML::Node& root, const std::string& key,
                             const std::string& source, bool required) {
  std::vector<Case> out;
  if (!top.has(key)) {
    if (required)
      top.fail(key,
               "the cases to evaluate the gains on: a list of {name: NAME, set: {KEY: VALUE, …}} (the base "
               "itself is {name: nominal})");
    return out;
  }
  if (!top.is_list(key)) top.fail(key, "a list of {name: NAME, set: {KEY: VALUE, …}}");
  std::vector<ConfigSection> secs = top.section_list(key);
  const YAML::Node list = root[key];
  if (secs.empty() && required)
    throw InputError(at_line(source, list) + "key '" + key +
                     "': the list is empty; give at least one case (e.g. {name: nominal})");
  for (std::size_t i = 0; i < secs.size(); ++i) {
    const std::string where = key + "[" + std::to_string(i) + "]";
    if (!list[i].IsMap()) throw InputError(at_line(source, list[i]) + where + ": a mapping {name: NAME, set: {…}}");
    Case c;
    c.line = line_of(list[i]);
    c.name = secs[i].text("name", "");
    if (const std::string bad = result_name_problem(c.name); !bad.empty())
      secs[i].fail("name", "the case's name: " + bad + " (" + kResultNameRule + ")");
    c.set = read_set(secs[i], list[i], source, where);
    secs[i].finish();
    out.push_back(std::move(c));
  }
  return out;
}

Metric metric_named(ConfigSection& sec) {
  const std::string m = sec.choice("metric", "", {"rmse", "max_abs_e", "iae", "tv", "energy"});
  if (m == "rmse") return Metric::Rmse;
  if (m == "max_abs_e") return Metric::MaxAbsE;
  if (m == "iae") return Metric::Iae;
  if (m == "tv") return Metric::TotalVariation;
  return Metric::Energy;
}

// Everything the reader needs while it reads (the file's tree and the base it built).
struct TuningReader {
  const std::string& source;
  const YAML::Node& root;
};

// The controller to tune: a registered type.
void read_controller_type(ConfigSection& top, Tuning& t) {
  const auto known = controller_types();
  std::string known_list;
  for (const auto& k : known) known_list += (known_list.empty() ? "" : ", ") + k;
  t.controller = top.text("controller", "");
  if (std::find(known.begin(), known.end(), t.controller) == known.end())
    top.fail("controller", "the controller type to tune (got '" + t.controller + "'; allowed: " + known_list + ")");
}

// The base scenario (a file relative to the tuning file, a built-in name, or inline) and `set`,
// with the controller switched in and read once more from its effective text.
Scenario read_base(ConfigSection& top, const TuningReader& rd, const fs::path& base_dir, Tuning& t) {
  const std::string& source = rd.source;
  const YAML::Node& root = rd.root;
  Scenario base;
  const bool has_base = top.has("base"), has_inline = top.has("scenario");
  top.allow("scenario");
  if (has_base == has_inline)
    throw InputError(source +
                     ": give the base scenario as exactly one of base: FILE (or a built-in name) and "
                     "scenario: {…}");
  if (has_base) {
    const std::string ref = top.text("base", "");
    const fs::path f = base_dir / ref;
    const auto names = builtin_scenario_names();
    try {
      base = std::find(names.begin(), names.end(), ref) != names.end() && !fs::exists(f) ? builtin_scenario(ref)
                                                                                         : load_scenario(f);
    } catch (const InputError& e) {
      top.fail("base", std::string("the base scenario: ") + e.what());
    }
  } else {
    if (!root["scenario"].IsMap()) throw InputError(at_line(source, root["scenario"]) + "scenario: a scenario mapping");
    YAML::Emitter e;
    e.SetDoublePrecision(17);
    e << root["scenario"];
    base = parse_scenario(e.c_str(), source + " (scenario:)", base_dir, t.name);
  }
  // `set`: scenario keys fixed for every case (applied before the case's own).
  t.fixed = read_set(top, root, source, "");
  base = with_controller(base, t.controller);
  base = parse_scenario(base.effective_yaml, base.source, base.base_dir, base.name);
  t.base_yaml = base.effective_yaml;
  t.base_name = base.name;
  t.base_dir = base.base_dir;
  t.dof = base.plant.dof();
  t.input = base.plant.type == "pam-rig" ? "u" : "tau";
  return base;
}

// One entry of `parameters`: its key (a numeric parameter of the controller) and bounds.
Variable read_variable(ConfigSection& sec, const YAML::Node& node, const std::string& where,
                       const std::vector<ParamRow>& rows, const std::string& numeric, std::set<std::string>& seen,
                       const TuningReader& rd, const Tuning& t, bool& per_joint_key, bool& per_joint) {
  const std::string& source = rd.source;
  if (!node.IsMap()) throw InputError(at_line(source, node) + where + ": a mapping {key: KEY, min: …, max: …}");
  const std::string key = sec.text("key", "");
  const auto row = std::find_if(rows.begin(), rows.end(), [&](const ParamRow& r) { return r.key == key; });
  if (row == rows.end() || (row->kind != "number" && row->kind != "per joint"))
    sec.fail("key", "'" + key + "' is not a numeric parameter of " + t.controller + " (allowed: " + numeric + ")");
  if (!seen.insert(key).second) sec.fail("key", "'" + key + "' is tuned twice");
  Variable v;
  v.key = key;
  v.line = line_of(node);
  v.lo = sec.number("min", 0.0);
  v.hi = sec.number("max", 1.0);
  v.log = sec.choice("scale", "linear", {"linear", "log"}) == "log";
  if (!(v.lo < v.hi)) sec.fail("max", "min < max (got min " + number_text(v.lo) + ", max " + number_text(v.hi) + ")");
  if (v.log && !(v.lo > 0)) sec.fail("min", "scale: log needs min > 0 (got " + number_text(v.lo) + ")");
  if (!std::isfinite(v.hi - v.lo) || (v.log && !(std::isfinite(v.hi / v.lo) && std::isfinite(std::log(v.hi / v.lo)))))
    sec.fail("max", "the range [" + number_text(v.lo) + ", " + number_text(v.hi) + "] overflows (its width" +
                        (v.log ? " or max/min" : "") + " is not a finite number)");
  per_joint_key = row->kind == "per joint";
  per_joint = sec.boolean("per_joint", false);
  if (per_joint && !per_joint_key)
    sec.fail("per_joint", "'" + key + "' is one number, not one per joint: leave per_joint out");
  sec.finish();
  return v;
}

// The variable's value(s) in the base (where the local algorithms start), and its bounds tried
// on the base: they must be values the controller accepts (its declared range).
void check_on_base(Variable& v, std::vector<double>& now, const YAML::Node& base_root, const Scenario& base,
                   bool per_joint_key, const YAML::Node& node, const std::string& where, const TuningReader& rd,
                   const Tuning& t) {
  const std::string& source = rd.source;
  const std::string& key = v.key;
  // The base's value(s): where the local algorithms start.
  YAML::Node cur = base_root["controller"];
  std::stringstream ks(key);
  for (std::string part; std::getline(ks, part, '.');) cur.reset(cur[part]);
  if (cur.IsSequence())
    for (const auto& e : cur) now.push_back(e.as<double>());
  else if (cur.IsScalar())
    now.push_back(cur.as<double>());
  if (now.empty()) now.push_back(v.lo);
  v.base = now;
  v.base_list = cur.IsSequence();
  // The bounds must be values the controller accepts (its declared range).
  for (const double b : {v.lo, v.hi}) {
    std::string value = number_text(b);
    if (per_joint_key) {
      value = "[";
      for (std::size_t j = 0; j < t.dof; ++j) value += (j ? ", " : "") + number_text(b);
      value += "]";
    }
    try {
      (void)apply_scenario_settings(base, {{"controller." + key, value}}, "the scenario", base.name);
    } catch (const InputError& e) {
      throw InputError(at_line(source, node) + where + " ('" + key + "'): the bound " + number_text(b) +
                       " is refused by " + t.controller + ": " + complaint(e.what()));
    }
  }
}

// `parameters`: the tuned variables (one per joint for a per-joint key tuned per joint).
void read_variables(ConfigSection& top, const TuningReader& rd, const Scenario& base, Tuning& t) {
  const std::string& source = rd.source;
  const YAML::Node& root = rd.root;
  const YAML::Node base_root = YAML::Load(base.effective_yaml);
  const auto rows = controller_parameters(t.controller, base.plant.type);
  std::string numeric;
  for (const auto& r : rows)
    if (r.kind == "number" || r.kind == "per joint") numeric += (numeric.empty() ? "" : ", ") + r.key;
  if (!top.has("parameters") || !top.is_list("parameters"))
    top.fail("parameters", "a list of {key: KEY, min: LOW, max: HIGH, scale: linear|log, per_joint: false|true}; " +
                               t.controller + "'s numeric keys: " + numeric);
  std::vector<ConfigSection> psecs = top.section_list("parameters");
  const YAML::Node plist = root["parameters"];
  if (psecs.empty())
    throw InputError(at_line(source, plist) + "key 'parameters': the list is empty; name at least one of " + numeric);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < psecs.size(); ++i) {
    const std::string where = "parameters[" + std::to_string(i) + "]";
    bool per_joint_key = false, per_joint = false;
    Variable v = read_variable(psecs[i], plist[i], where, rows, numeric, seen, rd, t, per_joint_key, per_joint);
    std::vector<double> now;
    check_on_base(v, now, base_root, base, per_joint_key, plist[i], where, rd, t);
    if (per_joint) {
      for (std::size_t j = 0; j < t.dof; ++j) {
        Variable vj = v;
        vj.joint = static_cast<int>(j);
        vj.initial = now[std::min(j, now.size() - 1)];
        t.variables.push_back(vj);
      }
    } else {
      v.shared = per_joint_key;
      v.initial = now.front();
      t.variables.push_back(v);
    }
  }
}

// `cases` and `held_out`: one list of names, each case tried on the base.
void read_all_cases(ConfigSection& top, const TuningReader& rd, const Scenario& base, Tuning& t) {
  const std::string& source = rd.source;
  const YAML::Node& root = rd.root;
  t.cases = read_cases(top, root, "cases", source, true);
  t.held_out = read_cases(top, root, "held_out", source, false);
  {
    std::set<std::string> names;
    for (const auto* list : {&t.cases, &t.held_out})
      for (const auto& c : *list)
        if (!names.insert(c.name).second)
          throw InputError(source + ":" + std::to_string(c.line) + ": case name '" + c.name +
                           "' is used twice (cases and held_out share one list of names)");
  }
  if (!t.fixed.empty()) {
    try {
      (void)apply_scenario_settings(base, t.fixed, "the scenario", base.name);
    } catch (const InputError& e) {
      throw InputError(at_line(source, root["set"]) + "key 'set' is refused by the scenario: " + complaint(e.what()));
    }
  }
  for (const auto* list : {&t.cases, &t.held_out})
    for (const auto& c : *list) {
      auto settings = t.fixed;
      settings.insert(settings.end(), c.set.begin(), c.set.end());
      try {
        (void)apply_scenario_settings(base, settings, "the scenario", base.name);
      } catch (const InputError& e) {
        throw InputError(source + ":" + std::to_string(c.line) + ": case '" + c.name +
                         "' is refused by the scenario: " + complaint(e.what()));
      }
    }
}

// The objective, constraints, budget and algorithm.
void read_goal(ConfigSection& top, Tuning& t) {
  // Objective.
  {
    ConfigSection ob = top.section("objective");
    t.objective.worst = ob.choice("over", "worst", {"worst", "mean"}) == "worst";
    if (!ob.has("terms") || !ob.is_list("terms"))
      ob.fail("terms",
              "a list of {metric: rmse|max_abs_e|iae|tv|energy, weight: W, after: T (max_abs_e), "
              "joint_weights: [w1, …]}");
    std::vector<ConfigSection> ts = ob.section_list("terms");
    if (ts.empty()) ob.fail("terms", "the list is empty: give at least one term, e.g. {metric: rmse}");
    for (auto& ts_i : ts) {
      Term term;
      term.metric = metric_named(ts_i);
      term.weight = ts_i.number("weight", 1.0, Range::positive());
      if (term.metric == Metric::MaxAbsE) term.after = ts_i.number("after", -1.0, Range::any());
      term.joint_weights = ts_i.vector("joint_weights", std::vector<double>(t.dof, 1.0), t.dof, Range::non_negative());
      ts_i.finish();
      t.objective.terms.push_back(term);
    }
    ob.finish();
  }
  {
    ConfigSection cs = top.section("constraints");
    t.constraints.no_abort = cs.boolean("no_abort", true);
    t.constraints.no_safe_state = cs.boolean("no_safe_state", true);
    t.constraints.max_saturated_share = cs.number("max_saturated_share", 1.0, Range::closed(0.0, 1.0));
    cs.finish();
  }
  {
    ConfigSection b = top.section("budget");
    t.max_evaluations = static_cast<std::size_t>(b.integer("evaluations", 100, 1, static_cast<long>(kMaxEvaluations)));
    t.max_wall_s = b.number("wall_time", 0.0, Range::non_negative());
    b.finish();
  }
  std::vector<std::string> names;
  for (const auto& a : algorithms()) names.push_back(a.first);
  t.algorithm = top.choice("algorithm", "nlopt:LN_BOBYQA", names);
  t.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, 1L << 31));
  t.population = static_cast<std::size_t>(top.integer("population", 0, 0, 100000));
  // The CMA-ES recombine the better half: pamctl's needs 2 points a generation, pagmo's 5.
  const std::size_t least = t.algorithm == "cmaes" ? 2 : t.algorithm == "pagmo:cmaes" ? 5 : 1;
  if (t.population > 0 && t.population < least)
    top.fail("population", "0 (the default) or at least " + std::to_string(least) + " for algorithm " + t.algorithm +
                               " (got " + std::to_string(t.population) + ")");
}

}  // namespace

std::string Variable::name() const {
  if (joint < 0) return key;
  return key + "[" + std::to_string(joint) + "]";
}

double Variable::value(double x) const {
  x = std::clamp(x, 0.0, 1.0);
  if (log) return lo * std::pow(hi / lo, x);
  return lo + x * (hi - lo);
}

double Variable::unit(double v) const {
  const double u = log ? std::log(v / lo) / std::log(hi / lo) : (v - lo) / (hi - lo);
  return std::clamp(u, 0.0, 1.0);
}

std::size_t Tuning::constraint_count() const { return constraint_names().size(); }

std::vector<std::string> Tuning::constraint_names() const {
  std::vector<std::string> n;
  if (constraints.no_abort) n.emplace_back("no_abort");
  if (constraints.no_safe_state) n.emplace_back("no_safe_state");
  if (constraints.max_saturated_share < 1.0) n.emplace_back("max_saturated_share");
  return n;
}

std::string Tuning::fingerprint() const { return io::fingerprint_hex(file_text, base_yaml); }

Tuning parse_tuning(const std::string& text, const std::string& source, const fs::path& base_dir) {
  const YAML::Node root = io::load_yaml(text, source);
  if (!root.IsMap())
    throw InputError(source + ": a tuning file is a mapping (name, controller, base, parameters, cases, objective, …)");
  Tuning t;
  t.source = source;
  t.file_text = text;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff);
  t.name = top.text("name", "");
  if (const std::string bad = result_name_problem(t.name); !bad.empty())
    top.fail("name", "the tuning's name: " + bad + " (" + kResultNameRule + "; the default output is results/<name>)");
  t.description = top.text("description", "");

  const TuningReader rd{source, root};
  read_controller_type(top, t);
  const Scenario base = read_base(top, rd, base_dir, t);
  read_variables(top, rd, base, t);
  read_all_cases(top, rd, base, t);
  read_goal(top, t);
  top.finish();
  return t;
}

Tuning load_tuning(const fs::path& file) {
  const io::YamlFile f = io::read_yaml_file(file, "tuning file", 1u << 20);
  return parse_tuning(f.text, f.source, f.base_dir);
}

}  // namespace pamctl::tune
