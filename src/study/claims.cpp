/// @file claims.cpp
/// The paper's statements checked against the measured Table 2 rows (evaluate_claims,
/// study/reproduce.hpp): each claim cites the figure, table or equation it comes from, the
/// evidence is the measured numbers, the verdict follows from them.

#include <algorithm>
#include <cstdio>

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
}  // namespace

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
  {
    Claim c{"EAFSMC tracking errors stay within ±0.005 rad (Figures 9, 11)", "", ""};
    if (ea) {
      const double w = worst(ea->max_e_after5);
      c.evidence = "tuned EAFSMC, paper-steps: max |e| for t ≥ 5 s = " + fmt(ea->max_e_after5[0]) + " / " +
                   fmt(ea->max_e_after5[1]) + " rad";
      if (eap) c.evidence += "; with the printed gains (corrected laws): " + fmt(worst(eap->max_e_after5)) + " rad";
      c.verdict = w <= 0.005 ? (eap && worst(eap->max_e_after5) > 0.005 ? "partly (tuned gains only)" : "confirmed")
                             : "not confirmed";
    } else {
      c.evidence = "EAFSMC run aborted";
      c.verdict = "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated')", "", ""};
    if (ea && smc) {
      const double ratio = worst(ea->tv) / std::max(1e-300, worst(smc->tv));
      c.evidence = "TV(τ) EAFSMC " + fmt(ea->tv[0]) + " / " + fmt(ea->tv[1]) + " N m vs SMC (Φ = 0.05) " +
                   fmt(smc->tv[0]) + " / " + fmt(smc->tv[1]) + " (ratio " + fmt(ratio) + "); HFR " +
                   format_share(worst(ea->hfr)) + " vs " + format_share(worst(smc->hfr));
      c.verdict = ratio < 0.01 && worst(ea->hfr) < 0.5 * worst(smc->hfr) ? "confirmed" : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC needs fewer fuzzy rules: (m+1)k^m + k against m k^(2m) (Table 2)", "", ""};
    if (ea && aso_all && aso) {
      c.evidence = "rules per joint, counted from the objects: EAFSMC " + std::to_string(ea->rules_per_joint) +
                   "; ASOFSMC with (e, ė) of all joints " + std::to_string(aso_all->rules_per_joint) + " (total " +
                   std::to_string(aso_all->rules_total) + " = m k^(2m)); ASOFSMC with (s, ṡ) per joint " +
                   std::to_string(aso->rules_per_joint);
      if (fcmac) c.evidence += "; fuzzy-CMAC cells per joint " + std::to_string(fcmac->rules_per_joint);
      const bool vs_all = ea->rules_per_joint < aso_all->rules_per_joint;
      const bool vs_sds = ea->rules_per_joint < aso->rules_per_joint;
      c.verdict = vs_all && vs_sds ? "confirmed"
                  : vs_all         ? "partly (true against the all-joint input set only)"
                                   : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC has a lower ('medium') time cost than the comparators ('high') (Table 2)", "", ""};
    if (ea) {
      c.evidence = "median controller step: EAFSMC " + fmt(ea->step_ns) + " ns";
      bool faster_all = true, faster_any = false;
      for (const Table2Row* r : {aso_all, aso, fsmc, fcmac}) {
        if (!r) continue;
        c.evidence += "; " + r->label + " " + fmt(r->step_ns) + " ns";
        faster_all = faster_all && ea->step_ns < r->step_ns;
        faster_any = faster_any || ea->step_ns < r->step_ns;
      }
      if (smc) c.evidence += "; SMC " + fmt(smc->step_ns) + " ns";
      c.verdict = faster_all ? "confirmed" : faster_any ? "partly" : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC is more precise than SMC and FSMC on the ellipse (Figure 13; Table 2 'high')", "", ""};
    const Table2Row* e_ea = find(ellipse, "eafsmc");
    const Table2Row* e_smc = find(ellipse, "smc");
    const Table2Row* e_aso = find(ellipse, "asofsmc");
    if (e_ea && e_smc && e_aso) {
      c.evidence = "ellipse RMSE j1 / j2: EAFSMC " + fmt(e_ea->rmse[0]) + " / " + fmt(e_ea->rmse[1]) + ", SMC " +
                   fmt(e_smc->rmse[0]) + " / " + fmt(e_smc->rmse[1]) + ", ASOFSMC " + fmt(e_aso->rmse[0]) + " / " +
                   fmt(e_aso->rmse[1]) + " rad";
      const bool b_smc = worst(e_ea->rmse) < worst(e_smc->rmse), b_aso = worst(e_ea->rmse) < worst(e_aso->rmse);
      c.verdict = b_smc && b_aso ? "confirmed" : (b_smc || b_aso) ? "partly" : "not confirmed";
    }
    if (ea && smc && aso)
      c.evidence += "; paper-steps RMSE (worst joint): EAFSMC " + fmt(worst(ea->rmse)) + ", SMC " +
                    fmt(worst(smc->rmse)) + ", ASOFSMC " + fmt(worst(aso->rmse));
    out.push_back(c);
  }
  {
    Claim c{"The printed adaptation law (eq 31) with the printed gains is stable (Lyapunov proof, eq 36-40)", "", ""};
    c.evidence = literal.sim.aborted ? "paper-literal run: " + literal.sim.abort_reason
                                     : "paper-literal run completed without divergence";
    c.verdict = literal.sim.aborted ? "not confirmed (errata E3, E4 applied)" : "confirmed";
    out.push_back(c);
  }
  {
    Claim c{"V_j of eq 38 decreases along the closed loop (eq 40)", "", ""};
    if (eafsmc_steps.lyapunov.available) {
      const auto& L = eafsmc_steps.lyapunov;
      c.evidence = "tuned EAFSMC, θ* = final θ: V_j increases on " + pct(L.increase_fraction[0]) + " / " +
                   pct(L.increase_fraction[1]) + " of samples, with |s_j| > " + fmt(L.s_bound) + " rad/s on " +
                   pct(L.violation_fraction[0]) + " / " + pct(L.violation_fraction[1]) + "; V from " + fmt(L.V0[0]) +
                   " to " + fmt(L.Vend[0]) + " (joint 1)";
      c.verdict = worst(L.violation_fraction) < 0.01   ? "confirmed (outside a boundary layer)"
                  : worst(L.violation_fraction) < 0.05 ? "partly"
                                                       : "not confirmed";
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace pamctl
