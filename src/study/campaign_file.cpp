/// @file campaign_file.cpp
/// The campaign file's reader (campaign_file.hpp, docs/campaigns.md): every key, distribution and
/// limit checked, and every varied path tried on the base scenario for every controller, before
/// any run. Nothing here simulates, so the reader can be fuzzed on its own
/// (fuzz/fuzz_campaign.cpp).

#include "pamctl/study/campaign_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "../io/csv_fields.hpp"
#include "../io/yaml_file.hpp"
#include "campaign_check.hpp"
#include "campaign_faults.hpp"
#include "campaign_limits.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/io/result_name.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/campaign_sampling.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

using namespace campaign_detail;

std::string line_prefix(const std::string& source, const YAML::Node& n) {
  const auto m = n.Mark();
  return m.is_null() ? source + ": " : source + ":" + std::to_string(m.line + 1) + ": ";
}

// A YAML value as one line of flow text ("0.7", "[1, 2]", "levant").
std::string flow_text(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Flow << n;
  return e.c_str();
}

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

struct Reader {
  std::string source;
  YAML::Node root;

  [[noreturn]] void fail(const YAML::Node& at, const std::string& what) const {
    throw InputError(line_prefix(source, at) + what);
  }
};

// The values of a choice or a grid (YAML text each). `words`: the different values that are not
// numbers in the lists read so far (each costs a scenario read per controller in the schema check).
std::vector<std::string> list_values(ConfigSection& sec, const YAML::Node& node, const std::string& key,
                                     std::size_t& words) {
  sec.allow(key);
  const YAML::Node v = node[key];
  if (!v.IsSequence() || v.size() == 0)
    sec.fail(key, "a non-empty list of values (got " + (v.IsMap() ? std::string("a mapping") : flow_text(v)) + ")");
  if (v.size() > kMaxListValues)
    sec.fail(key, "at most " + count_text(kMaxListValues) + " values (got " + count_text(v.size()) +
                      "); linspace / logspace give up to " + count_text(kMaxPoints) + " points");
  std::vector<std::string> out;
  out.reserve(v.size());
  std::set<std::string> others;  // each is one scenario read per controller (support_probes)
  for (const auto& e : v) {
    if (out.size() % 4096 == 0) throw_if_interrupted();
    if (!e.IsScalar() && !e.IsSequence())
      sec.fail(key, "values are numbers, words or lists (got " + flow_text(e) + ")");
    out.push_back(flow_text(e));
    double x = 0;
    if (!list_number(out.back(), x) && others.insert(out.back()).second && words + others.size() > kMaxOtherValues)
      sec.fail(key, "the campaign's choices and grids list more than " + count_text(kMaxOtherValues) +
                        " different values that are not numbers (words, lists); at most " +
                        count_text(kMaxOtherValues) + " (numbers: up to " + count_text(kMaxListValues) + " per list)");
  }
  words += others.size();
  return out;
}

}  // namespace

// The distribution `k` (one of the kinds) of parameter `p`: its numbers or its values.
void campaign_detail::read_distribution(ConfigSection& sec, const YAML::Node& node, const std::string& k,
                                        CampaignParameter& p, std::size_t& words) {
  if (k == "uniform") {
    p.kind = CampaignParameter::Kind::Uniform;
    const auto ab = sec.list("uniform", 2, Range::closed(-kMaxMagnitude, kMaxMagnitude));
    if (!(ab[0] < ab[1]))
      sec.fail("uniform", "[low, high] with low < high (got [" + number_text(ab[0]) + ", " + number_text(ab[1]) + "])");
    p.a = ab[0];
    p.b = ab[1];
  } else if (k == "normal" || k == "log_normal") {
    const bool normal = k == "normal";
    p.kind = normal ? CampaignParameter::Kind::Normal : CampaignParameter::Kind::LogNormal;
    auto d = sec.section(k);
    const Range finite = Range::closed(-kMaxMagnitude, kMaxMagnitude);
    const Range positive{0.0, kMaxMagnitude, true, false};
    p.a = normal ? d.number("mean", 0.0, finite) : d.number("median", 1.0, positive);
    p.b = d.number(normal ? "std" : "sigma", 1.0, positive);
    p.lo = d.number("min", normal ? -1e300 : 0.0, finite);
    p.hi = d.number("max", 1e300, finite);
    if (!(p.lo < p.hi)) d.fail("max", "above min (got min " + number_text(p.lo) + ", max " + number_text(p.hi) + ")");
    const double zl = normal ? (p.lo - p.a) / p.b : (p.lo > 0 ? std::log(p.lo / p.a) / p.b : -1e300);
    const double zh = normal ? (p.hi - p.a) / p.b : std::log(p.hi / p.a) / p.b;
    if (normal_cdf(zh) - normal_cdf(zl) < 1e-6)
      d.fail("min", "the bounds [min, max] hold less than 1e-6 of the distribution: no draw would fall inside");
    d.finish();
  } else if (k == "choice") {
    p.kind = CampaignParameter::Kind::Choice;
    p.values = list_values(sec, node, "choice", words);
  } else if (k == "grid") {
    p.kind = CampaignParameter::Kind::Grid;
    p.values = list_values(sec, node, "grid", words);
  } else {
    p.kind = CampaignParameter::Kind::Grid;
    auto d = sec.section(k);
    const Range ends =
        k == "logspace" ? Range{0.0, kMaxMagnitude, true, false} : Range::closed(-kMaxMagnitude, kMaxMagnitude);
    const double from = d.number("from", 0.0, ends);
    const double to = d.number("to", 1.0, ends);
    const long n = d.integer("count", 2, 2, static_cast<long>(kMaxPoints));
    d.finish();
    p.values.reserve(static_cast<std::size_t>(n));
    for (long j = 0; j < n; ++j) {
      if (j % 4096 == 0) throw_if_interrupted();
      const double f = static_cast<double>(j) / static_cast<double>(n - 1);
      p.values.push_back(number_text(k == "logspace" ? from * std::pow(to / from, f) : from + (to - from) * f));
    }
  }
}

