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
};
[[nodiscard]] CampaignRunId campaign_run_id(const Campaign& c, std::size_t index);

/// The values (YAML text) run `index` gives each varied key: random parameters then grid
/// parameters, in file order (then sensors.noise_seed when per-sample).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> campaign_settings(const Campaign& c, std::size_t index);
/// The scenario of run `index` (named <campaign>-<index>).
[[nodiscard]] Scenario campaign_scenario(const Campaign& c, std::size_t index);

}  // namespace pamctl
