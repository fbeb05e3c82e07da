#pragma once
/// @file campaign_merge.hpp
/// `pamctl campaign merge`: shard results joined into one complete result.

#include <filesystem>
#include <vector>

#include "pamctl/study/campaign_run.hpp"

namespace pamctl {

/// Joins shard results into one complete result at `opt.out` (every index exactly once; the
/// same campaign). Throws InputError naming the folder at fault, and when `opt.out` is a shard,
/// inside one or holds one (resolved paths).
CampaignReport merge_campaign(const std::vector<std::filesystem::path>& shards, const CampaignOptions& opt);

}  // namespace pamctl
