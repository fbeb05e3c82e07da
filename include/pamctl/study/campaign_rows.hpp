#pragma once
/// @file campaign_rows.hpp
/// The runs table (runs.csv, a shard's rows, the journal, an MPI rank's message): one CSV row per
/// run, its numbers written exactly (%.17g), so a row read back is the row that was computed.

#include <cstddef>
#include <string>
#include <vector>

#include "pamctl/study/campaign_file.hpp"

namespace pamctl {

struct CampaignRow {
  std::size_t index = 0, grid = 0, sample = 0;
  std::string controller;
  std::vector<std::string> values;  ///< one per varied key (campaign_settings order)
  std::string status;               ///< ok | safe state | aborted | error
  std::string reason;               ///< why (abort, fault, input error); empty when ok
  /// Per joint; empty when the run has no metrics (aborted, error).
  std::vector<double> rmse, max_abs_e, total_variation, energy;
  double saturated_share = 0;  ///< samples with a saturated command / samples
  [[nodiscard]] bool has_metrics() const { return !rmse.empty(); }
};

/// runs.csv's header and one row (no newline), and the row read back (throws InputError naming
/// `where` ("FILE:LINE") and the column for a row no run writes: a malformed row, values that are
/// not the campaign's for that run, a completed run's metric that is not finite and ≥ 0, metrics
/// of an aborted or refused run, a saturated share outside [0, 1]).
[[nodiscard]] std::string campaign_csv_header(const Campaign& c);
[[nodiscard]] std::string campaign_csv_row(const Campaign& c, const CampaignRow& r);
CampaignRow parse_campaign_row(const Campaign& c, const std::string& line, const std::string& where);

}  // namespace pamctl
