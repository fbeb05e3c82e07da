#pragma once
/// @file campaign_rows.hpp
/// The runs table (runs.csv, a shard's rows, the journal, an MPI rank's message): one CSV row per
/// run, its numbers written exactly (%.17g), so a row read back is the row that was computed.

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "pamctl/study/campaign_file.hpp"

namespace pamctl {

struct CampaignFaultPoint;

/// The fault diagnosis of a run, in a campaign with fault columns (Campaign::fdi;
/// docs/campaigns.md "Fault campaigns"). Times are absolute [s]; NaN where nothing applies (an
/// empty field in runs.csv).
struct CampaignFdiResult {
  bool detected = false;       ///< the diagnosis raised an alarm (at any time)
  double detection_s = NAN;    ///< its first alarm
  double isolation_s = NAN;    ///< the signature table's decision
  std::string component;       ///< what it named (empty: nothing)
  std::size_t joint = 0;       ///< 1-based; 0: nothing named
  int isolation_correct = -1;  ///< a fault detected at or after its onset: named right (1) or not (0); else −1
  int false_alarm = -1;        ///< a detection before the onset (or in a healthy run): 1; −1 for base faults
  double safe_state_s = NAN;   ///< when the supervisor entered the safe state
  double healthy_s = NAN;      ///< simulated time the diagnosis watched a healthy plant (to the onset)
  double excursion_rad = NAN;  ///< the peak excursion beyond the pre-fault envelope (fault runs)
  double doubling_s = NAN;     ///< when the tracking error first doubled its envelope (fault runs)
  double peak_encoder = 0, peak_chamber = 0, peak_torque = 0;  ///< the largest CUSUM statistics
};

/// The derived fields of `d` from its fault point and detection: false_alarm and
/// isolation_correct (what the row reader checks them against).
void campaign_fdi_derive(const CampaignFaultPoint& p, CampaignFdiResult& d);

struct CampaignRow {
  std::size_t index = 0, grid = 0, sample = 0;
  std::string controller;
  std::vector<std::string> values;  ///< one per varied key (campaign_settings order)
  std::string status;               ///< ok | safe state | aborted | error
  std::string reason;               ///< why (abort, fault, input error); empty when ok
  /// Per joint; empty when the run has no metrics (aborted, error).
  std::vector<double> rmse, max_abs_e, total_variation, energy;
  double saturated_share = 0;  ///< samples with a saturated command / samples
  /// Campaigns with fault columns (Campaign::fdi): the fault point's texts (campaign_fault_point)
  /// and the diagnosis (only for a run with metrics).
  std::string fault, fault_joint, fault_muscle, magnitude, onset;
  CampaignFdiResult fdi;
  [[nodiscard]] bool has_metrics() const { return !rmse.empty(); }
};

/// runs.csv's header and one row (no newline), and the row read back (throws InputError naming
/// `where` ("FILE:LINE") and the column for a row no run writes: a malformed row, values that are
/// not the campaign's for that run, a completed run's metric that is not finite and ≥ 0, metrics
/// of an aborted or refused run, a saturated share outside [0, 1]; with fault columns: a fault
/// that is not the run's, a time, statistic or component out of place or range, derived fields
/// that do not follow from the others).
[[nodiscard]] std::string campaign_csv_header(const Campaign& c);
[[nodiscard]] std::string campaign_csv_row(const Campaign& c, const CampaignRow& r);
CampaignRow parse_campaign_row(const Campaign& c, const std::string& line, const std::string& where);

}  // namespace pamctl