namespace {
CampaignParameter read_parameter(ConfigSection sec, const YAML::Node& node, std::size_t i, const Reader& rd,
                                 std::size_t& words) {
  CampaignParameter p;
  p.line = node.Mark().is_null() ? 0 : node.Mark().line + 1;
  const std::string where = "parameters[" + std::to_string(i) + "]";
  if (!node.IsMap()) rd.fail(node, where + ": a mapping {path: KEY, <distribution>: …} (got " + flow_text(node) + ")");
  p.path = sec.text("path", "");
  if (p.path.empty()) sec.fail("path", "the scenario key to vary, e.g. plant.muscle.force_scale");
  try {
    check_key_path(p.path);
  } catch (const InputError& e) {
    sec.fail("path", e.what());
  }
  static const std::vector<std::string> kinds{"uniform", "normal",   "log_normal", "choice",
                                              "grid",    "linspace", "logspace"};
  std::vector<std::string> given;
  for (const auto& k : kinds)
    if (sec.has(k)) given.push_back(k);
  if (given.size() != 1) {
    std::string g;
    for (const auto& k : given) g += (g.empty() ? "" : ", ") + k;
    rd.fail(node, where + " ('" + p.path + "'): exactly one of uniform, normal, log_normal, choice, grid, linspace, " +
                      "logspace (got " + (g.empty() ? "none" : g) + ")");
  }
  read_distribution(sec, node, given.front(), p, words);
  sec.finish();
  return p;
}

// The file's tree (after the size guards), and the keys of the campaign itself.
Campaign read_head(const std::string& text, const std::string& source, Reader& rd) {
  rd.root = io::load_yaml(text, source, [&] { campaign_detail::check_campaign_size(text, source); });
  if (!rd.root.IsMap()) rd.fail(rd.root, "a campaign file is a mapping (name, base, controllers, parameters, …)");
  Campaign c;
  c.source = source;
  c.file_text = text;
  return c;
}

void read_name(ConfigSection& top, Campaign& c) {
  c.name = top.text("name", "");
  if (c.name.empty())
    top.fail("name", "the campaign's name (a plain folder name: the default output is results/<name>)");
  if (const std::string bad = result_name_problem(c.name); !bad.empty())
    top.fail("name",
             "the campaign's name: " + bad + " (" + kResultNameRule + "; the default output is results/<name>)");
  c.description = top.text("description", "");
}

// The base scenario: a file (relative to the campaign file), a built-in name, or inline; or the
// stored text of a result (merge, MPI ranks).
Scenario read_base(ConfigSection& top, const Reader& rd, const Campaign& c, const fs::path& base_dir,
                   const std::string* stored_base_yaml, const fs::path* stored_base_dir) {
  const std::string& source = rd.source;
  Scenario base;
  const bool has_base = top.has("base"), has_inline = top.has("scenario");
  top.allow("scenario");
  if (has_base == has_inline)
    rd.fail(rd.root, "give the base scenario as exactly one of base: FILE (or a built-in name) and scenario: {…}");
  const std::string base_ref = has_base ? top.text("base", "") : "";
  if (stored_base_yaml) {
    base = parse_scenario(*stored_base_yaml, source + " (stored base)", stored_base_dir ? *stored_base_dir : base_dir);
  } else if (has_base) {
    const fs::path f = base_dir / base_ref;
    const auto names = builtin_scenario_names();
    if (std::find(names.begin(), names.end(), base_ref) != names.end() && !fs::exists(f))
      base = builtin_scenario(base_ref);
    else {
      try {
        base = load_scenario(f);
      } catch (const InputError& e) {
        top.fail("base", std::string("the base scenario: ") + e.what());
      }
    }
  } else {
    const YAML::Node inl = rd.root["scenario"];
    if (!inl.IsMap()) rd.fail(inl, "scenario: a scenario mapping (as in a scenario file)");
    YAML::Emitter e;
    e.SetDoublePrecision(17);
    e << inl;
    base = parse_scenario(e.c_str(), source + " (scenario:)", base_dir, c.name);
  }
  // Once more from its own effective text, as merge and MPI ranks read it (base.yaml): every
  // way of running a campaign then starts from the same text.
  if (!stored_base_yaml) base = parse_scenario(base.effective_yaml, base.source, base.base_dir, base.name);
  return base;
}

void read_controllers(ConfigSection& top, const Reader& rd, Campaign& c) {
  const YAML::Node cn = rd.root["controllers"];
  top.allow("controllers");
  const auto all = tracking_controller_types(), known = controller_types();
  std::string known_list;
  for (const auto& t : known) known_list += (known_list.empty() ? "" : ", ") + t;
  if (!cn || cn.IsNull())
    rd.fail(rd.root,
            "key 'controllers': a list of controller types, or all (every tracking type); allowed: " + known_list);
  if (cn.IsScalar() && cn.Scalar() == "all")
    c.controllers = all;
  else if (cn.IsSequence()) {
    for (const auto& e : cn) {
      const std::string t = e.IsScalar() ? e.Scalar() : flow_text(e);
      if (std::find(known.begin(), known.end(), t) == known.end())
        rd.fail(e, "key 'controllers': unknown controller type '" + t + "' (allowed: " + known_list + ", or all)");
      if (std::find(c.controllers.begin(), c.controllers.end(), t) != c.controllers.end())
        rd.fail(e, "key 'controllers': '" + t + "' is listed twice");
      c.controllers.push_back(t);
    }
    if (c.controllers.empty())
      rd.fail(cn, "key 'controllers': the list is empty; name at least one controller type (allowed: " + known_list +
                      ", or all)");
  } else
    rd.fail(cn, "key 'controllers': a list of controller types or all (got " + flow_text(cn) + ")");
}

// `set`: fixed settings, path → YAML value.
void read_fixed(ConfigSection& top, const Reader& rd, Campaign& c) {
  if (top.has("set")) {
    top.allow("set");
    const YAML::Node sn = rd.root["set"];
    if (!sn.IsMap()) rd.fail(sn, "key 'set': a mapping of scenario key paths to values (simulation.duration: 10)");
    for (const auto& kv : sn) {
      if (!kv.first.IsScalar())
        rd.fail(kv.first, "key 'set': a key is a scenario key path, not " + flow_text(kv.first));
      const std::string path = kv.first.as<std::string>();
      try {
        check_key_path(path);
      } catch (const InputError& e) {
        rd.fail(kv.first, std::string("key 'set': ") + e.what());
      }
      c.fixed.emplace_back(path, flow_text(kv.second));
    }
  }
}

// `parameters`: the random ones and the grid, each checked against the others and the limits.
void read_parameters(ConfigSection& top, const Reader& rd, Campaign& c) {
  if (top.has("parameters")) {
    if (!top.is_list("parameters")) top.fail("parameters", "a list of {path: KEY, <distribution>: …}");
    std::vector<ConfigSection> secs = top.section_list("parameters");
    const YAML::Node pn = rd.root["parameters"];
    if (secs.size() > kMaxParameters)
      top.fail("parameters",
               "at most " + count_text(kMaxParameters) + " varied keys (got " + count_text(secs.size()) + ")");
    std::set<std::string> seen;
    std::size_t points = 1, words = 0;  // grid points so far; different words and lists so far
    for (std::size_t i = 0; i < secs.size(); ++i) {
      throw_if_interrupted();
      CampaignParameter p = read_parameter(secs[i], pn[i], i, rd, words);
      if (!seen.insert(p.path).second)
        rd.fail(pn[i], "parameters[" + std::to_string(i) + "]: '" + p.path + "' is varied twice");
      for (const auto& f : c.fixed)
        if (f.first == p.path) rd.fail(pn[i], "'" + p.path + "' is both fixed (set) and varied (parameters)");
      if (p.kind == CampaignParameter::Kind::Grid) {
        if (p.values.size() > kMaxGridPoints / points)
          rd.fail(pn[i], "parameters[" + std::to_string(i) + "] ('" + p.path + "'): the grid has more than " +
                             count_text(kMaxGridPoints) + " points with this parameter's " +
                             count_text(p.values.size()) + " values (" + count_text(points) + " before it); at most " +
                             count_text(kMaxGridPoints) + " grid points");
        points *= p.values.size();
      }
      (p.kind == CampaignParameter::Kind::Grid ? c.grid : c.random).push_back(std::move(p));
    }
  }
}

// What the whole campaign must meet: sensors.noise_seed left to the samples, the number of runs.
void check_totals(ConfigSection& top, const Campaign& c) {
  if (c.per_sample_noise_seed) {
    bool named = false;
    for (const auto& f : c.fixed) named = named || f.first == "sensors.noise_seed";
    for (const auto* ps : {&c.random, &c.grid})
      for (const auto& p : *ps) named = named || p.path == "sensors.noise_seed";
    if (named)
      top.fail("noise_seed",
               "is per-sample (each sample's own noise seed), so sensors.noise_seed cannot also be set "
               "or varied: give noise_seed: base to set it yourself");
  }
  // grid points ≤ 10⁶, fault points ≤ 10³, samples ≤ 10⁷: the product is inside std::size_t.
  if (c.run_count() > kMaxRuns)
    top.fail("samples", "the campaign has " + count_text(c.run_count()) + " runs (" + count_text(c.grid_points()) +
                            " grid points × " + count_text(c.fault_points()) + " fault points × " +
                            count_text(c.samples) + " samples × " + count_text(c.controllers.size()) +
                            " controllers); at most " + count_text(kMaxRuns));
}

}  // namespace

