/// @file fault_claims.cpp
/// The fault diagnosis's targets (docs/fault-diagnosis.md), judged from a fault campaign's rows
/// (evaluate_fault_claims, study/reproduce.hpp): one claim per target, one part per fault kind,
/// worded as the paper's claims are (claim_text.hpp). `pamctl reproduce`'s fault-diagnosis
/// section (reproduce_faults.cpp) lists them.

#include <string>
#include <vector>

#include "campaign_fdi_stats.hpp"
#include "claim_text.hpp"
#include "pamctl/study/reproduce.hpp"
#include "reproduce_parts.hpp"

namespace pamctl {

using namespace claim_text;
using campaign_detail::FaultGroup;

namespace reproduce_detail {

double fault_delay_p95_ms(const FaultGroup& g) { return g.delay_ms.empty() ? 0.0 : sorted_quantile(g.delay_ms, 0.95); }
double fault_excursion_p95_rad(const FaultGroup& g) {
  return g.excursion_mrad.empty() ? 0.0 : 1e-3 * sorted_quantile(g.excursion_mrad, 0.95);
}

FaultTargets fault_targets(const FaultGroup& g) {
  FaultTargets t;
  const bool clean = g.failed == 0 && g.early == 0;  // every run completed, none alarmed before its onset
  t.delay = clean && g.detected > 0 && g.missed == 0 && fault_delay_p95_ms(g) <= kFaultDelayP95Ms;
  t.isolation = g.detected > 0 &&  // the share as summary_faults.csv has it
                static_cast<double>(g.correct) / static_cast<double>(g.detected) >= kFaultIsolationShare;
  t.excursion = clean && !g.excursion_mrad.empty() && fault_excursion_p95_rad(g) <= kFaultExcursionP95Rad;
  t.before_doubling = clean && g.decided() > 0 && g.before_doubling == g.decided() && g.undecided == 0;
  return t;
}

}  // namespace reproduce_detail

namespace {

using namespace reproduce_detail;

std::string of(std::size_t k, std::size_t n) { return std::to_string(k) + " of " + std::to_string(n); }

/// What went wrong with a group's runs besides the target's number ("; 8 of 24 missed").
std::string troubles(const FaultGroup& g) {
  std::string s;
  if (g.missed) s += "; " + of(g.missed, g.runs) + " missed";
  if (g.early) s += "; " + of(g.early, g.runs) + " alarmed before the onset";
  if (g.failed) s += "; " + of(g.failed, g.runs) + " failed";
  return s;
}

Claim delay_claim(const std::vector<FaultGroup>& abrupt, const std::string& window) {
  Claim c{"Detection delay p95 ≤ " + fmt(kFaultDelayP95Ms) + " ms with no run missed, for every abrupt fault kind", "",
          "", "", window};
  Parts p;
  for (const auto& g : abrupt) {
    const std::string what = g.detected ? "p95 " + fmt(fault_delay_p95_ms(g)) + " ms" : "never detected";
    p.add(fault_targets(g).delay, fault_label(g) + " (" + what + troubles(g) + ")");
    c.evidence += (c.evidence.empty() ? "" : "; ") + fault_label(g) + ": " + of(g.detected, g.runs) + " detected" +
                  (g.detected ? ", p95 " + fmt(fault_delay_p95_ms(g)) + " ms" : "");
  }
  p.judge(c);
  return c;
}

Claim isolation_claim(const std::vector<FaultGroup>& abrupt, const std::string& window) {
  Claim c{"Isolation correct in ≥ " + fmt(100 * kFaultIsolationShare) +
              " % of the detected runs, for every abrupt fault kind",
          "", "", "", window};
  Parts p;
  for (const auto& g : abrupt) {
    const double share = g.detected ? static_cast<double>(g.correct) / static_cast<double>(g.detected) : 0.0;
    const std::string what = g.detected ? pct1(share) + " of " + std::to_string(g.detected) : "never detected";
    p.add(fault_targets(g).isolation, fault_label(g) + " (" + what + ")");
    c.evidence += (c.evidence.empty() ? "" : "; ") + fault_label(g) + ": " + of(g.correct, g.detected) + " named right";
  }
  p.judge(c);
  return c;
}

Claim excursion_claim(const std::vector<FaultGroup>& abrupt, const std::string& window) {
  Claim c{"Peak excursion beyond the pre-fault envelope p95 ≤ " + fmt(kFaultExcursionP95Rad) +
              " rad, for every abrupt fault kind",
          "", "", "", window};
  Parts p;
  for (const auto& g : abrupt) {
    const std::string what =
        g.excursion_mrad.empty() ? "no run completed" : "p95 " + fmt(fault_excursion_p95_rad(g)) + " rad";
    p.add(fault_targets(g).excursion, fault_label(g) + " (" + what + ")");
    c.evidence += (c.evidence.empty() ? "" : "; ") + fault_label(g) + ": p95 " +
                  (g.excursion_mrad.empty() ? std::string("–") : fmt(fault_excursion_p95_rad(g)) + " rad");
  }
  p.judge(c);
  return c;
}

Claim doubling_claim(const std::vector<FaultGroup>& incipient, const std::string& window) {
  Claim c{"The incipient faults (a gain drift, a growing leak) detected before the tracking error doubles", "", "", "",
          window};
  Parts p;
  for (const auto& g : incipient) {
    std::string what = g.decided() ? "detected before |e| doubled in " + of(g.before_doubling, g.decided()) +
                                         " runs that were detected or doubled"
                                   : std::string("never detected, and |e| never doubled either");
    if (g.undecided) what += "; " + of(g.undecided, g.runs) + " runs ended with neither";
    p.add(fault_targets(g).before_doubling, fault_label(g) + " (" + what + ")");
    c.evidence += (c.evidence.empty() ? "" : "; ") + fault_label(g) + ": " + what;
  }
  p.judge(c);
  return c;
}

Claim false_alarm_claim(const campaign_detail::Healthy& h) {
  const double hours = (h.healthy_s + h.pre_onset_s) / 3600.0;
  const std::size_t n = h.alarms + h.early;
  Claim c{"Zero false alarms on the healthy rig", "", "", "",
          "this campaign's healthy time: " + std::to_string(h.runs) + " healthy runs whole and " +
              std::to_string(h.fault_runs) + " fault runs up to their onset, " + fmt(hours) +
              " h (the target's own test is the 1800-run healthy campaign, 10 h)"};
  c.evidence = std::to_string(h.alarms) + " in the healthy runs, " + std::to_string(h.early) +
               " before an onset: " + fmt(hours > 0 ? static_cast<double>(n) / hours : 0.0) + " per hour";
  Parts p;
  p.add(n == 0 && hours > 0, std::to_string(n) + " false alarms in " + fmt(hours) + " h");
  p.judge(c);
  return c;
}

/// A target with no fault kind to judge: not judged.
Claim not_judged(Claim c) {
  c.mark = kClaimNotJudged;
  c.verdict = claim_verdict(kClaimNotJudged, "no fault kind of this sort in the campaign");
  if (c.evidence.empty()) c.evidence = "–";
  return c;
}

}  // namespace

std::vector<Claim> evaluate_fault_claims(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::vector<FaultGroup> abrupt, incipient;
  for (auto& g : campaign_detail::fault_groups(c, rows, false)) (g.incipient ? incipient : abrupt).push_back(g);
  const std::size_t per_kind = c.controllers.size() * c.samples;
  const std::string window = "fault campaign: " + std::to_string(per_kind) + " runs per fault kind (" +
                             std::to_string(c.controllers.size()) + " controllers × " + std::to_string(c.samples) +
                             " draws)";
  std::vector<Claim> out;
  for (auto* f : {&delay_claim, &isolation_claim, &excursion_claim}) {
    Claim cl = f(abrupt, window);
    out.push_back(abrupt.empty() ? not_judged(cl) : cl);
  }
  const Claim d = doubling_claim(incipient, window);
  out.push_back(incipient.empty() ? not_judged(d) : d);
  const auto healthy = campaign_detail::healthy_time(rows);
  const auto all = healthy.find("all");
  out.push_back(false_alarm_claim(all == healthy.end() ? campaign_detail::Healthy{} : all->second));
  return out;
}

}  // namespace pamctl
