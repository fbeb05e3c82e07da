#pragma once
/// @file campaign_sampling.hpp
/// A campaign's runs and their values (docs/campaigns.md): run `index` is (grid point, sample,
/// controller), controller fastest; sample k's draws come from a generator seeded by
/// derive_seed(seed, k) alone (written-out splitmix64 and Box–Muller: the same draws with every
/// standard library), so a run's values do not depend on how the campaign is split.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/study/campaign_file.hpp"

namespace pamctl {

/// splitmix64 of seed and index: the seed of sample `index`.
[[nodiscard]] std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index) noexcept;

struct CampaignRunId {
  std::size_t index = 0, grid = 0, sample = 0, controller = 0;
  std::size_t fault = 0;  ///< the fault point (0 without a `faults:` section)
};
/// index = ((grid × fault_points + fault) × samples + sample) × controllers + controller.
[[nodiscard]] CampaignRunId campaign_run_id(const Campaign& c, std::size_t index);

/// The fault of run `index` (a campaign with fault columns, Campaign::fdi): its case, its texts
/// in runs.csv and the onset. Fault point f is case i's magnitude v, the cases in file order, the
/// magnitudes in list order. Case i's onset in sample k is drawn from the stream
/// derive_seed(derive_seed(seed, k), kOnsetStream + i): the same for every magnitude, controller
/// and grid point of the sample (common random numbers), and apart from the parameters' streams.
struct CampaignFaultPoint {
  const CampaignFault* fault = nullptr;         ///< null: no `faults:` section
  std::string type = "none";                    ///< the case's type, "none", or "base" (the base's own faults)
  std::string joint, muscle, magnitude, onset;  ///< runs.csv's texts (empty where they do not apply)
  double onset_s = 0.0;                         ///< [s]; 0 for none and base
  /// The component the diagnosis should name (encoder, valve, muscle-agonist, muscle-antagonist,
  /// supply, coupling); empty for none and base.
  std::string expected;
  /// The scenario's `faults:` value for this run (YAML flow text); empty: none (the base has no
  /// faults of its own when the campaign has a `faults:` section).
  std::string scenario_faults;
};
inline constexpr std::uint64_t kOnsetStream = 0x4641554C54ULL << 16;
[[nodiscard]] CampaignFaultPoint campaign_fault_point(const Campaign& c, std::size_t index);
/// The component a fault of `type` should be isolated as (docs/campaigns.md "Fault campaigns"):
/// encoder-* → encoder; valve-stuck, actuator-stuck, valve-blockage, command-limit → valve;
/// muscle-leak / muscle-burst → muscle-agonist or muscle-antagonist; supply-loss → supply;
/// coupling-backlash → coupling; "" for anything else (none).
/// The scenario's `faults:` list (flow YAML) of case `f` at `magnitude` (empty: the type's
/// default) starting at `onset` [s].
[[nodiscard]] std::string campaign_fault_yaml(const CampaignFault& f, const std::string& magnitude,
                                              const std::string& onset);
[[nodiscard]] std::string campaign_expected_component(const std::string& type, const std::string& muscle);

/// The values (YAML text) run `index` gives each varied key: random parameters then grid
/// parameters, in file order (then sensors.noise_seed when per-sample).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> campaign_settings(const Campaign& c, std::size_t index);
/// The scenario of run `index` (named <campaign>-<index>).
[[nodiscard]] Scenario campaign_scenario(const Campaign& c, std::size_t index);

/// The scenario every run of controller `ci` starts from: the campaign's base with that
/// controller switched in (before `set` and the run's values).
[[nodiscard]] Scenario campaign_controller_base(const Campaign& c, std::size_t ci);

/// campaign_controller_base() of every controller of a campaign, with what they were made from
/// (a Campaign's base, name and controllers), so that a run's scenario costs one parse, not three.
struct CampaignBases {
  std::string name, base_yaml, base_name;
  std::filesystem::path base_dir;
  std::vector<std::string> controllers;
  std::vector<Scenario> scenarios;  ///< one per controller
  [[nodiscard]] bool made_from(const Campaign& c) const;
};
/// c's bases from `scenarios` (campaign_controller_base(c, ci) for every ci, in order).
[[nodiscard]] std::shared_ptr<const CampaignBases> campaign_bases(const Campaign& c, std::vector<Scenario> scenarios);

}  // namespace pamctl
