#pragma once
/// @file campaign_run.hpp
/// `pamctl campaign`: a campaign's runs (or a shard's) into a resumable result folder
/// (docs/campaigns.md: runs.csv, summary.md, summary.csv, figures/, worst/).

#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>

#include "pamctl/study/campaign_executor.hpp"
#include "pamctl/study/campaign_file.hpp"

namespace pamctl {

class Progress;

struct CampaignOptions {
  std::filesystem::path out;
  bool force = false;
  bool resume = false;                ///< continue an interrupted campaign at `out`
  std::size_t shard = 0, shards = 1;  ///< run the indices i with i % shards == shard
  bool plots = true;
  bool worst_runs = true;  ///< re-run each controller's worst run with its log
  bool mat = false;        ///< the worst runs' log.mat beside their log.csv
  Progress* progress = nullptr;
};

struct CampaignReport {
  std::size_t total = 0, done = 0, failed = 0, skipped = 0;  ///< skipped: done before (resume)
  bool complete = false;                                     ///< false: interrupted
  double wall_s = 0;
  /// A complete result (not a shard): summary.md's result table (campaign_summary_table), for
  /// the tool to print. Empty otherwise (and when a complete campaign was only resumed).
  std::string table;
};

/// Runs (the campaign's runs in `shard`) and writes `out` (docs/campaigns.md: runs.csv,
/// summary.md, summary.csv, figures/, worst/; a shard writes runs.csv only). An interrupt ends the
/// campaign cleanly as an incomplete result that `resume` continues; an interrupt before a run
/// has ended writes nothing and throws Interrupted. Throws InputError when the target is refused
/// or (resume) holds another campaign.
CampaignReport run_campaign(const Campaign& c, const CampaignOptions& opt, const CampaignExecutor& exec);

/// A shard given as "I/N" (whole numbers, 0 <= I < N) as {I, N}, for CampaignOptions::shard and
/// shards; InputError "<what>: I/N with whole numbers 0 <= I < N, e.g. 0/4 (got '...')" otherwise.
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text, const std::string& what);

}  // namespace pamctl
