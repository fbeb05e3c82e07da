/// @file campaign.cpp
/// `pamctl campaign FILE` and its `merge` (campaign.hpp).

#include "commands/campaign.hpp"

#include <cstdio>
#include <memory>
#include <tuple>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"

namespace pamctl::cli {

namespace {

/// `pamctl`'s runner: the runs on this process's threads (--threads; default every hardware thread).
int run_on_threads(const CampaignArgs& a, Progress& progress) {
  const Campaign camp = read_campaign(a);
  CampaignOptions o = campaign_options(a, camp.name);
  o.progress = &progress;
  const std::string again = "pamctl campaign " + a.file + (a.shard.empty() ? "" : " --shard " + a.shard);
  const CampaignReport r = run_campaign(camp, o, thread_executor(a.threads));
  return campaign_outcome(r, o, again);
}

CampaignRunner g_runner{"worker threads (default: every hardware thread)", run_on_threads};

int campaign(const CampaignArgs& a) {
  Progress progress = Progress::for_stderr(a.quiet);
  if (!a.merge.empty()) {
    const std::vector<std::filesystem::path> dirs(a.merge.begin(), a.merge.end());
    const CampaignOptions o = campaign_options(a, "campaign-merged");
    if (a.out.empty()) throw InputError("campaign merge: give the merged result's folder with -o");
    const CampaignReport r = merge_campaign(dirs, o);
    return campaign_outcome(r, o, "pamctl campaign merge");
  }
  return g_runner.run(a, progress);
}

/// `campaign merge SHARD... -o DIR`: its own options, bound to the campaign's.
void add_merge(CLI::App& camp, CampaignArgs& a) {
  auto* merge = camp.add_subcommand("merge", "join shard results (pamctl campaign FILE --shard I/N) into one");
  merge->footer(exit_footer(kKeepsNothing));
  merge->add_option("shards", a.merge, "the shard folders")->required();
  merge->add_option("-o,--output", a.out, "the merged result's folder")->required();
  merge->add_flag("--force", a.options.force, "replace a previous pamctl result in the output folder");
  merge->add_flag("-q,--quiet", a.quiet, "no progress lines");
  add_off_flag(*merge, "--no-plots", a.options.plots, "skip figures");
  add_off_flag(*merge, "--no-worst", a.options.worst_runs, "do not re-run each controller's worst run");
}

}  // namespace

void set_campaign_runner(const CampaignRunner& runner) { g_runner = runner; }

Campaign read_campaign(const CampaignArgs& a) {
  if (a.file.empty()) throw InputError("campaign: name the campaign file (scenarios/campaigns/*.yaml)");
  // The support check on the runs' threads (--threads; pamctl-mpi's rank 0: every hardware
  // thread, the other ranks wait asleep meanwhile): it is the serial start before the first run.
  return load_campaign(a.file, {a.threads, true});
}

CampaignOptions campaign_options(const CampaignArgs& a, const std::string& name) {
  CampaignOptions o = a.options;
  o.out = output_dir(a.out, std::filesystem::path("results") / name);
  if (!a.shard.empty()) std::tie(o.shard, o.shards) = parse_shard(a.shard, "--shard");
  return o;
}

int campaign_outcome(const CampaignReport& r, const CampaignOptions& o, const std::string& again) {
  if (!r.complete) {
    std::fprintf(stderr,
                 "\npamctl: interrupted: %zu of %zu runs done and kept in %s; continue with\n  %s -o %s --resume\n",
                 r.done, r.total, o.out.c_str(), again.c_str(), o.out.c_str());
    return kExitInterrupted;
  }
  if (r.skipped == r.total && r.done == r.total && r.total > 0 && o.resume)
    std::printf("campaign already complete in %s: nothing to run\n", o.out.c_str());
  else
    std::printf(
        "campaign: %zu runs (%zu failed in all: aborted, safe state or refused; kept in runs.csv)%s in %.1f s\n"
        "results in %s (runs.csv%s)\n",
        r.done - r.skipped, r.failed, r.skipped ? (", " + std::to_string(r.skipped) + " done before").c_str() : "",
        r.wall_s, o.out.c_str(), o.shards > 1 ? "; join the shards with pamctl campaign merge" : ", summary.md");
  // summary.md's result table, on stdout (-q silences the progress lines on stderr, not the result)
  if (!r.table.empty()) std::printf("\n%s", r.table.c_str());
  return kExitOk;
}

Command add_campaign(CLI::App& app) {
  auto a = std::make_shared<CampaignArgs>();
  auto* sub = app.add_subcommand(
      "campaign",
      "Monte Carlo robustness and parameter sweeps: many runs on every core, shards, MPI (docs/campaigns.md)");
  sub->footer(
      exit_footer("the runs done so far stay in the output folder as an interrupted result (journal.csv, "
                  "campaign.json): continue it with --resume; a second Ctrl-C keeps them too."));
  sub->add_option("campaign", a->file, "campaign YAML file (scenarios/campaigns/*.yaml)");
  sub->add_option("--threads", a->threads, g_runner.threads_help)->check(CLI::Range(1, 1024));
  sub->add_option("--shard", a->shard, "run only the runs i with i % N == I (I/N; join with merge)");
  sub->add_flag("--resume", a->options.resume, "continue an interrupted campaign in the output folder");
  add_off_flag(*sub, "--no-plots", a->options.plots, "skip figures (box plots, ECDF, the worst runs' plots)");
  add_off_flag(*sub, "--no-worst", a->options.worst_runs, "do not re-run each controller's worst run with its log");
  sub->add_flag("--mat", a->options.mat, "the worst runs' log.mat beside their log.csv (MATLAB/Simulink)");
  add_output_options(*sub, "results/<campaign name>", a->out, a->options.force, a->quiet);
  add_merge(*sub, *a);
  return with_plugin_option({sub, [a] { return campaign(*a); }});
}

}  // namespace pamctl::cli
