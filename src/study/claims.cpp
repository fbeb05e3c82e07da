/// @file claims.cpp
/// The paper's statements checked against the measured Table 2 rows (evaluate_claims,
/// study/reproduce.hpp) and again on the PAM rig model (evaluate_rig_claims: the noise study and
/// the robustness campaign of the same reproduction). Each claim cites the figure, table or
/// equation it comes from; the evidence is the measured numbers, the window says over which
/// reference and time they were taken, the verdict (a mark, then what holds where) follows from
/// them.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "pamctl/report/markdown.hpp"
#include "pamctl/study/reproduce.hpp"

namespace pamctl {

namespace {

std::string fmt(double v) { return format_number(v); }
std::string pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f %%", 100.0 * v);
  return b;
}
std::string pct1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100.0 * v);
  return b;
}
std::string win(double from, double to) { return "t ∈ [" + fmt(from) + ", " + fmt(to) + "] s"; }

const Table2Row* find(const std::vector<Table2Row>& rows, const std::string& label) {
  for (const auto& r : rows)
    if (r.label == label && r.status == "ok") return &r;
  return nullptr;
}

double worst(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}
double sum(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  return m;
}
std::string pair(const std::vector<double>& v) { return v.size() >= 2 ? fmt(v[0]) + " / " + fmt(v[1]) : fmt(worst(v)); }

/// "a vs b" with as many significant digits as it takes to tell them apart (3 to 6), or "both a".
std::string vs(double a, double b) {
  for (int d = 3; d <= 6; ++d)
    if (format_number(a, d) != format_number(b, d)) return format_number(a, d) + " vs " + format_number(b, d);
  return "both " + fmt(a);
}

/// "a / b" as "a / b× lower" wording: how many times x is below y.
std::string times(double x, double y) { return fmt(y / std::max(x, 1e-300)) + "×"; }

/// Parts of a claim: each a statement that holds or not; the mark is ✓ when all hold, ✗ when
/// none does, partly otherwise, and the verdict lists which hold and which do not.
struct Parts {
  std::vector<std::pair<bool, std::string>> list;
  void add(bool ok, std::string what) { list.emplace_back(ok, std::move(what)); }
  [[nodiscard]] std::string mark() const {
    std::size_t n = 0;
    for (const auto& p : list) n += p.first ? 1 : 0;
    return list.empty() || n == 0 ? kClaimRefuted : n == list.size() ? kClaimConfirmed : kClaimPartly;
  }
  [[nodiscard]] std::string text() const {
    std::string yes, no;
    for (const auto& [ok, w] : list) (ok ? yes : no) += ((ok ? yes : no).empty() ? "" : "; ") + w;
    if (no.empty()) return yes;
    if (yes.empty()) return no;
    return "holds: " + yes + ". Does not hold: " + no;
  }
  void judge(Claim& c) const {
    c.mark = mark();
    c.verdict = claim_verdict(c.mark, text());
  }
};

}  // namespace

std::string claim_verdict(const std::string& mark, const std::string& what) {
  const std::string head = mark == kClaimConfirmed ? std::string(kClaimConfirmed) + " confirmed"
                           : mark == kClaimPartly  ? std::string(kClaimPartly)
                           : mark == kClaimRefuted ? std::string(kClaimRefuted) + " not confirmed"
                                                   : std::string(kClaimNotJudged) + " not judged (no data)";
  return what.empty() ? head : head + ": " + what;
}