std::size_t Campaign::grid_points() const {
  std::size_t n = 1;
  for (const auto& g : grid) n *= g.values.size();
  return n;
}

std::string Campaign::fingerprint() const { return io::fingerprint_hex(file_text, base_yaml); }

Campaign parse_campaign(const std::string& text, const std::string& source, const fs::path& base_dir,
                        const CampaignCheck& check) {
  return parse_campaign_with_base(text, source, base_dir, nullptr, nullptr, check);
}

Campaign parse_campaign_with_base(const std::string& text, const std::string& source, const fs::path& base_dir,
                                  const std::string* stored_base_yaml, const fs::path* stored_base_dir,
                                  const CampaignCheck& check) {
  Reader rd{source, {}};
  Campaign c = read_head(text, source, rd);
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(rd.root, "", source, eff);
  read_name(top, c);
  const Scenario base = read_base(top, rd, c, base_dir, stored_base_yaml, stored_base_dir);
  c.base_yaml = base.effective_yaml;
  c.base_name = base.name;
  c.base_dir = base.base_dir;
  c.dof = base.plant.dof();
  c.input = base.plant.type == "pam-rig" ? "u" : "tau";

  read_controllers(top, rd, c);
  c.samples = static_cast<std::size_t>(top.integer("samples", 1, 1, static_cast<long>(kMaxRuns)));
  c.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, 1L << 62));
  c.per_sample_noise_seed = top.choice("noise_seed", "per-sample", {"per-sample", "base"}) == "per-sample";
  c.tolerance = top.number("tolerance", c.tolerance, Range::positive());

  read_fixed(top, rd, c);
  read_parameters(top, rd, c);
  top.allow("faults");  // read once every other key is checked (campaign_faults.cpp)
  top.finish();
  check_totals(top, c);
  std::vector<Scenario> bases;  // every controller's, which every run starts from
  if (check.support) {
    check_support(
        c, source, [&] { return line_prefix(source, std::as_const(rd.root)["set"]); }, check.threads, bases);
  } else {
    for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) bases.push_back(campaign_controller_base(c, ci));
  }
  c.bases = campaign_bases(c, std::move(bases));
  read_campaign_faults(rd.root, c);
  check_totals(top, c);
  return c;
}

Campaign load_campaign(const fs::path& file, const CampaignCheck& check) {
  const io::YamlFile f = io::read_yaml_file(file, "campaign file", 1u << 20);
  return parse_campaign(f.text, f.source, f.base_dir, check);
}

}  // namespace pamctl
