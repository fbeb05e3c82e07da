/// @file campaign_fdi_summary.cpp
/// A fault campaign's summary (campaign_summary.hpp, docs/campaigns.md "Fault campaigns"): per
/// fault case and magnitude the detection delay, missed detections, isolation accuracy, the
/// safe state's delay and the excursion beyond the envelope; the false alarms over the healthy
/// time. Made from the rows alone.

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "campaign_fdi_stats.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/study/campaign_sampling.hpp"
#include "pamctl/study/campaign_summary.hpp"

namespace pamctl {

namespace campaign_detail {

namespace {

using io::exact;

std::string g3(double v) { return format_number(v, 3); }

bool is_fault(const CampaignRow& r) { return r.fault != "none" && r.fault != "base"; }

void add(FaultGroup& g, const CampaignRow& r) {
  ++g.runs;
  if (!r.has_metrics()) {
    ++g.failed;
    return;
  }
  const CampaignFdiResult& d = r.fdi;
  const double onset = std::strtod(r.onset.c_str(), nullptr);
  if (d.false_alarm == 1) {
    ++g.early;
    return;
  }
  if (d.detected) {
    ++g.detected;
    g.delay_ms.push_back(1e3 * (d.detection_s - onset));
    g.correct += d.isolation_correct == 1 ? 1 : 0;
    ++g.named[d.component.empty()       ? std::string("nothing")
              : d.component == "supply" ? d.component
                                        : d.component + " " + std::to_string(d.joint)];
    if (std::isnan(d.doubling_s) || d.detection_s < d.doubling_s) ++g.before_doubling;
  } else {
    ++g.missed;
    if (std::isnan(d.doubling_s)) ++g.undecided;  // the run ended first
  }
  if (!std::isnan(d.safe_state_s) && d.safe_state_s >= onset) g.safe_ms.push_back(1e3 * (d.safe_state_s - onset));
  g.excursion_mrad.push_back(1e3 * d.excursion_rad);
}

}  // namespace

std::vector<FaultGroup> fault_groups(const Campaign& c, const std::vector<CampaignRow>& rows, bool per_controller) {
  std::map<std::pair<std::size_t, std::string>, FaultGroup> by;  // (fault point, controller)
  for (const auto& r : rows) {
    if (!is_fault(r)) continue;
    const CampaignRunId id = campaign_run_id(c, r.index);
    const CampaignFaultPoint p = campaign_fault_point(c, r.index);
    for (const std::string& who :
         per_controller ? std::vector<std::string>{"all", r.controller} : std::vector<std::string>{"all"}) {
      FaultGroup& g = by[{id.fault, who}];
      if (g.runs == 0) {
        g.label = r.fault;
        g.joint = r.fault_joint;
        g.muscle = r.fault_muscle;
        g.magnitude = r.magnitude.empty() ? std::string("default") : r.magnitude;
        g.controller = who;
        g.point = id.fault;
        g.incipient = r.fault == "encoder-gain" || (r.fault == "muscle-leak" && p.fault && p.fault->ramp > 0);
      }
      add(g, r);
    }
  }
  std::vector<FaultGroup> out;
  for (auto& [k, g] : by) {
    for (auto* v : {&g.delay_ms, &g.safe_ms, &g.excursion_mrad}) std::sort(v->begin(), v->end());
    out.push_back(std::move(g));
  }
  // The fault points in file order; in each, "all" before the controllers in the campaign's order.
  const auto rank = [&](const FaultGroup& g) {
    const auto at = std::find(c.controllers.begin(), c.controllers.end(), g.controller) - c.controllers.begin();
    return std::make_pair(g.point, g.controller == "all" ? 0 : 1 + at);
  };
  std::sort(out.begin(), out.end(), [&](const FaultGroup& a, const FaultGroup& b) { return rank(a) < rank(b); });
  return out;
}

std::map<std::string, Healthy> healthy_time(const std::vector<CampaignRow>& rows) {
  std::map<std::string, Healthy> h;
  for (const auto& r : rows) {
    if (!r.has_metrics() || r.fault == "base") continue;
    for (const std::string& who : {std::string("all"), r.controller}) {
      Healthy& s = h[who];
      const bool alarm = r.fdi.false_alarm == 1;
      if (is_fault(r)) {
        ++s.fault_runs;
        s.early += alarm ? 1 : 0;
        s.pre_onset_s += r.fdi.healthy_s;
      } else {
        ++s.runs;
        s.alarms += alarm ? 1 : 0;
        s.healthy_s += r.fdi.healthy_s;
      }
    }
  }
  return h;
}

std::string fault_label(const FaultGroup& g) {
  return g.label + (g.label == "supply-loss" ? std::string() : " j" + g.joint) +
         (g.muscle.empty() ? "" : " " + g.muscle);
}

namespace {

std::string quantiles(const std::vector<double>& v) {
  if (v.empty()) return "—";
  return g3(sorted_quantile(v, 0.5)) + " / " + g3(sorted_quantile(v, 0.95)) + " / " + g3(v.back());
}

std::string share(std::size_t k, std::size_t n) {
  return n ? g3(100.0 * static_cast<double>(k) / static_cast<double>(n)) + " %" : std::string("—");
}

std::string named_text(const FaultGroup& g) {
  std::vector<std::pair<std::size_t, std::string>> v;
  for (const auto& [k, n] : g.named) v.emplace_back(n, k);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < 3; ++i)
    s += (i ? ", " : "") + v[i].second + " ×" + std::to_string(v[i].first);
  return s.empty() ? "—" : s;
}

// Of the runs decided (detected, or |e| doubled), the share detected first; and the runs neither.
std::string doubling_text(const FaultGroup& g) {
  const std::size_t decided = g.detected + g.missed - g.undecided;
  return share(g.before_doubling, decided) + (g.undecided ? " (" + std::to_string(g.undecided) + " neither)" : "");
}

double per_hour(std::size_t n, double s) { return s > 0 ? static_cast<double>(n) / (s / 3600.0) : 0.0; }

}  // namespace

}  // namespace campaign_detail