std::vector<Claim> evaluate_claims(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse,
                                   const RunOutcome& literal, const RunOutcome& eafsmc_steps) {
  std::vector<Claim> out;
  const Table2Row* ea = find(steps, "eafsmc");
  const Table2Row* eap = find(steps, "eafsmc-printed-gains");
  const Table2Row* smc = find(steps, "smc");
  const Table2Row* aso = find(steps, "asofsmc");
  const Table2Row* aso_all = find(steps, "asofsmc-all");
  const Table2Row* fsmc = find(steps, "fsmc");
  const Table2Row* fcmac = find(steps, "fcmac-smc");
  const Table2Row* e_ea = find(ellipse, "eafsmc");
  const Table2Row* e_smc = find(ellipse, "smc");
  const Table2Row* e_fsmc = find(ellipse, "fsmc");
  const Table2Row* e_aso = find(ellipse, "asofsmc");
  const double band = 0.005;
  {
    Claim c{"EAFSMC tracking errors stay within ±0.005 rad (Figures 9, 11)", "", "", "", ""};
    Parts p;
    if (ea) {
      c.window = "paper-steps t ≥ " + fmt(ea->late_from) + " s (after the transient)";
      c.evidence =
          "tuned EAFSMC, paper-steps: max |e| for t ≥ " + fmt(ea->late_from) + " s = " + pair(ea->max_e_late) + " rad";
      p.add(worst(ea->max_e_late) <= band, "tuned gains on paper-steps (" + fmt(worst(ea->max_e_late)) + " rad)");
      if (eap) {
        c.evidence += "; with the printed gains (corrected laws): " + fmt(worst(eap->max_e_late)) + " rad";
        p.add(worst(eap->max_e_late) <= band, "printed gains on paper-steps (" + fmt(worst(eap->max_e_late)) + " rad)");
      }
    } else {
      c.evidence = "EAFSMC run aborted";
    }
    if (e_ea) {
      c.window += "; paper-ellipse t ≥ 5 s and its last lap t ≥ " + fmt(e_ea->late_from) + " s";
      c.evidence += "; tuned EAFSMC, paper-ellipse: max |e| for t ≥ 5 s = " + pair(e_ea->max_e_after5) +
                    " rad, for t ≥ " + fmt(e_ea->late_from) + " s = " + pair(e_ea->max_e_late) + " rad";
      p.add(worst(e_ea->max_e_after5) <= band,
            "tuned gains on paper-ellipse from 5 s (" + fmt(worst(e_ea->max_e_after5)) + " rad)");
      p.add(worst(e_ea->max_e_late) <= band, "tuned gains on paper-ellipse's last lap, t ≥ " + fmt(e_ea->late_from) +
                                                 " s (" + fmt(worst(e_ea->max_e_late)) + " rad)");
    }
    p.judge(c);
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated')", "", "", "", ""};
    Parts p;
    if (ea && smc) {
      const double ratio = worst(ea->tv) / std::max(1e-300, worst(smc->tv));
      c.window = "paper-steps, metrics window";
      c.evidence = "paper-steps: TV(τ) EAFSMC " + pair(ea->tv) + " N m vs SMC (Φ = 0.05) " + pair(smc->tv) +
                   " (ratio " + fmt(ratio) + "); HFR " + format_share(worst(ea->hfr)) + " vs " +
                   format_share(worst(smc->hfr));
      p.add(ratio < 0.01 && worst(ea->hfr) < 0.5 * worst(smc->hfr),
            "on paper-steps (TV ratio " + fmt(ratio) + " < 0.01, HFR below half of SMC's)");
    }
    if (e_ea && e_smc) {
      const double ratio = worst(e_ea->tv) / std::max(1e-300, worst(e_smc->tv));
      const double ratio_late = worst(e_ea->tv_late) / std::max(1e-300, worst(e_smc->tv_late));
      c.window += "; paper-ellipse, metrics window and its last lap t ≥ " + fmt(e_ea->late_from) + " s";
      c.evidence += "; paper-ellipse: TV(τ) EAFSMC " + pair(e_ea->tv) + " N m vs SMC " + pair(e_smc->tv) + " (ratio " +
                    fmt(ratio) + "), HFR " + format_share(worst(e_ea->hfr)) + " vs " + format_share(worst(e_smc->hfr)) +
                    "; last lap TV " + pair(e_ea->tv_late) + " vs " + pair(e_smc->tv_late) + " (ratio " +
                    fmt(ratio_late) + ")";
      // On the ellipse SMC starts on the path and never leaves its boundary layer: it does not
      // chatter there, so the part is "no more input variation than SMC" (within 5 %).
      p.add(ratio <= 1.05, "on paper-ellipse over the whole run (EAFSMC's TV " + fmt(ratio) +
                               " × SMC's, which does not chatter there: HFR " + format_share(worst(e_smc->hfr)) +
                               "; EAFSMC oscillates early, Figure 13 (b))");
      p.add(ratio_late <= 1.05,
            "on paper-ellipse's last lap (EAFSMC's TV " + fmt(ratio_late) + " × SMC's, i.e. no more than SMC's)");
    }
    p.judge(c);
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC needs fewer fuzzy rules: (m+1)kᵐ + k against m k²ᵐ (Table 2)", "", "", "", ""};
    c.window = "structural (rules counted from the controller objects)";
    Parts p;
    if (ea && aso_all && aso) {
      c.evidence = "rules per joint, counted from the objects: EAFSMC " + std::to_string(ea->rules_per_joint) +
                   "; ASOFSMC with (e, ė) of all joints " + std::to_string(aso_all->rules_per_joint) + " (total " +
                   std::to_string(aso_all->rules_total) + " = m k²ᵐ); ASOFSMC with (s, ṡ) per joint " +
                   std::to_string(aso->rules_per_joint);
      if (fcmac) c.evidence += "; fuzzy-CMAC cells per joint " + std::to_string(fcmac->rules_per_joint);
      p.add(ea->rules_per_joint < aso_all->rules_per_joint,
            "against ASOFSMC on (e, ė) of all joints (Table 2's m k²ᵐ: " + std::to_string(ea->rules_per_joint) +
                " vs " + std::to_string(aso_all->rules_per_joint) + " per joint)");
      p.add(ea->rules_per_joint < aso->rules_per_joint, "against ASOFSMC on (s, ṡ) per joint (" +
                                                            std::to_string(ea->rules_per_joint) + " vs " +
                                                            std::to_string(aso->rules_per_joint) + ")");
    }
    p.judge(c);
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC has a lower ('medium') time cost than the comparators ('high') (Table 2)", "", "", "", ""};
    c.window = "paper-steps, median of every controller update";
    Parts p;
    if (ea) {
      c.evidence = "median controller step: EAFSMC " + fmt(ea->step_ns) + " ns";
      for (const Table2Row* r : {aso_all, aso, fsmc, fcmac}) {
        if (!r) continue;
        c.evidence += "; " + r->label + " " + fmt(r->step_ns) + " ns";
        p.add(ea->step_ns < r->step_ns,
              "against " + r->label + " (" + fmt(ea->step_ns) + " vs " + fmt(r->step_ns) + " ns)");
      }
      if (smc) c.evidence += "; SMC " + fmt(smc->step_ns) + " ns";
    }
    p.judge(c);
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC is more precise than SMC and FSMC on the ellipse (Figure 13; Table 2 'high')", "", "", "", ""};
    Parts p;
    if (e_ea && e_smc && e_fsmc) {
      const double to = e_ea->late_from;  // the last lap's start
      c.window = "paper-ellipse, the metrics window (whole run) and the last lap t ≥ " + fmt(to) + " s";
      auto rm = [](const Table2Row* r, bool late) { return late ? r->rmse_late : r->rmse; };
      c.evidence = "ellipse RMSE j1 / j2, whole run: EAFSMC " + pair(e_ea->rmse) + ", SMC " + pair(e_smc->rmse) +
                   ", FSMC " + pair(e_fsmc->rmse) + " rad; last lap: EAFSMC " + pair(e_ea->rmse_late) + ", SMC " +
                   pair(e_smc->rmse_late) + ", FSMC " + pair(e_fsmc->rmse_late) + " rad";
      if (e_aso)
        c.evidence += "; ASOFSMC (Figure 13's FSMC-family curve) " + pair(e_aso->rmse) + " / last lap " +
                      pair(e_aso->rmse_late) + " rad";
      for (const bool late : {false, true})
        for (const auto& [who, r] : {std::pair<const char*, const Table2Row*>{"SMC", e_smc}, {"FSMC", e_fsmc}}) {
          const double a = worst(rm(e_ea, late)), b = worst(rm(r, late));
          p.add(a < b, std::string("against ") + who + (late ? " on the last lap" : " over the whole run") + " (" +
                           fmt(a) + " vs " + fmt(b) + " rad, " +
                           (a < b ? times(a, b) + " lower" : times(b, a) + " higher") + ")");
        }
    }
    if (ea && smc && fsmc)
      c.evidence += "; paper-steps RMSE (worst joint): EAFSMC " + fmt(worst(ea->rmse)) + ", SMC " +
                    fmt(worst(smc->rmse)) + ", FSMC " + fmt(worst(fsmc->rmse));
    p.judge(c);
    out.push_back(c);
  }
  {
    Claim c{"The printed adaptation law (eq 31) with the printed gains is stable (Lyapunov proof, eq 36-40)", "", "",
            "", ""};
    c.window = "paper-steps, the whole run";
    c.evidence = literal.sim.aborted ? "paper-literal run: " + literal.sim.abort_reason
                                     : "paper-literal run completed without divergence";
    c.mark = literal.sim.aborted ? kClaimRefuted : kClaimConfirmed;
    c.verdict = claim_verdict(c.mark, literal.sim.aborted ? "the printed law diverges (errata E3, E4 applied)" : "");
    out.push_back(c);
  }
  {
    Claim c{"V_j of eq 38 decreases along the closed loop (eq 40)", "", "", "", ""};
    c.window = "paper-steps, every sample";
    if (eafsmc_steps.lyapunov.available) {
      const auto& L = eafsmc_steps.lyapunov;
      c.evidence = "tuned EAFSMC, θ* = final θ: V_j increases on " + pct(L.increase_fraction[0]) + " / " +
                   pct(L.increase_fraction[1]) + " of samples, with |s_j| > " + fmt(L.s_bound) + " rad/s on " +
                   pct(L.violation_fraction[0]) + " / " + pct(L.violation_fraction[1]) + "; V from " + fmt(L.V0[0]) +
                   " to " + fmt(L.Vend[0]) + " (joint 1)";
      const double v = worst(L.violation_fraction);
      c.mark = v < 0.01 ? kClaimConfirmed : v < 0.05 ? kClaimPartly : kClaimRefuted;
      const std::string layer = "the boundary layer |s_j| ≤ " + fmt(L.s_bound) + " rad/s";
      c.verdict = claim_verdict(c.mark, v < 0.01   ? "V_j does not rise outside " + layer
                                        : v < 0.05 ? "holds: V_j does not rise outside " + layer + " on " + pct(1 - v) +
                                                         " of samples. Does not hold: it rises there on " + pct(v)
                                                   : "V_j rises outside " + layer + " on " + pct(v) + " of samples");
    } else {
      c.mark = kClaimRefuted;
      c.verdict = claim_verdict(c.mark, "no Lyapunov check available");
    }
    out.push_back(c);
  }
  return out;
}

