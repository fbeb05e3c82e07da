/// @file tune.cpp
/// `pamctl tune FILE`: automatic gain tuning over the tuning file's cases (tune/tuning.hpp,
/// docs/tuning.md); `--algorithms` lists the optimisers.

#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/tune/tuning.hpp"

namespace pamctl::cli {

namespace {

struct TuneArgs {
  std::string file, out;
  bool quiet = false, list = false;
  tune::TuneOptions options;
};

int tune_verb(const TuneArgs& a) {
  if (a.list) {
    for (const auto& [name, what] : tune::algorithms()) std::printf("%-18s %s\n", name.c_str(), what.c_str());
    return kExitOk;
  }
  if (a.file.empty()) throw InputError("tune: name the tuning file (scenarios/tuning/*.yaml)");
  const tune::Tuning t = tune::load_tuning(a.file);
  Progress progress = Progress::for_stderr(a.quiet);
  tune::TuneOptions o = a.options;
  o.out = output_dir(a.out, std::filesystem::path("results") / t.name);
  o.progress = &progress;
  const tune::TuneReport r = tune::run_tuning(t, o);
  if (!r.complete) {
    std::fprintf(stderr,
                 "\npamctl: interrupted: %zu evaluations kept in %s; continue with\n  pamctl tune %s -o %s --resume\n",
                 r.evaluations, o.out.c_str(), a.file.c_str(), o.out.c_str());
    return kExitInterrupted;
  }
  if (r.evaluations == 0 && o.resume) {
    std::printf("tuning already complete in %s: nothing to run\n", o.out.c_str());
    return kExitOk;
  }
  if (!r.found) {
    std::fprintf(stderr,
                 "pamctl: tune: none of the %zu evaluations met every constraint (%s); history.csv and summary.md "
                 "in %s say which\n",
                 r.evaluations, r.stop_reason.c_str(), o.out.c_str());
    return kExitAborted;
  }
  std::printf("%s\n", r.tables.c_str());
  std::printf(
      "tune: %zu evaluations (%zu replayed from the journal), %s, in %.1f s; best objective %.6g\n"
      "results in %s (tuned.yaml, summary.md, history.csv)\n",
      r.evaluations, r.replayed, r.stop_reason.c_str(), r.wall_s, r.best, o.out.c_str());
  return kExitOk;
}

}  // namespace

Command add_tune(CLI::App& app) {
  auto a = std::make_shared<TuneArgs>();
  auto& o = a->options;
  auto* sub =
      app.add_subcommand("tune", "automatic gain tuning: NLopt and pagmo2 optimisers over cases (docs/tuning.md)");
  sub->footer(
      exit_footer("the evaluations done so far stay in the output folder as an interrupted result (journal.csv, "
                  "tuning.json): continue it with --resume; a second Ctrl-C keeps them too."));
  sub->add_option("tuning", a->file, "tuning YAML file (scenarios/tuning/*.yaml)");
  sub->add_option("--threads", o.threads, "worker threads (default: every hardware thread)")
      ->check(CLI::Range(1, 1024));
  sub->add_flag("--resume", o.resume, "continue an interrupted tuning in the output folder");
  sub->add_flag("--algorithms", a->list, "list the algorithms a tuning file may name, and exit");
  add_off_flag(*sub, "--no-plots", o.plots, "skip the convergence figure");
  add_output_options(*sub, "results/<tuning name>", a->out, o.force, a->quiet);
  return {sub, [a] { return tune_verb(*a); }};
}

}  // namespace pamctl::cli
