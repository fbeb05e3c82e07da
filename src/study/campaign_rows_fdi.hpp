#pragma once
/// @file campaign_rows_fdi.hpp
/// The diagnosis columns of runs.csv (campaign_rows.hpp, docs/campaigns.md "Fault campaigns"):
/// written and read back checked. Internal to the campaign's sources.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/campaign_sampling.hpp"

namespace pamctl::campaign_detail {

inline constexpr const char* kFdiColumns[] = {
    "fdi_detected",      "fdi_detection_s",  "fdi_isolation_s",  "fdi_component",  "fdi_joint",
    "isolation_correct", "false_alarm",      "safe_state_s",     "healthy_s",      "excursion_rad",
    "doubling_s",        "fdi_peak_encoder", "fdi_peak_chamber", "fdi_peak_torque"};

/// The components the signature table names (fdi::to_string(Component)).
inline constexpr const char* kFdiComponents[] = {"encoder",           "valve",  "muscle-agonist",
                                                 "muscle-antagonist", "supply", "coupling"};

/// Appends ",…" for the kFdiColumns (all empty for a run without metrics).
void append_fdi_fields(std::string& s, const CampaignFdiResult& d, bool metrics);
/// Reads the 5 fault columns (fault, fault_joint, fault_muscle, magnitude, onset) from f[k…]
/// into r, each checked against the run's fault point `p`; advances k past them.
void parse_fault_fields(const std::vector<std::string>& f, std::size_t& k, CampaignRow& r, const CampaignFaultPoint& p,
                        const std::function<std::string(std::size_t)>& column, const std::string& where);
/// Reads the kFdiColumns from f[k…] into r.fdi, checked (r.status set; `column(k)` names a
/// column in messages): InputError naming `where`, the column and what a run writes there.
void parse_fdi_fields(const std::vector<std::string>& f, std::size_t k, CampaignRow& r, const CampaignFaultPoint& p,
                      std::size_t dof, const std::function<std::string(std::size_t)>& column, const std::string& where);

}  // namespace pamctl::campaign_detail