// ---- the claims on the PAM rig ---------------------------------------------------------------

namespace {

/// The noise study's completed runs of one controller and reference, by noise level.
struct NoiseView {
  const NoiseRobustnessResult* r = nullptr;
  [[nodiscard]] std::ptrdiff_t ci(const std::string& c) const {
    if (!r) return -1;
    const auto it = std::find(r->controllers.begin(), r->controllers.end(), c);
    return it == r->controllers.end() ? -1 : it - r->controllers.begin();
  }
  [[nodiscard]] const NoiseRun* run(const std::string& c, std::size_t ref, std::size_t k) const {
    const auto i = ci(c);
    if (!r || i < 0 || ref >= r->references.size() || k >= r->sigma_counts.size()) return nullptr;
    const NoiseRun& x = r->at(static_cast<std::size_t>(i), ref, k);
    return x.status == "ok" ? &x : nullptr;
  }
};

const CampaignStats* stat_of(const std::vector<CampaignStats>& s, const std::string& c) {
  for (const auto& x : s)
    if (x.controller == c && x.grid == 0) return &x;
  return nullptr;
}

/// The share of a controller's campaign runs with metrics whose worst-joint max |e| ≤ band.
std::pair<std::size_t, std::size_t> within_band(const std::vector<CampaignRow>& rows, const std::string& c,
                                                double band) {
  std::size_t n = 0, in = 0;
  for (const auto& r : rows)
    if (r.controller == c) {
      ++n;
      if (r.has_metrics() && worst(r.max_abs_e) <= band) ++in;
    }
  return {in, n};
}

double share(const CampaignStats& s) {
  return s.runs ? static_cast<double>(s.within) / static_cast<double>(s.runs) : 0;
}

}  // namespace