using namespace campaign_detail;

std::string campaign_fdi_table(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::ostringstream m;
  m << "| fault | magnitude | runs | detected | missed | alarm before onset | delay p50 / p95 / max [ms] | "
       "isolation correct | named | safe state p50 / p95 / max [ms] | excursion p50 / p95 / max [mrad] | "
       "before doubling |\n|---|---|---:|---:|---:|---:|---|---:|---|---|---|---:|\n";
  for (const auto& g : fault_groups(c, rows, false))
    m << "| " << fault_label(g) << " | " << g.magnitude << " | " << g.runs
      << (g.failed ? " (" + std::to_string(g.failed) + " failed)" : "") << " | " << g.detected << " | " << g.missed
      << " | " << g.early << " | " << quantiles(g.delay_ms) << " | " << share(g.correct, g.detected) << " | "
      << named_text(g) << " | " << quantiles(g.safe_ms) << " | " << quantiles(g.excursion_mrad) << " | "
      << (g.incipient ? doubling_text(g) : std::string("—")) << " |\n";
  const auto h = healthy_time(rows);
  m << "\n| controller | healthy runs | false alarms | healthy time before onsets [h] | false alarms before onsets | "
       "healthy time [h] | false alarms / h |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& who : [&] {
         std::vector<std::string> v{"all"};
         v.insert(v.end(), c.controllers.begin(), c.controllers.end());
         return v;
       }()) {
    const auto it = h.find(who);
    if (it == h.end()) continue;
    const Healthy& s = it->second;
    m << "| " << who << " | " << s.runs << " | " << s.alarms << " | " << g3(s.pre_onset_s / 3600.0) << " | " << s.early
      << " | " << g3((s.healthy_s + s.pre_onset_s) / 3600.0) << " | "
      << g3(per_hour(s.alarms + s.early, s.healthy_s + s.pre_onset_s)) << " |\n";
  }
  return m.str();
}

