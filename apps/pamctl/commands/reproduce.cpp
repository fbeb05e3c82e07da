/// @file reproduce.cpp
/// `pamctl reproduce`: the paper's whole simulation study (study/reproduce.hpp): figures, Table 2,
/// claims, the noise-robustness study, the robustness and fault campaigns, and the report.

#include "pamctl/study/reproduce.hpp"

#include <chrono>
#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/study/progress.hpp"

namespace pamctl::cli {

namespace {

struct ReproduceArgs {
  std::string out;
  bool quiet = false;
  ReproduceOptions options;
};

/// Table 2 and the claims with their verdicts (the paper study).
void print_paper(const ReproduceResult& r) {
  std::printf("Table 2 (paper-steps), measured:\n%s\n", table2_markdown(r.steps).c_str());
  std::printf("Claims:\n");
  for (const auto* list : {&r.claims, &r.rig_claims})
    for (const auto& c : *list)
      std::printf("  [%s] %s\n      %s\n      verdict: %s (window: %s)\n", c.mark.c_str(), c.claim.c_str(),
                  c.evidence.c_str(), c.verdict.c_str(), c.window.c_str());
  if (!r.fault_claims.empty()) std::printf("Fault diagnosis against its targets:\n");
  for (const auto& c : r.fault_claims)
    std::printf("  [%s] %s\n      verdict: %s\n", c.mark.c_str(), c.claim.c_str(), c.verdict.c_str());
}

int reproduce(const ReproduceArgs& a) {
  const std::filesystem::path dir = output_dir(a.out, std::filesystem::path("results/reproduce"));
  Progress progress = Progress::for_stderr(a.quiet);
  ReproduceOptions opt = a.options;
  opt.progress = &progress;
  const auto wall0 = std::chrono::steady_clock::now();
  const ReproduceResult r = pamctl::reproduce(dir, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (opt.paper) print_paper(r);
  if (r.noise)
    std::printf("%snoise robustness: %.3f s (%zu runs on %u threads; noise_robustness.csv)\n", opt.paper ? "\n" : "",
                r.noise->wall_s, r.noise->runs.size(), r.noise->threads);
  if (r.campaign_runs)
    std::printf("robustness campaign: %.3f s (%zu runs; robustness_campaign.csv, robustness_campaign.md)\n",
                r.campaign_s, r.campaign_runs);
  if (!r.fault_rows.empty())
    std::printf("fault campaign: %.3f s (%zu runs; fault_campaign_faults.csv, fault_campaign.md)\n", r.fault_s,
                r.fault_rows.size());
  if (opt.paper)
    std::printf(
        "\nreproduction: %.3f s paper study (simulations, metrics, data), %.3f s figures (drawn alongside the rig "
        "studies), %.3f s total\n",
        r.compute_s, r.figures_s, wall);
  else
    std::printf("%.3f s figures, %.3f s total\n", r.figures_s, wall);
  std::printf("report: %s and %s (%zu files)\n", (dir / "report.md").c_str(), (dir / "report.html").c_str(),
              r.files.size());
  return kExitOk;
}

}  // namespace

Command add_reproduce(CLI::App& app) {
  auto a = std::make_shared<ReproduceArgs>();
  auto& o = a->options;
  auto* sub = app.add_subcommand("reproduce", "the paper's whole simulation study: figures, Table 2, claims, report");
  sub->footer(exit_footer(kKeepsNothing));
  add_output_options(*sub, "results/reproduce", a->out, o.force, a->quiet);
  add_off_flag(*sub, "--no-figures", o.figures, "skip figure rendering");
  sub->add_flag_callback(
      "--no-campaign", [&o] { o.campaign_samples = 0; },
      "skip the robustness campaign on the PAM rig (its report section)");
  sub->add_flag_callback(
      "--no-faults", [&o] { o.fault_samples = 0; },
      "skip the fault campaign on the PAM rig (its report section \"Fault diagnosis\")");
  auto* no_noise =
      add_off_flag(*sub, "--no-noise", o.noise_robustness, "skip the noise-robustness study on the PAM rig");
  add_off_flag(*sub, "--noise-only", o.paper,
               "run only the noise-robustness study (its CSV, table, figure and a report of it)")
      ->excludes(no_noise);
  return {sub, [a] { return reproduce(*a); }};
}

}  // namespace pamctl::cli