std::vector<Claim> evaluate_rig_claims(const NoiseRobustnessResult* noise, const std::vector<CampaignRow>& rows,
                                       const std::vector<CampaignStats>& stats, double tolerance) {
  std::vector<Claim> out;
  if (noise && (noise->sigma_counts.empty() || noise->references.empty())) noise = nullptr;  // nothing measured
  const NoiseView nv{noise};
  const bool have_noise = noise && nv.ci("eafsmc") >= 0;
  const CampaignStats* cs_ea = stat_of(stats, "eafsmc");
  const std::size_t k0 = 0, kmax = noise ? noise->sigma_counts.size() - 1 : 0;
  const std::string noise_win =
      noise ? "noise study: steps " + win(noise->steps_metrics_from, noise->steps_metrics_to) + ", sinusoid " +
                  win(noise->sinusoid_metrics_from, noise->sinusoid_duration) +
                  ", σ = " + fmt(noise->sigma_counts.front()) + " to " + fmt(noise->sigma_counts.back()) + " counts"
            : "";
  const std::string camp_win =
      cs_ea ? "campaign: " + std::to_string(cs_ea->runs) + " sampled rigs, the rig scenario's metrics window" +
                  (noise ? " (" + win(noise->steps_metrics_from, noise->steps_metrics_to) + ")" : std::string())
            : "";
  auto both = [&](const std::string& a, const std::string& b) { return a.empty() ? b : b.empty() ? a : a + "; " + b; };
  const std::string sigma0 = noise ? "σ = " + fmt(noise->sigma_counts[k0]) + " counts" : "";
  const std::string sigmax = noise ? "σ = " + fmt(noise->sigma_counts[kmax]) + " counts" : "";
  const std::vector<std::pair<const char*, const char*>> rivals{{"smc", "SMC"}, {"fsmc", "FSMC"}};
  const char* ref_names[] = {"steps", "sinusoid"};

  {  // ±0.005 rad
    Claim c{"EAFSMC tracking errors stay within ±0.005 rad (Figures 9, 11), on the PAM rig", "", "", "", ""};
    c.window = both(camp_win, have_noise ? "noise study: steps " +
                                               win(noise->steps_metrics_from, noise->steps_metrics_to) + ", " + sigma0
                                         : "");
    Parts p;
    if (have_noise)
      if (const NoiseRun* r = nv.run("eafsmc", 0, k0)) {
        c.evidence = "noise study, steps, " + sigma0 + ": max |e| " + pair(r->max_abs_e) + " rad";
        p.add(worst(r->max_abs_e) <= 0.005, "on the nominal rig without noise (" + fmt(worst(r->max_abs_e)) + " rad)");
      }
    if (cs_ea) {
      const auto [in, n] = within_band(rows, "eafsmc", 0.005);
      c.evidence = both(c.evidence, "campaign: worst-joint max |e| ≤ 0.005 rad in " + std::to_string(in) + " of " +
                                        std::to_string(n) + " rigs; p50 max |e| " + fmt(cs_ea->quantiles[1][1]) +
                                        " rad, p95 " + fmt(cs_ea->quantiles[1][2]) + " rad");
      p.add(n && in == n, "on every sampled rig (" + std::to_string(in) + " of " + std::to_string(n) + ")");
    }
    p.judge(c);
    out.push_back(c);
  }
  {  // precision against SMC and FSMC
    Claim c{"EAFSMC is more precise than SMC and FSMC (Table 2 'high'), on the PAM rig", "", "", "", ""};
    c.window = both(camp_win, have_noise ? noise_win.substr(0, noise_win.find(", σ")) + ", " + sigma0 : "");
    Parts p;
    if (have_noise)
      for (std::size_t ref = 0; ref < noise->references.size() && ref < 2; ++ref) {
        const NoiseRun* a = nv.run("eafsmc", ref, k0);
        if (!a) continue;
        std::string ev = std::string("noise study, ") + ref_names[ref] + ", " + sigma0 + ": worst-joint RMSE EAFSMC " +
                         fmt(worst(a->rmse));
        for (const auto& [id, name] : rivals)
          if (const NoiseRun* b = nv.run(id, ref, k0)) {
            ev += std::string(", ") + name + " " + fmt(worst(b->rmse));
            p.add(worst(a->rmse) < worst(b->rmse), std::string("against ") + name + " on the " + ref_names[ref] + " (" +
                                                       vs(worst(a->rmse), worst(b->rmse)) + " rad)");
          }
        c.evidence = both(c.evidence, ev + " rad");
      }
    if (cs_ea) {
      std::string ev = "campaign p50 worst-joint RMSE: EAFSMC " + fmt(cs_ea->quantiles[0][1]);
      for (const auto& [id, name] : rivals)
        if (const CampaignStats* b = stat_of(stats, id)) {
          ev += std::string(", ") + name + " " + fmt(b->quantiles[0][1]);
          p.add(cs_ea->quantiles[0][1] < b->quantiles[0][1],
                std::string("against ") + name + " over the sampled rigs (p50 " +
                    vs(cs_ea->quantiles[0][1], b->quantiles[0][1]) + " rad)");
        }
      c.evidence = both(c.evidence, ev + " rad");
    }
    p.judge(c);
    out.push_back(c);
  }
  {  // chattering
    Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated'), on the PAM rig", "", "", "",
            ""};
    c.window =
        both(camp_win, have_noise ? "noise study: steps " + win(noise->steps_metrics_from, noise->steps_metrics_to) +
                                        ", " + sigma0 + " and " + sigmax
                                  : "");
    Parts p;
    if (have_noise)
      for (const std::size_t k : {k0, kmax}) {
        const NoiseRun* a = nv.run("eafsmc", 0, k);
        if (!a) continue;
        const std::string sg = "σ = " + fmt(noise->sigma_counts[k]) + " counts";
        std::string ev = "noise study, steps, " + sg + ": TV(u) summed over joints EAFSMC " + fmt(sum(a->tv));
        for (const auto& [id, name] : rivals)
          if (const NoiseRun* b = nv.run(id, 0, k)) {
            ev += std::string(", ") + name + " " + fmt(sum(b->tv));
            p.add(sum(a->tv) < sum(b->tv), std::string("below ") + name + " on the steps at " + sg + " (ratio " +
                                               fmt(sum(a->tv) / std::max(sum(b->tv), 1e-300)) + ")");
          }
        c.evidence = both(c.evidence, ev + " V");
        if (k0 == kmax) break;
      }
    if (cs_ea) {
      std::string ev = "campaign p50 TV(u) summed over joints: EAFSMC " + fmt(cs_ea->quantiles[2][1]);
      for (const auto& [id, name] : rivals)
        if (const CampaignStats* b = stat_of(stats, id)) {
          ev += std::string(", ") + name + " " + fmt(b->quantiles[2][1]);
          p.add(cs_ea->quantiles[2][1] < b->quantiles[2][1],
                std::string("below ") + name + " over the sampled rigs (p50 ratio " +
                    fmt(cs_ea->quantiles[2][1] / std::max(b->quantiles[2][1], 1e-300)) + ")");
        }
      // The lowest of the sliding-mode laws?
      std::string lowest;
      double best = 0;
      for (const auto& s : stats)
        if (s.grid == 0 && s.ok && (s.controller.find("smc") != std::string::npos || s.controller == "sta") &&
            (lowest.empty() || s.quantiles[2][1] < best)) {
          lowest = s.controller;
          best = s.quantiles[2][1];
        }
      ev += " V";
      if (!lowest.empty()) ev += "; lowest p50 TV of the sliding-mode laws: " + lowest;
      c.evidence = both(c.evidence, ev);
    }
    p.judge(c);
    out.push_back(c);
  }
  {  // robustness
    Claim c{"EAFSMC has better robustness than SMC and FSMC (abstract; Table 2), on the PAM rig", "", "", "", ""};
    c.window = both(camp_win + (cs_ea ? ", tolerance ±" + fmt(tolerance) + " rad" : ""), noise_win);
    Parts p;
    if (cs_ea) {
      std::string ev = "campaign, worst-joint max |e| within ±" + fmt(tolerance) + " rad: EAFSMC " +
                       pct1(share(*cs_ea)) + " of " + std::to_string(cs_ea->runs) + " rigs (p95 max |e| " +
                       fmt(cs_ea->quantiles[1][2]) + " rad, " + std::to_string(cs_ea->ok) + " completed)";
      for (const auto& [id, name] : rivals)
        if (const CampaignStats* b = stat_of(stats, id)) {
          ev += std::string(", ") + name + " " + pct1(share(*b)) + " (p95 " + fmt(b->quantiles[1][2]) + " rad, " +
                std::to_string(b->ok) + " completed)";
          // Better only where neither measure says worse: at least as large a share within the
          // tolerance and no heavier tail (p95 max |e|), one of them strictly.
          const bool no_worse = share(*cs_ea) >= share(*b) && cs_ea->quantiles[1][2] <= b->quantiles[1][2];
          const bool better = no_worse && (share(*cs_ea) > share(*b) || cs_ea->quantiles[1][2] < b->quantiles[1][2]);
          p.add(better, std::string("against ") + name + " over the sampled rigs (within " + pct1(share(*cs_ea)) +
                            " vs " + pct1(share(*b)) + ", p95 max |e| " + fmt(cs_ea->quantiles[1][2]) + " vs " +
                            fmt(b->quantiles[1][2]) + " rad)");
        }
      for (const char* other : {"sta", "pid"})
        if (const CampaignStats* b = stat_of(stats, other)) ev += std::string(", ") + other + " " + pct1(share(*b));
      c.evidence = ev;
    }
    if (have_noise && kmax > k0) {
      auto growth = [&](const std::string& id) -> std::optional<double> {
        const NoiseRun *a = nv.run(id, 0, k0), *b = nv.run(id, 0, kmax);
        if (!a || !b) return std::nullopt;
        return worst(b->rmse) / std::max(worst(a->rmse), 1e-300);
      };
      auto completed = [&](const std::string& id) {
        std::size_t n = 0, ok = 0;
        for (std::size_t ref = 0; ref < noise->references.size(); ++ref)
          for (std::size_t k = 0; k < noise->sigma_counts.size(); ++k, ++n) ok += nv.run(id, ref, k) ? 1 : 0;
        return std::pair{ok, n};
      };
      const auto ga = growth("eafsmc");
      const auto [oka, na] = completed("eafsmc");
      std::string ev = "noise study, steps: worst-joint RMSE at " + sigmax + " / at " + sigma0 + ": EAFSMC " +
                       (ga ? fmt(*ga) : std::string("–")) + " (" + std::to_string(oka) + " of " + std::to_string(na) +
                       " runs completed)";
      for (const auto& [id, name] : rivals) {
        const auto gb = growth(id);
        const auto [okb, nb] = completed(id);
        ev += std::string(", ") + name + " " + (gb ? fmt(*gb) : std::string("–")) + " (" + std::to_string(okb) +
              " of " + std::to_string(nb) + ")";
        if (ga && gb)
          p.add(*ga < *gb && oka >= okb, std::string("against ") + name + " under sensor noise (RMSE growth " +
                                             fmt(*ga) + " vs " + fmt(*gb) + ")");
        else if (nv.ci(id) >= 0)
          p.add(oka > okb, std::string("against ") + name + " under sensor noise (runs completed)");
      }
      c.evidence = both(c.evidence, ev);
    }
    p.judge(c);
    out.push_back(c);
  }
  {  // rules
    Claim c{"EAFSMC needs fewer fuzzy rules: (m+1)kᵐ + k against m k²ᵐ (Table 2), on the PAM rig", "", "", "", ""};
    c.window = "structural: the rig defaults' controller objects (noise study, " + sigma0 + ")";
    Parts p;
    if (have_noise)
      if (const NoiseRun* a = nv.run("eafsmc", 0, k0)) {
        c.evidence = "rules per joint with the rig defaults: EAFSMC " + std::to_string(a->rules_per_joint);
        for (const char* id : {"fsmc", "sofsmc", "asofsmc", "fcmac-smc"})
          if (const NoiseRun* b = nv.run(id, 0, k0)) {
            c.evidence += std::string(", ") + id + " " + std::to_string(b->rules_per_joint);
            if (std::string(id) != "fcmac-smc")
              p.add(a->rules_per_joint < b->rules_per_joint, std::string("against ") + id + " (" +
                                                                 std::to_string(a->rules_per_joint) + " vs " +
                                                                 std::to_string(b->rules_per_joint) + ")");
          }
        c.evidence += " (the rig study runs ASOFSMC on (s, ṡ) per joint only)";
      }
    p.judge(c);
    out.push_back(c);
  }
  {  // time cost
    Claim c{"EAFSMC has a lower ('medium') time cost than the comparators ('high') (Table 2), on the PAM rig", "", "",
            "", ""};
    c.window = "noise study: median controller update of every run, median over the runs that completed";
    Parts p;
    auto med = [&](const std::string& id) -> std::optional<double> {
      std::vector<double> v;
      for (std::size_t ref = 0; noise && ref < noise->references.size(); ++ref)
        for (std::size_t k = 0; k < noise->sigma_counts.size(); ++k)
          if (const NoiseRun* r = nv.run(id, ref, k)) v.push_back(r->step_ns);
      if (v.empty()) return std::nullopt;
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    if (have_noise)
      if (const auto a = med("eafsmc")) {
        c.evidence = "median controller step on the rig: EAFSMC " + fmt(*a) + " ns";
        for (const char* id : {"fsmc", "sofsmc", "asofsmc", "fcmac-smc", "smc"})
          if (const auto b = med(id)) {
            c.evidence += std::string("; ") + id + " " + fmt(*b) + " ns";
            if (std::string(id) != "smc") p.add(*a < *b, std::string("against ") + id + " (" + vs(*a, *b) + " ns)");
          }
      }
    p.judge(c);
    out.push_back(c);
  }
  for (auto& c : out)
    if (c.evidence.empty()) {
      c.evidence = "not measured (the noise study or the campaign was not run)";
      c.mark = kClaimNotJudged;
      c.verdict = claim_verdict(kClaimNotJudged, "");
    }
  return out;
}

}  // namespace pamctl