std::string campaign_fdi_markdown(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::ostringstream m;
  m << "\n## Fault diagnosis\n\n"
    << "Per fault case and magnitude, over every controller and sample (docs/campaigns.md \"Fault campaigns\"): "
       "detected = the diagnosis's first alarm at or after the onset (delay from the onset); an alarm before the "
       "onset is a false alarm, not a detection; missed = no alarm. Isolation correct: of the detected runs, the "
       "share that named the fault's component and joint (named: what was named, most often first). Safe state: "
       "from the onset (the diagnosis or the supervisor's limit checks). Excursion: beyond the joint's pre-fault "
       "tracking envelope until the safe state, then from where the safe state found it. Before doubling "
       "(incipient faults: a growing leak, a gain drift): of the runs in which the fault was detected or |e| "
       "reached twice its envelope, the share detected first (neither: runs that ended with neither).\n\n"
    << campaign_fdi_table(c, rows)
    << "\nHealthy time: the healthy runs (fault none) whole, and the fault runs up to their onset. False alarms "
       "/ h: all false alarms over all healthy time.\n";
  return m.str();
}

std::string campaign_fdi_csv(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::ostringstream o;
  o << "fault,joint,muscle,magnitude,controller,runs,failed,detected,missed,alarm_before_onset,delay_ms_p50,"
       "delay_ms_p95,delay_ms_max,isolation_correct,isolation_share,safe_ms_p50,safe_ms_p95,safe_ms_max,"
       "excursion_mrad_p50,excursion_mrad_p95,excursion_mrad_max,before_doubling_share,neither_detected_nor_doubled\n";
  const auto q = [](const std::vector<double>& v) {
    if (v.empty()) return std::string(",,");
    return exact(sorted_quantile(v, 0.5)) + "," + exact(sorted_quantile(v, 0.95)) + "," + exact(v.back());
  };
  const auto ratio = [](std::size_t k, std::size_t n) {
    return n ? exact(static_cast<double>(k) / static_cast<double>(n)) : std::string();
  };
  for (const auto& g : fault_groups(c, rows, true))
    o << g.label << "," << g.joint << "," << g.muscle << "," << io::csv_field(g.magnitude) << "," << g.controller << ","
      << g.runs << "," << g.failed << "," << g.detected << "," << g.missed << "," << g.early << "," << q(g.delay_ms)
      << "," << g.correct << "," << ratio(g.correct, g.detected) << "," << q(g.safe_ms) << "," << q(g.excursion_mrad)
      << "," << (g.incipient ? ratio(g.before_doubling, g.detected + g.missed - g.undecided) : std::string()) << ","
      << (g.incipient ? std::to_string(g.undecided) : std::string()) << "\n";
  return o.str();
}

std::string campaign_false_alarms_csv(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::ostringstream o;
  o << "controller,healthy_runs,false_alarms,fault_runs,false_alarms_before_onset,healthy_s,pre_onset_s,"
       "false_alarms_per_h\n";
  const auto h = healthy_time(rows);
  std::vector<std::string> who{"all"};
  who.insert(who.end(), c.controllers.begin(), c.controllers.end());
  for (const auto& w : who) {
    const auto it = h.find(w);
    if (it == h.end()) continue;
    const Healthy& s = it->second;
    o << w << "," << s.runs << "," << s.alarms << "," << s.fault_runs << "," << s.early << "," << exact(s.healthy_s)
      << "," << exact(s.pre_onset_s) << "," << exact(per_hour(s.alarms + s.early, s.healthy_s + s.pre_onset_s)) << "\n";
  }
  return o.str();
}

}  // namespace pamctl
