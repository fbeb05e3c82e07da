/// @file campaign_sampling.cpp
/// A campaign's runs and their values (campaign_sampling.hpp): the run order, the seeded draws
/// and the scenario of a run. Nothing here simulates.

#include "pamctl/study/campaign_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pamctl/error.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

namespace {

// The base with each controller switched in, parsed once per call site.
Scenario base_scenario(const Campaign& c) {
  return parse_scenario(c.base_yaml, "campaign " + c.name + " (base scenario " + c.base_name + ")", c.base_dir,
                        c.base_name);
}

double unit_uniform(std::uint64_t& state) {  // [0, 1) with 53 bits, from splitmix64
  state += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// A standard normal draw (Box–Muller, one of the pair): written out rather than
// std::normal_distribution so that the draws are the same with every standard library.
double standard_normal(std::uint64_t& state) {
  const double u1 = 1.0 - unit_uniform(state);  // (0, 1]
  const double u2 = unit_uniform(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

std::string draw(const CampaignParameter& p, std::uint64_t seed) {
  std::uint64_t st = seed;
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      return number_text(p.a + (p.b - p.a) * unit_uniform(st));
    case CampaignParameter::Kind::Choice:
      return p.values[std::min(p.values.size() - 1,
                               static_cast<std::size_t>(unit_uniform(st) * static_cast<double>(p.values.size())))];
    case CampaignParameter::Kind::Normal:
    case CampaignParameter::Kind::LogNormal:
      // Truncation by rejection; parse_campaign made sure the bounds hold ≥ 1e-6 of the mass.
      for (int k = 0; k < 100'000'000; ++k) {
        const double z = standard_normal(st);
        const double v = p.kind == CampaignParameter::Kind::Normal ? p.a + p.b * z : p.a * std::exp(p.b * z);
        if (v >= p.lo && v <= p.hi) return number_text(v);
      }
      throw NumericalError("campaign parameter '" + p.path + "': no draw inside the truncation bounds");
    case CampaignParameter::Kind::Grid:
      break;
  }
  throw std::logic_error("draw: grid parameters are not drawn");
}

}  // namespace

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index) noexcept {
  std::uint64_t z = seed ^ (index * 0xD6E8FEB86659FD93ULL + 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

CampaignRunId campaign_run_id(const Campaign& c, std::size_t index) {
  CampaignRunId id;
  id.index = index;
  id.controller = index % c.controllers.size();
  const std::size_t gs = index / c.controllers.size();
  id.sample = gs % c.samples;
  const std::size_t gf = gs / c.samples;  // without faults: the grid point
  id.fault = gf % c.fault_points();
  id.grid = gf / c.fault_points();
  return id;
}

std::string campaign_expected_component(const std::string& type, const std::string& muscle) {
  if (type.rfind("encoder-", 0) == 0) return "encoder";
  if (type == "valve-stuck" || type == "actuator-stuck" || type == "valve-blockage" || type == "command-limit")
    return "valve";
  if (type == "muscle-leak" || type == "muscle-burst")
    return muscle == "antagonist" ? "muscle-antagonist" : "muscle-agonist";
  if (type == "supply-loss") return "supply";
  if (type == "coupling-backlash") return "coupling";
  return "";
}

CampaignFaultPoint campaign_fault_point(const Campaign& c, std::size_t index) {
  CampaignFaultPoint p;
  if (c.faults.empty()) {
    if (c.base_faults) p.type = "base";
    return p;
  }
  const CampaignRunId id = campaign_run_id(c, index);
  std::size_t f = id.fault, i = 0;
  while (f >= c.faults[i].points()) f -= c.faults[i++].points();
  const CampaignFault& k = c.faults[i];
  p.fault = &k;
  p.type = k.type;
  if (k.type == "none") return p;  // a healthy run (the base has no faults of its own: campaign_faults.cpp)
  p.joint = std::to_string(k.joint);
  p.muscle = k.muscle;
  p.magnitude = k.values.empty() ? std::string() : k.values[f];
  p.onset = draw(k.onset, derive_seed(derive_seed(c.seed, id.sample), kOnsetStream + i));
  p.onset_s = std::strtod(p.onset.c_str(), nullptr);
  p.expected = campaign_expected_component(k.type, k.muscle);
  p.scenario_faults = campaign_fault_yaml(k, p.magnitude, p.onset);
  return p;
}

std::string campaign_fault_yaml(const CampaignFault& f, const std::string& magnitude, const std::string& onset) {
  std::string y = "[{type: " + f.type + ", joint: " + std::to_string(f.joint) + ", start: " + onset;
  if (!magnitude.empty()) y += ", value: " + magnitude;
  if (!f.muscle.empty()) y += ", muscle: " + f.muscle;
  if (f.ramp >= 0) y += ", ramp: " + number_text(f.ramp);
  return y + "}]";
}

std::vector<std::pair<std::string, std::string>> campaign_settings(const Campaign& c, std::size_t index) {
  const CampaignRunId id = campaign_run_id(c, index);
  const std::uint64_t sample_seed = derive_seed(c.seed, id.sample);
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t p = 0; p < c.random.size(); ++p)
    out.emplace_back(c.random[p].path, draw(c.random[p], derive_seed(sample_seed, p)));
  // Grid point g: the last grid parameter varies fastest.
  std::size_t g = id.grid;
  std::vector<std::string> gv(c.grid.size());
  for (std::size_t p = c.grid.size(); p-- > 0;) {
    gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
    g /= c.grid[p].values.size();
  }
  for (std::size_t p = 0; p < c.grid.size(); ++p) out.emplace_back(c.grid[p].path, gv[p]);
  if (c.per_sample_noise_seed) out.emplace_back("sensors.noise_seed", std::to_string(sample_seed >> 2));
  return out;
}

Scenario campaign_scenario(const Campaign& c, std::size_t index) {
  const CampaignRunId id = campaign_run_id(c, index);
  auto settings = c.fixed;
  for (auto& kv : campaign_settings(c, index)) settings.push_back(std::move(kv));
  if (const CampaignFaultPoint f = campaign_fault_point(c, index); !f.scenario_faults.empty())
    settings.emplace_back("faults", f.scenario_faults);
  Scenario made;
  const Scenario& sc = c.bases && c.bases->made_from(c) ? c.bases->scenarios[id.controller]
                                                        : (made = campaign_controller_base(c, id.controller));
  // The source names the campaign, not its file: a row's reason then reads the same whichever
  // copy of the campaign (file, shard, MPI message) the run was made from.
  return apply_scenario_settings(sc, settings, "campaign " + c.name + " run " + std::to_string(index),
                                 c.name + "-" + std::to_string(index));
}

bool CampaignBases::made_from(const Campaign& c) const {
  return name == c.name && base_yaml == c.base_yaml && base_name == c.base_name && base_dir == c.base_dir &&
         controllers == c.controllers;
}

Scenario campaign_controller_base(const Campaign& c, std::size_t ci) {
  return with_controller(base_scenario(c), c.controllers.at(ci));
}

std::shared_ptr<const CampaignBases> campaign_bases(const Campaign& c, std::vector<Scenario> scenarios) {
  auto b = std::make_shared<CampaignBases>();
  b->name = c.name;
  b->base_yaml = c.base_yaml;
  b->base_name = c.base_name;
  b->base_dir = c.base_dir;
  b->controllers = c.controllers;
  b->scenarios = std::move(scenarios);
  return b;
}

}  // namespace pamctl
