/// @file campaign_faults.cpp
/// A campaign file's `faults:` section (campaign_faults.hpp, docs/campaigns.md "Fault campaigns"):
/// each case read and checked (type, joint, muscle side, magnitudes, onset), then tried on the
/// base scenario with `set` for every controller. Nothing here simulates (fuzz/fuzz_campaign.cpp).

#include "campaign_faults.hpp"

#include <algorithm>
#include <cmath>

#include "campaign_limits.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/campaign_sampling.hpp"

namespace pamctl {

std::size_t Campaign::fault_points() const {
  std::size_t n = 0;
  for (const auto& f : faults) n += f.points();
  return faults.empty() ? 1 : n;
}

namespace campaign_detail {

namespace {

// The scenario's fault types (io/simulation_section.cpp's kFaultKinds), and none.
const std::vector<std::string>& case_types() {
  static const std::vector<std::string> t{
      "none",         "encoder-dropout", "encoder-stuck",    "actuator-stuck", "valve-stuck",
      "supply-loss",  "command-limit",   "muscle-leak",      "muscle-burst",   "valve-blockage",
      "encoder-slip", "encoder-gain",    "coupling-backlash"};
  return t;
}

std::string list_text(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// "the scenario:13: unknown key …" → "unknown key …" (the generated text's line means nothing here).
std::string complaint(const std::string& what) {
  const std::string lead = "the scenario:";
  if (what.rfind(lead, 0) != 0) return what;
  std::size_t i = lead.size();
  while (i < what.size() && what[i] >= '0' && what[i] <= '9') ++i;
  return i + 1 < what.size() && what[i] == ':' ? what.substr(i + 2) : what;
}

bool whole_number(const std::string& s, double& v) {
  char* end = nullptr;
  v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(v);
}

// The onset's smallest and largest value (of its support).
std::pair<double, double> onset_support(ConfigSection& item, const CampaignParameter& p) {
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      return {p.a, p.b};
    case CampaignParameter::Kind::Normal:
    case CampaignParameter::Kind::LogNormal:
      return {p.lo, p.hi};
    default: {
      double lo = 1e300, hi = -1e300;
      for (const auto& v : p.values) {
        double x = 0;
        if (!whole_number(v, x)) item.fail("onset", "a choice of onsets lists numbers [s] (got " + v + ")");
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
      return {lo, hi};
    }
  }
}

// `onset`: a number [s], or one distribution as in `parameters:` (not a grid: it is drawn).
void read_onset(ConfigSection& item, const YAML::Node& node, CampaignFault& f, double duration) {
  const std::string kinds = "a number [s] or one of {uniform: [a, b]}, {normal: …}, {log_normal: …}, {choice: […]}";
  if (!item.has("onset")) item.fail("onset", "required for type " + f.type + ": when the fault starts, " + kinds);
  f.onset.path = "onset";
  f.onset.line = f.line;
  const YAML::Node on = node["onset"];
  if (on.IsScalar()) {
    f.onset.kind = CampaignParameter::Kind::Choice;
    f.onset.values = {number_text(item.number("onset", 0.0, Range::closed(-kMaxMagnitude, kMaxMagnitude)))};
  } else if (on.IsMap()) {
    ConfigSection sec = item.section("onset");
    std::vector<std::string> given;
    for (const char* k : {"uniform", "normal", "log_normal", "choice", "grid", "linspace", "logspace"})
      if (sec.has(k)) given.emplace_back(k);
    if (given.size() != 1) item.fail("onset", kinds + " (got " + (given.empty() ? "none" : list_text(given)) + ")");
    if (given[0] == "grid" || given[0] == "linspace" || given[0] == "logspace")
      item.fail("onset", "is drawn per sample, not swept: " + kinds + " (got " + given[0] + ")");
    std::size_t words = 0;
    read_distribution(sec, on, given[0], f.onset, words);
    sec.finish();
  } else {
    item.fail("onset", kinds);
  }
  const auto [lo, hi] = onset_support(item, f.onset);
  if (!(lo >= kEnvelopeFrom))
    item.fail("onset",
              "at least " + number_text(kEnvelopeFrom) + " s (the pre-fault tracking envelope is measured from " +
                  number_text(kEnvelopeFrom) + " s to the onset; got " +
                  (lo <= -1e299 ? std::string("an unbounded lower tail: give min") : number_text(lo) + " s") + ")");
  if (!(hi < duration))
    item.fail("onset", "before the end of the run (simulation.duration = " + number_text(duration) + " s; got " +
                           (hi >= 1e299 ? std::string("an unbounded upper tail: give max") : number_text(hi) + " s") +
                           ")");
}

CampaignFault read_case(ConfigSection item, const YAML::Node& node, std::size_t i, const Campaign& c, double duration) {
  CampaignFault f;
  f.line = node.Mark().is_null() ? 0 : node.Mark().line + 1;
  const std::string where = c.source + ":" + std::to_string(f.line) + ": key 'faults[" + std::to_string(i) + "]': ";
  if (!node.IsMap())
    throw InputError(where + "a fault case {type, joint, values, onset, …} or {type: none} (allowed types: " +
                     list_text(case_types()) + ")");
  if (!item.has("type")) item.fail("type", "required: one of " + list_text(case_types()));
  f.type = item.choice("type", "none", case_types());
  if (f.type == "none") {  // a healthy run: nothing else (finish() names any other key)
    item.finish();
    return f;
  }
  f.joint = static_cast<std::size_t>(item.integer("joint", 1, 1, static_cast<long>(c.dof)));
  const bool leak = f.type == "muscle-leak", muscle = leak || f.type == "muscle-burst";
  if (muscle)
    f.muscle = item.choice("muscle", "agonist", {"agonist", "antagonist"});
  else if (item.has("muscle"))
    item.fail("muscle",
              "applies only to type muscle-leak or muscle-burst (agonist or antagonist; type is " + f.type + ")");
  if (leak && item.has("ramp"))
    f.ramp = item.number("ramp", 0.0, {0.0, 1e7, false, false});
  else if (item.has("ramp"))
    item.fail("ramp", "applies only to type muscle-leak (the seconds to the full leak; type is " + f.type + ")");
  if (item.has("values")) {
    item.allow("values");
    const YAML::Node v = node["values"];
    if (!v.IsSequence() || v.size() == 0 || v.size() > 100)
      item.fail("values", "a list of 1 to 100 magnitudes (the scenario fault's value: numbers)");
    for (const auto& e : v) {
      double x = 0;
      if (!e.IsScalar() || !whole_number(e.Scalar(), x))
        item.fail("values", "the magnitudes are numbers (the scenario fault's value; got " +
                                (e.IsScalar() ? e.Scalar() : std::string("a list or mapping")) + ")");
      f.values.push_back(number_text(x));
    }
  }
  read_onset(item, node, f, duration);
  item.finish();
  return f;
}

// Case i tried on each controller's scenario: every magnitude at a middle onset, and the
// first magnitude at the onset's ends.
void try_case(const CampaignFault& f, std::size_t i, const Campaign& c, const std::vector<Scenario>& fixed) {
  if (f.type == "none") return;
  const std::vector<std::string> mags = f.values.empty() ? std::vector<std::string>{""} : f.values;
  std::vector<std::pair<std::string, std::string>> probes;  // (magnitude, onset)
  CampaignParameter p = f.onset;
  std::vector<double> ends;
  if (p.kind == CampaignParameter::Kind::Uniform) ends = {p.a, p.b, 0.5 * (p.a + p.b)};
  if (p.kind == CampaignParameter::Kind::Normal || p.kind == CampaignParameter::Kind::LogNormal) ends = {p.lo, p.hi};
  for (const auto& v : p.values) ends.push_back(std::strtod(v.c_str(), nullptr));
  for (const auto& m : mags) probes.emplace_back(m, number_text(ends.back()));
  for (std::size_t e = 0; e + 1 < ends.size(); ++e) probes.emplace_back(mags.front(), number_text(ends[e]));
  for (std::size_t k = 0; k < fixed.size(); ++k)
    for (const auto& [m, t] : probes) {
      throw_if_interrupted();
      try {
        (void)apply_scenario_settings(fixed[k], {{"faults", campaign_fault_yaml(f, m, t)}}, "the scenario", c.name);
      } catch (const InputError& e) {
        throw InputError(c.source + ":" + std::to_string(f.line) + ": key 'faults[" + std::to_string(i) + "]' (" +
                         f.type + ", controller " + c.controllers[k] +
                         "): " + (m.empty() ? std::string("its default magnitude") : "the magnitude " + m) +
                         " at onset " + t + " s is refused by the scenario: " + complaint(e.what()));
      }
    }
}

}  // namespace

void read_campaign_faults(const YAML::Node& root, Campaign& c) {
  std::vector<Scenario> fixed;
  for (const auto& base : c.bases->scenarios)
    fixed.push_back(apply_scenario_settings(base, c.fixed, "the scenario", c.name));
  for (const auto& s : fixed) c.fdi = c.fdi || s.simulation.fdi.enabled;
  const YAML::Node fn = root["faults"];
  if (!fn || fn.IsNull()) {
    c.base_faults = c.fdi && !fixed.front().simulation.faults.empty();
    return;
  }
  c.fdi = true;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", c.source, eff);
  if (!fixed.front().simulation.faults.empty())
    top.fail("faults",
             "the base scenario injects faults of its own (its faults: list); a campaign's faults: cases "
             "replace them run by run, and a healthy case could not: remove them from the base");
  if (!fn.IsSequence() || fn.size() == 0)
    top.fail("faults",
             "a non-empty list of fault cases {type, joint, muscle, values: [m1, m2, m3], onset: {uniform: "
             "[4, 8]}} or {type: none} (a healthy run)");
  if (fn.size() > kMaxFaultCases)
    top.fail("faults", "at most " + count_text(kMaxFaultCases) + " cases (got " + count_text(fn.size()) + ")");
  std::vector<ConfigSection> items = top.section_list("faults");
  const double duration = fixed.front().simulation.duration;
  std::size_t points = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    throw_if_interrupted();
    c.faults.push_back(read_case(items[i], fn[i], i, c, duration));
    points += c.faults.back().points();
    if (points > kMaxFaultPoints)
      top.fail("faults", "at most " + count_text(kMaxFaultPoints) + " magnitudes in all cases together");
  }
  for (std::size_t i = 0; i < c.faults.size(); ++i) try_case(c.faults[i], i, c, fixed);
}

}  // namespace campaign_detail

}  // namespace pamctl
