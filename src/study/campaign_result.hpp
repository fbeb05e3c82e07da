#pragma once
/// @file campaign_result.hpp
/// A campaign's result folder, shared by run_campaign and merge_campaign: its state
/// (campaign.json), its rows (runs.csv, journal.csv) and the finished result (runs.csv,
/// summary.md, summary.csv, figures/, worst/). Internal to the campaign's sources.

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "job_folder.hpp"
#include "pamctl/study/campaign_run.hpp"

namespace pamctl::campaign_detail {

inline constexpr JobKind kCampaignJob{"campaign", "campaign", "campaign.json", true};
inline constexpr const char* kRuns = "runs.csv";

struct StoredState {
  std::string fingerprint, name;
  std::size_t shard = 0, shards = 1;
  bool complete = false;
};
/// campaign.json's content.
nlohmann::ordered_json state_json(const Campaign& c, const CampaignOptions& opt, bool complete, std::size_t rows);
/// campaign.json as state_json(…).dump(2) writes it: the text a JobFolder keeps.
std::string state_text(const Campaign& c, const CampaignOptions& opt, bool complete, std::size_t rows);
StoredState read_state(const std::filesystem::path& dir);

/// The rows of a runs.csv or journal.csv. A journal's last line may be cut short (the process was
/// killed while writing it): that run is simply not done.
std::vector<CampaignRow> read_rows(const Campaign& c, const std::filesystem::path& f, bool journal);

[[nodiscard]] inline bool failed(const CampaignRow& r) { return r.status != "ok"; }

/// Writes runs.csv, summary.md, summary.csv, figures/ and worst/ into `dir` from the rows (sorted
/// or not). Made only from the rows and the campaign, so every way of running gives these bytes.
/// Returns summary.md's result table (empty for a shard).
std::string write_complete(const Campaign& c, std::vector<CampaignRow> rows, const std::filesystem::path& dir,
                           const CampaignOptions& opt);
/// campaign.yaml and base.yaml: what merge and --resume read the campaign back from.
void write_inputs(const Campaign& c, const std::filesystem::path& dir);

}  // namespace pamctl::campaign_detail
