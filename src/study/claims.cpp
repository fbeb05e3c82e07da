/// @file claims.cpp
/// The paper's statements checked against the measured Table 2 rows (evaluate_claims,
/// study/reproduce.hpp), one function per claim. Each claim cites the figure, table or equation it
/// comes from; the evidence is the measured numbers, the window says over which reference and time
/// they were taken, the verdict (a mark, then what holds where) follows from them. The same claims
/// on the PAM rig model are in rig_claims.cpp; the wording helpers both use in claim_text.hpp.

#include <algorithm>
#include <string>
#include <vector>

#include "claim_text.hpp"
#include "pamctl/study/reproduce.hpp"

namespace pamctl {

using namespace claim_text;

std::string claim_verdict(const std::string& mark, const std::string& what) {
  const std::string head = mark == kClaimConfirmed ? std::string(kClaimConfirmed) + " confirmed"
                           : mark == kClaimPartly  ? std::string(kClaimPartly)
                           : mark == kClaimRefuted ? std::string(kClaimRefuted) + " not confirmed"
                                                   : std::string(kClaimNotJudged) + " not judged (no data)";
  return what.empty() ? head : head + ": " + what;
}

namespace {

const Table2Row* find(const std::vector<Table2Row>& rows, const std::string& label) {
  for (const auto& r : rows)
    if (r.label == label && r.status == "ok") return &r;
  return nullptr;
}

/// The Table 2 rows the claims compare (null: the run is missing or did not complete).
struct PaperRows {
  const Table2Row *ea, *eap, *smc, *aso, *aso_all, *fsmc, *fcmac;  // paper-steps
  const Table2Row *e_ea, *e_smc, *e_fsmc, *e_aso;                  // paper-ellipse
};

/// EAFSMC tracking errors stay within ±0.005 rad (Figures 9, 11).
Claim within_band_claim(const PaperRows& t) {
  const double band = 0.005;  // rad
  const Table2Row *ea = t.ea, *eap = t.eap, *e_ea = t.e_ea;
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
  return c;
}

/// EAFSMC removes chattering (Figures 10, 12).
Claim chattering_claim(const PaperRows& t) {
  const Table2Row *ea = t.ea, *smc = t.smc, *e_ea = t.e_ea, *e_smc = t.e_smc;
  Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated')", "", "", "", ""};
  Parts p;
  if (ea && smc) {
    const double ratio = worst(ea->tv) / std::max(1e-300, worst(smc->tv));
    c.window = "paper-steps, metrics window";
    c.evidence = "paper-steps: TV(τ) EAFSMC " + pair(ea->tv) + " N m vs SMC (Φ = 0.05) " + pair(smc->tv) + " (ratio " +
                 fmt(ratio) + "); HFR " + format_share(worst(ea->hfr)) + " vs " + format_share(worst(smc->hfr));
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
  return c;
}

/// EAFSMC needs fewer fuzzy rules (Table 2).
Claim rules_claim(const PaperRows& t) {
  const Table2Row *ea = t.ea, *aso = t.aso, *aso_all = t.aso_all, *fcmac = t.fcmac;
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
          "against ASOFSMC on (e, ė) of all joints (Table 2's m k²ᵐ: " + std::to_string(ea->rules_per_joint) + " vs " +
              std::to_string(aso_all->rules_per_joint) + " per joint)");
    p.add(ea->rules_per_joint < aso->rules_per_joint, "against ASOFSMC on (s, ṡ) per joint (" +
                                                          std::to_string(ea->rules_per_joint) + " vs " +
                                                          std::to_string(aso->rules_per_joint) + ")");
  }
  p.judge(c);
  return c;
}

/// EAFSMC has a lower time cost (Table 2).
Claim time_cost_claim(const PaperRows& t) {
  const Table2Row *ea = t.ea, *smc = t.smc, *aso = t.aso, *aso_all = t.aso_all, *fsmc = t.fsmc, *fcmac = t.fcmac;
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
  return c;
}

/// EAFSMC is more precise than SMC and FSMC on the ellipse (Figure 13).
Claim ellipse_precision_claim(const PaperRows& t) {
  const Table2Row *ea = t.ea, *smc = t.smc, *fsmc = t.fsmc, *e_ea = t.e_ea, *e_smc = t.e_smc, *e_fsmc = t.e_fsmc,
                  *e_aso = t.e_aso;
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
  return c;
}

/// The printed adaptation law with the printed gains is stable (eq 36-40).
Claim literal_stability_claim(const RunOutcome& literal) {
  Claim c{"The printed adaptation law (eq 31) with the printed gains is stable (Lyapunov proof, eq 36-40)", "", "", "",
          ""};
  c.window = "paper-steps, the whole run";
  c.evidence = literal.sim.aborted ? "paper-literal run: " + literal.sim.abort_reason
                                   : "paper-literal run completed without divergence";
  c.mark = literal.sim.aborted ? kClaimRefuted : kClaimConfirmed;
  c.verdict = claim_verdict(c.mark, literal.sim.aborted ? "the printed law diverges (errata E3, E4 applied)" : "");
  return c;
}

/// V_j of eq 38 decreases along the closed loop (eq 40).
Claim lyapunov_claim(const RunOutcome& eafsmc_steps) {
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
  return c;
}

}  // namespace

std::vector<Claim> evaluate_claims(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse,
                                   const RunOutcome& literal, const RunOutcome& eafsmc_steps) {
  const PaperRows t{find(steps, "eafsmc"),      find(steps, "eafsmc-printed-gains"),
                    find(steps, "smc"),         find(steps, "asofsmc"),
                    find(steps, "asofsmc-all"), find(steps, "fsmc"),
                    find(steps, "fcmac-smc"),   find(ellipse, "eafsmc"),
                    find(ellipse, "smc"),       find(ellipse, "fsmc"),
                    find(ellipse, "asofsmc")};
  return {within_band_claim(t),        chattering_claim(t),        rules_claim(t),
          time_cost_claim(t),          ellipse_precision_claim(t), literal_stability_claim(literal),
          lyapunov_claim(eafsmc_steps)};
}

}  // namespace pamctl
