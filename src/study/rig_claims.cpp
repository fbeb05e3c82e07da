/// @file rig_claims.cpp
/// The paper's claims that have a meaning on the PAM rig model, judged from the noise study and
/// the robustness campaign of the same reproduction (evaluate_rig_claims, study/reproduce.hpp),
/// one function per claim; the paper's own study's claims are in claims.cpp.

#include <algorithm>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "claim_text.hpp"
#include "pamctl/study/reproduce.hpp"

namespace pamctl {

using namespace claim_text;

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

std::string both(const std::string& a, const std::string& b) { return a.empty() ? b : b.empty() ? a : a + "; " + b; }

/// What every rig claim reads: the noise study's runs, the campaign's statistics and the wording
/// of their windows.
struct RigContext {
  NoiseView nv;
  const NoiseRobustnessResult* noise;
  bool have_noise;
  const CampaignStats* cs_ea;
  std::size_t k0, kmax;
  std::string noise_win, camp_win, sigma0, sigmax;
  std::vector<std::pair<const char*, const char*>> rivals;
  const char* ref_names[2];
  const std::vector<CampaignRow>& rows;
  const std::vector<CampaignStats>& stats;
  double tolerance;

  // The claims, one each (in the order of evaluate_rig_claims).
  [[nodiscard]] Claim band_claim() const;
  [[nodiscard]] Claim precision_claim() const;
  [[nodiscard]] Claim chattering_claim() const;
  [[nodiscard]] Claim robustness_claim() const;
  [[nodiscard]] Claim rules_claim() const;
  [[nodiscard]] Claim time_cost_claim() const;
};

/// The ±0.005 rad band, on the PAM rig.
Claim RigContext::band_claim() const {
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
  return c;
}

/// Precision against SMC and FSMC, on the PAM rig.
Claim RigContext::precision_claim() const {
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
  return c;
}

/// Chattering, on the PAM rig.
Claim RigContext::chattering_claim() const {
  Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated'), on the PAM rig", "", "", "", ""};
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
  return c;
}

/// Robustness, on the PAM rig.
Claim RigContext::robustness_claim() const {
  Claim c{"EAFSMC has better robustness than SMC and FSMC (abstract; Table 2), on the PAM rig", "", "", "", ""};
  c.window = both(camp_win + (cs_ea ? ", tolerance ±" + fmt(tolerance) + " rad" : ""), noise_win);
  Parts p;
  if (cs_ea) {
    std::string ev = "campaign, worst-joint max |e| within ±" + fmt(tolerance) + " rad: EAFSMC " + pct1(share(*cs_ea)) +
                     " of " + std::to_string(cs_ea->runs) + " rigs (p95 max |e| " + fmt(cs_ea->quantiles[1][2]) +
                     " rad, " + std::to_string(cs_ea->ok) + " completed)";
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
      ev += std::string(", ") + name + " " + (gb ? fmt(*gb) : std::string("–")) + " (" + std::to_string(okb) + " of " +
            std::to_string(nb) + ")";
      if (ga && gb)
        p.add(*ga < *gb && oka >= okb, std::string("against ") + name + " under sensor noise (RMSE growth " + fmt(*ga) +
                                           " vs " + fmt(*gb) + ")");
      else if (nv.ci(id) >= 0)
        p.add(oka > okb, std::string("against ") + name + " under sensor noise (runs completed)");
    }
    c.evidence = both(c.evidence, ev);
  }
  p.judge(c);
  return c;
}

/// Rule counts, on the PAM rig.
Claim RigContext::rules_claim() const {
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
  return c;
}

