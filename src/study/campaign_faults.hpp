#pragma once
/// @file campaign_faults.hpp
/// A campaign file's `faults:` section (docs/campaigns.md "Fault campaigns"), and the
/// distribution reader it shares with `parameters:`. Internal to the campaign's sources.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/campaign_file.hpp"

namespace pamctl::campaign_detail {

/// The distribution `k` (uniform, normal, log_normal, choice, grid, linspace, logspace) of
/// `p` from `sec` (whose node is `node`); `words` counts the different non-number values listed
/// so far (campaign_file.cpp).
void read_distribution(ConfigSection& sec, const YAML::Node& node, const std::string& k, CampaignParameter& p,
                       std::size_t& words);

/// The earliest onset [s]: the pre-fault tracking envelope is measured over [kEnvelopeFrom, onset).
inline constexpr double kEnvelopeFrom = 0.5;
inline constexpr std::size_t kMaxFaultCases = 100;    // cases in `faults:`
inline constexpr std::size_t kMaxFaultPoints = 1000;  // magnitudes of every case together

/// Reads `faults:` of the campaign file `root` into c.faults (each case tried on c.bases with
/// `set` for every controller, at each magnitude and at its onset's ends), and sets c.fdi and
/// c.base_faults. Throws InputError naming the file, line, key and what is allowed.
void read_campaign_faults(const YAML::Node& root, Campaign& c);

}  // namespace pamctl::campaign_detail
