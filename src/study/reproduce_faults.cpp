/// @file reproduce_faults.cpp
/// `pamctl reproduce`'s fault-diagnosis section (not in the paper): a small fault campaign on the
/// PAM rig (docs/campaigns.md "Fault campaigns"), run as the robustness section's campaign is
/// (reproduce_campaign.cpp: in memory, every core, seeded). Its file is the first samples of
/// scenarios/campaigns/faults-small.yaml: the same seed, parameters, faults and base, so its runs
/// are that campaign's runs of those samples (tests/study/test_reproduce.cpp checks it). The
/// verdicts against the diagnosis's targets are fault_claims.cpp's.

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "campaign_fdi_stats.hpp"
#include "claim_text.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/study/progress.hpp"
#include "reproduce_parts.hpp"

namespace pamctl::reproduce_detail {

std::string fault_campaign_text(std::size_t samples) {
  return "# pamctl reproduce's fault-diagnosis section: the first " + std::to_string(samples) +
         " samples of scenarios/campaigns/faults-small.yaml\n"
         "# (run it again: pamctl campaign fault_campaign.yaml -o DIR)\n"
         "name: reproduce-faults\n"
         "description: >\n"
         "  Every fault kind at its middle magnitude and healthy runs on the PAM rig (fdi on, acting), onset\n"
         "  uniform in [4, 8] s, EAFSMC, SMC and STA, draws of the angle and pressure noise.\n"
         "scenario: {plant: {type: pam-rig}}\n"
         "controllers: [eafsmc, smc, sta]\n"
         "samples: " +
         std::to_string(samples) +
         "\n"
         "seed: 34\n"
         "tolerance: 0.05\n"
         "set:\n"
         "  simulation.duration: 12\n"
         "  fdi.enabled: true\n"
         "parameters:\n"
         "  - path: sensors.noise_std\n"
         "    log_normal: {median: 3.0e-4, sigma: 0.7, max: 2.0e-3}\n"
         "  - path: sensors.pressure_noise_std\n"
         "    uniform: [0, 3000]\n"
         "faults:\n"
         "  - {type: none}\n"
         "  - {type: encoder-dropout, joint: 1, onset: {uniform: [4, 8]}}\n"
         "  - {type: encoder-stuck, joint: 2, onset: {uniform: [4, 8]}}\n"
         "  - {type: encoder-slip, joint: 1, values: [0.02], onset: {uniform: [4, 8]}}\n"
         "  - {type: encoder-gain, joint: 2, values: [0.01], onset: {uniform: [4, 8]}}\n"
         "  - {type: valve-stuck, joint: 1, values: [7], onset: {uniform: [4, 8]}}\n"
         "  - {type: valve-blockage, joint: 1, values: [0.2], onset: {uniform: [4, 8]}}\n"
         "  - {type: command-limit, joint: 1, values: [0.15], onset: {uniform: [4, 8]}}\n"
         "  - {type: muscle-leak, joint: 1, muscle: agonist, values: [1.0e-9], ramp: 2, onset: {uniform: [4, 8]}}\n"
         "  - {type: muscle-burst, joint: 1, muscle: antagonist, values: [2.75e-8], onset: {uniform: [4, 8]}}\n"
         "  - {type: supply-loss, joint: 1, values: [1.0e5], onset: {uniform: [4, 8]}}\n"
         "  - {type: coupling-backlash, joint: 1, values: [0.05], onset: {uniform: [4, 8]}}\n";
}

FaultCampaign run_fault_campaign(std::size_t samples, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  FaultCampaign r{parse_campaign(fault_campaign_text(samples), "<reproduce fault campaign>", "."),
                  {},
                  0,
                  std::max(1u, std::thread::hardware_concurrency())};
  r.rows = run_campaign_rows(r.campaign, thread_executor(r.threads), progress);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

namespace {

using claim_text::fmt;

/// A magnitude as the report prints numbers ("1e-9", not "1e-09"); "default" stays.
std::string magnitude_text(const std::string& m) {
  char* end = nullptr;
  const double v = std::strtod(m.c_str(), &end);
  return !m.empty() && end && *end == '\0' ? fmt(v) : m;
}

std::string pair_q(const std::vector<double>& sorted, double scale) {
  if (sorted.empty()) return "—";
  return fmt(scale * sorted_quantile(sorted, 0.5)) + " / " + fmt(scale * sorted_quantile(sorted, 0.95));
}

/// The per-fault table: one row per fault point, over every controller and draw.
std::string fault_table(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::string md = markdown_header({"fault", "magnitude", "runs", "detected", "delay p50 / p95 [ms]",
                                    "isolation correct", "excursion p50 / p95 [rad]"});
  for (const auto& g : campaign_detail::fault_groups(c, rows, false)) {
    std::string runs = std::to_string(g.runs);
    if (g.failed) runs += " (" + std::to_string(g.failed) + " failed)";
    std::string detected = std::to_string(g.detected);
    if (g.early) detected += " (" + std::to_string(g.early) + " alarms before the onset)";
    md += markdown_row({campaign_detail::fault_label(g), magnitude_text(g.magnitude), runs, detected,
                        pair_q(g.delay_ms, 1.0),
                        g.detected ? claim_text::pct1(static_cast<double>(g.correct) / static_cast<double>(g.detected))
                                   : std::string("—"),
                        pair_q(g.excursion_mrad, 1e-3)});
  }
  return md;
}

/// "eafsmc, smc and sta".
std::string listed(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i == 0 ? "" : i + 1 == v.size() ? " and " : ", ") + v[i];
  return s;
}

/// "none", "1 (a)", "2 (a, b)": how many kinds and which.
std::string count_of(const std::vector<std::string>& v) {
  return v.empty() ? std::string("none") : std::to_string(v.size()) + " (" + listed(v) + ")";
}

/// The sentences that sum the verdicts up: per target how many kinds meet it, which meet all three.
std::string summary_sentences(const FaultCampaign& r, const std::vector<Claim>& claims) {
  std::vector<std::string> delay, isolation, excursion, all_met, doubling;
  std::size_t abrupt = 0, incipient = 0;
  for (const auto& g : campaign_detail::fault_groups(r.campaign, r.rows, false)) {
    const FaultTargets t = fault_targets(g);
    const std::string label = campaign_detail::fault_label(g);
    if (g.incipient) {
      ++incipient;
      if (t.before_doubling) doubling.push_back(label);
      continue;
    }
    ++abrupt;
    if (t.delay) delay.push_back(label);
    if (t.isolation) isolation.push_back(label);
    if (t.excursion) excursion.push_back(label);
    if (t.delay && t.isolation && t.excursion) all_met.push_back(label);
  }
  bool every = !claims.empty();
  for (const auto& c : claims) every = every && c.mark == kClaimConfirmed;
  std::ostringstream s;
  s << "Of the " << abrupt << " abrupt fault kinds, " << count_of(all_met) << (all_met.size() == 1 ? " meets" : " meet")
    << " all three targets: the delay target is met by " << count_of(delay) << ", the isolation target by "
    << count_of(isolation) << ", the excursion target by " << count_of(excursion) << ". ";
  if (incipient)
    s << "Of the " << incipient << " incipient kinds, " << count_of(doubling) << (doubling.size() == 1 ? " is" : " are")
      << " detected before the tracking error doubles. ";
  s << (every ? "Every target holds on this small campaign."
              : "The diagnosis does not meet its targets on this campaign yet; per target:");
  return s.str();
}

}  // namespace

std::string fault_campaign_section(const FaultCampaign& r, const std::vector<Claim>& claims) {
  const Campaign& c = r.campaign;
  const auto groups = campaign_detail::fault_groups(c, r.rows, false);
  const auto healthy = campaign_detail::healthy_time(r.rows);
  const auto all = healthy.find("all");
  const campaign_detail::Healthy h = all == healthy.end() ? campaign_detail::Healthy{} : all->second;
  const double hours = (h.healthy_s + h.pre_onset_s) / 3600.0;
  const std::size_t alarms = h.alarms + h.early;
  std::ostringstream md;
  md << "## Fault diagnosis on the PAM rig (not in the paper)\n\n"
     << "A small fault campaign (`pamctl campaign`, docs/campaigns.md \"Fault campaigns\"; the diagnosis: "
        "docs/fault-diagnosis.md) of "
     << r.rows.size() << " runs: " << groups.size() << " fault kinds and healthy runs, each under "
     << markdown_text(listed(c.controllers)) << " in " << c.samples
     << " draws of the sensing noise and the onset, the fault diagnosis on and acting. It is the first " << c.samples
     << " samples of `scenarios/campaigns/faults-small.yaml`, whose file is fault_campaign.yaml here; its rows are "
        "fault_campaign.csv, the table below fault_campaign_faults.csv (over all controllers and per controller) and "
        "the false alarms fault_campaign_false_alarms.csv. The full campaign (3 magnitudes, 5 controllers, 60 draws) "
        "is `pamctl campaign scenarios/campaigns/faults.yaml`.\n\n"
     << "Per fault kind over every controller and draw: detected = the first alarm at or after the onset (the delay "
        "from the onset; an alarm before the onset is a false alarm), isolation correct = of the detected runs, the "
        "share that named the fault's component and joint, excursion = beyond the joint's pre-fault tracking "
        "envelope until the safe state, then from where the safe state found it.\n\n"
     << fault_table(c, r.rows) << "\n"
     << "False alarms: " << alarms << " in " << fmt(hours) << " h of healthy time (" << h.runs
     << " healthy runs whole and " << h.fault_runs << " fault runs up to their onset), "
     << fmt(hours > 0 ? static_cast<double>(alarms) / hours : 0.0) << " per hour.\n\n"
     << "The targets: for every abrupt fault kind detection delay p95 ≤ " << fmt(kFaultDelayP95Ms)
     << " ms with no run missed, isolation correct in ≥ " << fmt(100 * kFaultIsolationShare)
     << " % of the detected runs, excursion p95 ≤ " << fmt(kFaultExcursionP95Rad)
     << " rad; the incipient kinds (a gain drift, a growing leak) detected before the tracking error doubles its "
        "envelope; no false alarm. "
     << summary_sentences(r, claims) << "\n\n";
  for (const auto& cl : claims) md << "- " << markdown_text(cl.claim + ": " + cl.verdict) << "\n";
  md << "\n";
  return md.str();
}

}  // namespace pamctl::reproduce_detail
