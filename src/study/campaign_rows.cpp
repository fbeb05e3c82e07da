/// @file campaign_rows.cpp
/// The runs table (campaign_rows.hpp): runs.csv's header, a run's row, and the row read back and
/// checked against the campaign. Nothing here simulates (fuzz/fuzz_campaign.cpp reads rows).

#include "pamctl/study/campaign_rows.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "../io/csv_fields.hpp"
#include "campaign_rows_fdi.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/campaign_sampling.hpp"

namespace pamctl {

using io::csv_field;
using io::csv_split;
using io::exact;

std::string campaign_csv_header(const Campaign& c) {
  std::string h = "run,grid,sample,controller";
  for (const auto& p : c.random) h += "," + csv_field(p.path);
  for (const auto& p : c.grid) h += "," + csv_field(p.path);
  if (c.per_sample_noise_seed) h += ",sensors.noise_seed";
  if (c.fdi) h += ",fault,fault_joint,fault_muscle,magnitude,onset";
  h += ",status,reason";
  for (const char* m : {"rmse", "max_abs_e", "tv", "energy"})
    for (std::size_t j = 1; j <= c.dof; ++j) h += std::string(",") + m + "_j" + std::to_string(j);
  h += ",saturated_share";
  if (c.fdi)
    for (const char* f : campaign_detail::kFdiColumns) h += std::string(",") + f;
  return h;
}

std::string campaign_csv_row(const Campaign& c, const CampaignRow& r) {
  std::string s = std::to_string(r.index) + "," + std::to_string(r.grid) + "," + std::to_string(r.sample) + "," +
                  csv_field(r.controller);
  for (const auto& v : r.values) s += "," + csv_field(v);
  if (c.fdi)
    for (const auto* v : {&r.fault, &r.fault_joint, &r.fault_muscle, &r.magnitude, &r.onset}) s += "," + csv_field(*v);
  s += "," + csv_field(r.status) + "," + csv_field(r.reason);
  for (const auto* m : {&r.rmse, &r.max_abs_e, &r.total_variation, &r.energy})
    for (std::size_t j = 0; j < c.dof; ++j) s += "," + (j < m->size() ? exact((*m)[j]) : std::string());
  s += "," + exact(r.saturated_share);
  if (c.fdi) campaign_detail::append_fdi_fields(s, r.fdi, r.has_metrics());
  return s;
}

CampaignRow parse_campaign_row(const Campaign& c, const std::string& line, const std::string& where) {
  bool ok = true;
  const std::vector<std::string> f = csv_split(line, ok);
  const std::size_t nv = c.random.size() + c.grid.size() + (c.per_sample_noise_seed ? 1 : 0);
  const std::size_t nf = c.fdi ? 5 : 0, nd = c.fdi ? std::size(campaign_detail::kFdiColumns) : 0;
  const std::size_t want = 4 + nv + nf + 2 + 4 * c.dof + 1 + nd;
  if (!ok) throw InputError(where + ": a malformed CSV row (unbalanced quotes)");
  if (f.size() != want)
    throw InputError(where + ": " + std::to_string(f.size()) + " fields, the campaign's rows have " +
                     std::to_string(want));
  const auto whole = [&](const std::string& s, const char* name) {
    if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      throw InputError(where + ": field '" + name + "' is not a whole number (got '" + s + "')");
    return static_cast<std::size_t>(std::stoull(s));
  };
  // What a run writes (run_campaign_index): metrics of a completed run (ok, safe state) are
  // finite and ≥ 0 (a non-finite state or command aborts the run, which then has none), and the
  // saturated share is in [0, 1] whatever the status.
  const auto column = [&](std::size_t col) {  // "column 12 (rmse_j1)", for messages
    bool hok = true;
    const std::vector<std::string> h = csv_split(campaign_csv_header(c), hok);
    return "column " + std::to_string(col + 1) + (col < h.size() ? " (" + h[col] + ")" : std::string());
  };
  const auto number = [&](std::size_t col, bool share) {
    const std::string& s = f[col];
    char* end = nullptr;
    const double v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v < 0 || (share && v > 1))
      throw InputError(where + ": " + column(col) + ": expected " +
                       (share ? "a share in [0, 1]" : "a finite number ≥ 0") + ", as a run writes it (got '" + s +
                       "')");
    return v;
  };
  CampaignRow r;
  r.index = whole(f[0], "run");
  if (r.index >= c.run_count())
    throw InputError(where + ": run " + f[0] + " is not in the campaign (0 to " + std::to_string(c.run_count() - 1) +
                     ")");
  const CampaignRunId id = campaign_run_id(c, r.index);
  r.grid = whole(f[1], "grid");
  r.sample = whole(f[2], "sample");
  r.controller = f[3];
  if (r.grid != id.grid || r.sample != id.sample || r.controller != c.controllers[id.controller])
    throw InputError(where + ": run " + f[0] + " is grid " + std::to_string(id.grid) + ", sample " +
                     std::to_string(id.sample) + ", " + c.controllers[id.controller] + " in this campaign");
  std::size_t k = 4;
  const auto settings = campaign_settings(c, r.index);
  for (std::size_t v = 0; v < nv; ++v, ++k) {
    if (f[k] != settings[v].second)
      throw InputError(where + ": " + column(k) + ": run " + f[0] + " has the value " + settings[v].second +
                       " in this campaign (got '" + f[k] + "')");
    r.values.push_back(f[k]);
  }
  const CampaignFaultPoint fp = c.fdi ? campaign_fault_point(c, r.index) : CampaignFaultPoint{};
  if (c.fdi) campaign_detail::parse_fault_fields(f, k, r, fp, column, where);  // k += 5
  r.status = f[k++];
  r.reason = f[k++];
  static const std::set<std::string> statuses{"ok", "safe state", "aborted", "error"};
  if (!statuses.count(r.status))
    throw InputError(where + ": field 'status' is one of ok, safe state, aborted, error (got '" + r.status + "')");
  const bool metrics = r.status == "ok" || r.status == "safe state";
  for (auto* m : {&r.rmse, &r.max_abs_e, &r.total_variation, &r.energy})
    for (std::size_t j = 0; j < c.dof; ++j, ++k) {
      if (metrics)
        m->push_back(number(k, false));
      else if (!f[k].empty())
        throw InputError(where + ": " + column(k) + ": a run with status " + r.status + " has no metrics (got '" +
                         f[k] + "')");
    }
  r.saturated_share = number(k++, true);
  if (c.fdi) campaign_detail::parse_fdi_fields(f, k, r, fp, c.dof, column, where);
  return r;
}

}  // namespace pamctl
