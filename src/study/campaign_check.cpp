/// @file campaign_check.cpp
/// The campaign's support check (campaign_check.hpp), moved out of campaign_file.cpp, its
/// controllers checked in parallel: 171 scenario reads of ~1.7 ms each for rig-robustness.yaml
/// (9 controllers, 6 parameters), a serial start of ~0.3 s before the first run.

#include "campaign_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <set>
#include <utility>
#include <vector>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/campaign_sampling.hpp"

namespace pamctl {

bool campaign_detail::list_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

namespace {

using namespace campaign_detail;

std::string kind_name(CampaignParameter::Kind k) {
  switch (k) {
    case CampaignParameter::Kind::Uniform:
      return "uniform";
    case CampaignParameter::Kind::Normal:
      return "normal";
    case CampaignParameter::Kind::LogNormal:
      return "log_normal";
    case CampaignParameter::Kind::Choice:
      return "choice";
    case CampaignParameter::Kind::Grid:
      return "grid";
  }
  return "?";
}

// The values whose acceptance stands for the whole support: the ends (and a middle value, so an
// integer key given a continuous distribution is caught). Of a list: the scenario reader checks
// a number against a range and, for some keys, for being whole, so the smallest and the largest
// number and the first that is not whole stand for every number listed; each different word or
// list is tried once. Without this a list of 100 000 numbers was 100 000 scenario reads per
// controller (minutes); now it is at most three plus the words.
std::vector<std::pair<std::string, std::string>> support_probes(const CampaignParameter& p) {
  std::vector<std::pair<std::string, std::string>> v;  // (what, value)
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      v = {{"its low end", number_text(p.a)},
           {"its high end", number_text(p.b)},
           {"a value inside", number_text(0.5 * (p.a + p.b))}};
      break;
    case CampaignParameter::Kind::Normal:
    case CampaignParameter::Kind::LogNormal: {
      const bool normal = p.kind == CampaignParameter::Kind::Normal;
      v = {{p.lo > (normal ? -1e300 : 0.0)
                ? "its min"
                : (normal ? "its lower tail (-1e300: give min)" : "its lower tail (near 0: give min)"),
            number_text(normal ? p.lo : std::max(p.lo, 1e-300))},
           {p.hi < 1e300 ? "its max" : "its upper tail (1e300: give max)", number_text(p.hi)},
           {normal ? "its mean" : "its median", number_text(p.a)}};
      break;
    }
    case CampaignParameter::Kind::Choice:
    case CampaignParameter::Kind::Grid: {
      std::size_t lo = p.values.size(), hi = lo, fraction = lo;
      double vlo = 0, vhi = 0;
      std::set<std::string> others;
      std::vector<std::size_t> other_at;
      for (std::size_t i = 0; i < p.values.size(); ++i) {
        if (i % 4096 == 0) throw_if_interrupted();
        double x = 0;
        if (list_number(p.values[i], x)) {
          if (lo == p.values.size() || x < vlo) lo = i, vlo = x;
          if (hi == p.values.size() || x > vhi) hi = i, vhi = x;
          if (fraction == p.values.size() && x != std::floor(x)) fraction = i;
        } else if (others.insert(p.values[i]).second) {
          other_at.push_back(i);
        }
      }
      std::vector<std::size_t> at;
      for (const std::size_t i : {lo, hi, fraction})
        if (i < p.values.size() && std::find(at.begin(), at.end(), i) == at.end()) at.push_back(i);
      at.insert(at.end(), other_at.begin(), other_at.end());
      for (const std::size_t i : at) v.emplace_back("the value " + p.values[i], p.values[i]);
      break;
    }
  }
  return v;
}

// A scenario error of the generated text, without that text's line number (it means nothing in
// the campaign file): "the scenario:13: unknown key 'plant.P3' …" → "unknown key 'plant.P3' …".
std::string scenario_complaint(const std::string& what) {
  const std::string lead = "the scenario:";
  if (what.rfind(lead, 0) != 0) return what;
  std::size_t i = lead.size();
  while (i < what.size() && what[i] >= '0' && what[i] <= '9') ++i;
  return i + 1 < what.size() && what[i] == ':' ? what.substr(i + 2) : what;
}

}  // namespace

// Every path, over its support (support_probes: a few values per parameter, not one per listed
// value), for every controller: each controller's reads on one thread, its first refusal kept;
// the first refusal in controller order is thrown once all have ended.
void campaign_detail::check_support(const Campaign& c, const std::string& source,
                                    const std::function<std::string()>& set_prefix, unsigned threads,
                                    std::vector<Scenario>& bases) {
  std::vector<const CampaignParameter*> varied;
  for (const auto* ps : {&c.random, &c.grid})
    for (const auto& p : *ps) varied.push_back(&p);
  std::vector<std::vector<std::pair<std::string, std::string>>> probes;
  for (const auto* p : varied) probes.push_back(support_probes(*p));
  bases.assign(c.controllers.size(), Scenario{});
  std::vector<std::exception_ptr> refusal(c.controllers.size());
  std::vector<std::string> set_refusal(c.controllers.size());  // the complaint about 'set' (its line: set_prefix)
  const auto check = [&](std::size_t ci) {
    throw_if_interrupted();
    const std::string& type = c.controllers[ci];
    bases[ci] = campaign_controller_base(c, ci);
    const Scenario& sc = bases[ci];
    const std::string who = " (controller " + type + ")";
    Scenario fixed_sc;
    try {
      fixed_sc = apply_scenario_settings(sc, c.fixed, "the scenario", c.name);
    } catch (const InputError& e) {
      set_refusal[ci] = std::string("key 'set'") + who + ": " + scenario_complaint(e.what());
      return;
    }
    for (std::size_t k = 0; k < varied.size(); ++k) {
      const CampaignParameter& p = *varied[k];
      for (const auto& [what, value] : probes[k]) {
        throw_if_interrupted();
        try {
          (void)apply_scenario_settings(fixed_sc, {{p.path, value}}, "the scenario", c.name);
        } catch (const InputError& e) {
          throw InputError(source + ":" + std::to_string(p.line) + ": parameter '" + p.path + "' (" +
                           kind_name(p.kind) + ")" + who + ": " + what + " = " + value +
                           " is refused by the scenario: " + scenario_complaint(e.what()));
        }
      }
    }
  };
  parallel_for(c.controllers.size(), threads, [&](std::size_t ci, unsigned) {
    try {
      check(ci);
    } catch (...) {
      refusal[ci] = std::current_exception();
    }
  });
  for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) {
    if (!set_refusal[ci].empty()) throw InputError(set_prefix() + set_refusal[ci]);
    if (refusal[ci]) std::rethrow_exception(refusal[ci]);
  }
}

}  // namespace pamctl
