/// @file campaign_rows_fdi.cpp
/// The diagnosis columns of runs.csv (campaign_rows_fdi.hpp): written exactly, read back with
/// every field checked against what a run writes.

#include "campaign_rows_fdi.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "../io/csv_fields.hpp"
#include "pamctl/error.hpp"

namespace pamctl {

void campaign_fdi_derive(const CampaignFaultPoint& p, CampaignFdiResult& d) {
  d.false_alarm = -1;
  d.isolation_correct = -1;
  if (p.type == "base") return;
  if (p.type == "none") {
    d.false_alarm = d.detected ? 1 : 0;
    return;
  }
  const bool before = d.detected && d.detection_s < p.onset_s;
  d.false_alarm = before ? 1 : 0;
  if (!d.detected || before) return;
  const bool joint = p.expected == "supply" || std::to_string(d.joint) == p.joint;
  d.isolation_correct = d.component == p.expected && joint ? 1 : 0;
}

namespace campaign_detail {

namespace {

std::string opt_number(double v) { return std::isnan(v) ? std::string() : io::exact(v); }
std::string flag(int v) { return v < 0 ? std::string() : std::to_string(v); }

}  // namespace

void append_fdi_fields(std::string& s, const CampaignFdiResult& d, bool metrics) {
  if (!metrics) {
    s += std::string(std::size(kFdiColumns), ',');
    return;
  }
  const bool named = !d.component.empty();
  for (const std::string& v :
       {std::string(d.detected ? "1" : "0"), opt_number(d.detection_s), opt_number(d.isolation_s), d.component,
        named ? std::to_string(d.joint) : std::string(), flag(d.isolation_correct), flag(d.false_alarm),
        opt_number(d.safe_state_s), opt_number(d.healthy_s), opt_number(d.excursion_rad), opt_number(d.doubling_s),
        io::exact(d.peak_encoder), io::exact(d.peak_chamber), io::exact(d.peak_torque)})
    s += "," + io::csv_field(v);
}

void parse_fault_fields(const std::vector<std::string>& f, std::size_t& k, CampaignRow& r, const CampaignFaultPoint& p,
                        const std::function<std::string(std::size_t)>& column, const std::string& where) {
  const std::string* want[] = {&p.type, &p.joint, &p.muscle, &p.magnitude, &p.onset};
  std::string* got[] = {&r.fault, &r.fault_joint, &r.fault_muscle, &r.magnitude, &r.onset};
  for (std::size_t q = 0; q < 5; ++q, ++k) {
    if (f[k] != *want[q])
      throw InputError(where + ": " + column(k) + ": run " + f[0] + " has '" + *want[q] + "' in this campaign (got '" +
                       f[k] + "')");
    *got[q] = f[k];
  }
}

void parse_fdi_fields(const std::vector<std::string>& f, std::size_t k, CampaignRow& r, const CampaignFaultPoint& p,
                      std::size_t dof, const std::function<std::string(std::size_t)>& column,
                      const std::string& where) {
  const auto bad = [&](std::size_t col, const std::string& what) {
    throw InputError(where + ": " + column(col) + ": " + what + " (got '" + f[col] + "')");
  };
  if (!r.has_metrics()) {
    for (std::size_t q = 0; q < std::size(kFdiColumns); ++q)
      if (!f[k + q].empty()) bad(k + q, "a run with status " + r.status + " has no diagnosis");
    return;
  }
  // A time or statistic: empty exactly when `present` is false, else finite and ≥ 0.
  const auto number = [&](std::size_t col, bool present, const std::string& when) -> double {
    const std::string& s = f[col];
    if (!present) {
      if (!s.empty()) bad(col, "empty " + when);
      return NAN;
    }
    char* end = nullptr;
    const double v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v < 0)
      bad(col, "a finite number >= 0, as a run writes it");
    return v;
  };
  CampaignFdiResult& d = r.fdi;
  if (f[k] != "0" && f[k] != "1") bad(k, "0 or 1");
  d.detected = f[k] == "1";
  d.detection_s = number(k + 1, d.detected, "when nothing was detected");
  d.component = f[k + 3];
  const bool named = !d.component.empty();
  if (named && std::none_of(std::begin(kFdiComponents), std::end(kFdiComponents),
                            [&](const char* n) { return d.component == n; }))
    bad(k + 3, "empty or one of encoder, valve, muscle-agonist, muscle-antagonist, supply, coupling");
  if (named && !d.detected) bad(k + 3, "empty when nothing was detected");
  d.isolation_s = number(k + 2, named, "when no component was named");
  if (named) {
    const std::string& j = f[k + 4];
    if (j.empty() || j.size() > 3 || !std::all_of(j.begin(), j.end(), [](char ch) { return ch >= '0' && ch <= '9'; }) ||
        std::stoul(j) < 1 || std::stoul(j) > dof)
      bad(k + 4, "the named component's joint, 1 to " + std::to_string(dof));
    d.joint = std::stoul(j);
  } else if (!f[k + 4].empty()) {
    bad(k + 4, "empty when no component was named");
  }
  d.safe_state_s = number(k + 7, r.status == "safe state", "unless the run reached the safe state");
  d.healthy_s = number(k + 8, true, "");
  const bool fault = p.type != "none" && p.type != "base";
  d.excursion_rad = number(k + 9, fault, "for a run without a fault of the campaign");
  d.doubling_s = f[k + 10].empty() ? NAN : number(k + 10, fault, "for a run without a fault of the campaign");
  if (!std::isnan(d.doubling_s) && d.doubling_s < p.onset_s) bad(k + 10, "empty or at or after the onset");
  d.peak_encoder = number(k + 11, true, "");
  d.peak_chamber = number(k + 12, true, "");
  d.peak_torque = number(k + 13, true, "");
  CampaignFdiResult want = d;
  campaign_fdi_derive(p, want);
  if (f[k + 5] != flag(want.isolation_correct))
    bad(k + 5, "'" + flag(want.isolation_correct) + "' for this run's fault and diagnosis");
  if (f[k + 6] != flag(want.false_alarm))
    bad(k + 6, "'" + flag(want.false_alarm) + "' for this run's fault and diagnosis");
  d.isolation_correct = want.isolation_correct;
  d.false_alarm = want.false_alarm;
}

}  // namespace campaign_detail

}  // namespace pamctl