/// Time cost, on the PAM rig. A controller's runs are measured while the machine's speed drifts
/// (a shared VM, the other core busy with another run or gnuplot), so the verdict rests on the
/// ratios of runs taken side by side: the noise study runs every controller of a (reference, σ)
/// cell one after the other (noise_robustness.cpp), and EAFSMC is judged cheaper than a
/// comparator when the median over the cells of its step / the comparator's is below 1. (The
/// medians over all runs, the evidence, flipped from one reproduce run to the next at a 10 %
/// difference.)
Claim RigContext::time_cost_claim() const {
  Claim c{"EAFSMC has a lower ('medium') time cost than the comparators ('high') (Table 2), on the PAM rig", "", "", "",
          ""};
  c.window =
      "noise study: median controller update of every run; the verdict from the runs of each (reference, σ) cell, "
      "taken one after the other";
  Parts p;
  const auto median = [](std::vector<double> v) -> std::optional<double> {
    if (v.empty()) return std::nullopt;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  // Controller a's step in every (reference, σ) cell where it completed ...
  const auto steps = [&](const std::string& a) {
    std::vector<double> v;
    for (std::size_t ref = 0; noise && ref < noise->references.size(); ++ref)
      for (std::size_t k = 0; k < noise->sigma_counts.size(); ++k)
        if (const NoiseRun* r = nv.run(a, ref, k)) v.push_back(r->step_ns);
    return v;
  };
  // ... and a's step / b's in every cell where both completed with a timing.
  const auto ratios = [&](const std::string& a, const std::string& b) {
    std::vector<double> v;
    for (std::size_t ref = 0; noise && ref < noise->references.size(); ++ref)
      for (std::size_t k = 0; k < noise->sigma_counts.size(); ++k) {
        const NoiseRun *ra = nv.run(a, ref, k), *rb = nv.run(b, ref, k);
        if (ra && rb && ra->step_ns > 0 && rb->step_ns > 0) v.push_back(ra->step_ns / rb->step_ns);
      }
    return v;
  };
  if (have_noise)
    if (const auto a = median(steps("eafsmc"))) {
      c.evidence = "median controller step on the rig: EAFSMC " + fmt(*a) + " ns";
      for (const std::string id : {"fsmc", "sofsmc", "asofsmc", "fcmac-smc", "smc"})
        if (const auto b = median(steps(id))) {
          c.evidence += "; " + id + " " + fmt(*b) + " ns";
          if (id == "smc") continue;
          const std::vector<double> r = ratios("eafsmc", id);
          if (const auto q = median(r))
            p.add(*q < 1.0, "against " + id + " (" + vs(*a, *b) + " ns; EAFSMC / " + id + " " + fmt(*q) +
                                " side by side, the median of " + std::to_string(r.size()) + " cells)");
        }
    }
  p.judge(c);
  return c;
}

}  // namespace

std::vector<Claim> evaluate_rig_claims(const NoiseRobustnessResult* noise, const std::vector<CampaignRow>& rows,
                                       const std::vector<CampaignStats>& stats, double tolerance) {
  if (noise && (noise->sigma_counts.empty() || noise->references.empty())) noise = nullptr;  // nothing measured
  const NoiseView nv{noise};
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
  const RigContext x{nv,
                     noise,
                     noise && nv.ci("eafsmc") >= 0,
                     cs_ea,
                     k0,
                     kmax,
                     noise_win,
                     camp_win,
                     noise ? "σ = " + fmt(noise->sigma_counts[k0]) + " counts" : "",
                     noise ? "σ = " + fmt(noise->sigma_counts[kmax]) + " counts" : "",
                     {{"smc", "SMC"}, {"fsmc", "FSMC"}},
                     {"steps", "sinusoid"},
                     rows,
                     stats,
                     tolerance};
  std::vector<Claim> out{x.band_claim(),       x.precision_claim(), x.chattering_claim(),
                         x.robustness_claim(), x.rules_claim(),     x.time_cost_claim()};
  for (auto& c : out)
    if (c.evidence.empty()) {
      c.evidence = "not measured (the noise study or the campaign was not run)";
      c.mark = kClaimNotJudged;
      c.verdict = claim_verdict(kClaimNotJudged, "");
    }
  return out;
}

}  // namespace pamctl
