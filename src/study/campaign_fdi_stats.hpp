#pragma once
/// @file campaign_fdi_stats.hpp
/// A fault campaign's summary numbers (campaign_fdi_summary.cpp; docs/campaigns.md "Fault
/// campaigns"): the runs of each fault point, over every controller or one, and the healthy time
/// with its false alarms. What summary.md's fault tables and summary_faults.csv are written from,
/// and what `pamctl reproduce`'s fault-diagnosis section judges. Private to the library.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_rows.hpp"

namespace pamctl::campaign_detail {

/// The runs of one fault case at one magnitude (one controller or "all").
struct FaultGroup {
  std::string label, joint, muscle, magnitude, controller;
  bool incipient = false;  ///< encoder-gain, or a muscle-leak with a ramp
  std::size_t point = 0;   ///< the fault point
  std::size_t runs = 0, failed = 0, detected = 0, missed = 0, early = 0, correct = 0;
  std::size_t before_doubling = 0, undecided = 0;         ///< detected before |e| doubled; neither detected nor doubled
  std::vector<double> delay_ms, safe_ms, excursion_mrad;  ///< sorted (fault_groups)
  std::map<std::string, std::size_t> named;               ///< "valve 1" → runs (detected runs)
  /// The runs in which the fault was detected or |e| doubled (the before-doubling share's runs).
  [[nodiscard]] std::size_t decided() const { return detected + missed - undecided; }
};

/// The healthy time of the healthy runs (fault none, whole) and of the fault runs (to their onset).
struct Healthy {
  std::size_t runs = 0, alarms = 0, fault_runs = 0, early = 0;
  double healthy_s = 0, pre_onset_s = 0;
};

/// The fault points' groups in file order; per_controller: each point's "all" followed by one per
/// controller (the campaign's order). Runs without a fault (none, base) are left out.
std::vector<FaultGroup> fault_groups(const Campaign& c, const std::vector<CampaignRow>& rows, bool per_controller);

/// The healthy time by controller and "all" (runs with metrics, base runs left out).
std::map<std::string, Healthy> healthy_time(const std::vector<CampaignRow>& rows);

/// The group's label as the tables print it ("valve-stuck j1", "muscle-leak j1 agonist", "supply-loss").
std::string fault_label(const FaultGroup& g);

}  // namespace pamctl::campaign_detail
