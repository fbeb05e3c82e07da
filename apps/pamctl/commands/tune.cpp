/// @file tune.cpp
/// `pamctl tune FILE`: automatic gain tuning over the tuning file's cases (tune/tuning.hpp,
/// docs/tuning.md); `--algorithms` lists the optimisers. The runner is the executable's (tune.hpp).

#include "commands/tune.hpp"

#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"

namespace pamctl::cli {

namespace {

/// `pamctl`'s runner: each batch on this process's threads (--threads; default every hardware thread).
int run_on_threads(const TuneArgs& a, Progress& progress) {
  if (a.list) return list_algorithms();
  const tune::Tuning t = read_tuning(a);
  const tune::TuneOptions o = tune_options(a, t, progress);
  return tune_outcome(a, o, tune::run_tuning(t, o));
}

TuneRunner g_runner{"worker threads (default: every hardware thread)", run_on_threads};

int tune_verb(const TuneArgs& a) {
  Progress progress = Progress::for_stderr(a.quiet);
  return g_runner.run(a, progress);
}

}  // namespace

void set_tune_runner(const TuneRunner& runner) { g_runner = runner; }

int list_algorithms() {
  for (const auto& [name, what] : tune::algorithms()) std::printf("%-18s %s\n", name.c_str(), what.c_str());
  return kExitOk;
}

tune::Tuning read_tuning(const TuneArgs& a) {
  if (a.file.empty()) throw InputError("tune: name the tuning file (scenarios/tuning/*.yaml)");
  return tune::load_tuning(a.file);
}

tune::TuneOptions tune_options(const TuneArgs& a, const tune::Tuning& t, Progress& progress) {
  tune::TuneOptions o = a.options;
  o.out = output_dir(a.out, std::filesystem::path("results") / t.name);
  o.progress = &progress;
  return o;
}

int tune_outcome(const TuneArgs& a, const tune::TuneOptions& o, const tune::TuneReport& r) {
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

Command add_tune(CLI::App& app) {
  auto a = std::make_shared<TuneArgs>();
  auto& o = a->options;
  auto* sub = app.add_subcommand(
      "tune", "automatic gain tuning: NLopt, pagmo2 and CMA-ES optimisers over cases (docs/tuning.md)");
  sub->footer(
      exit_footer("the evaluations done so far stay in the output folder as an interrupted result (journal.csv, "
                  "tuning.json): continue it with --resume; a second Ctrl-C keeps them too."));
  sub->add_option("tuning", a->file, "tuning YAML file (scenarios/tuning/*.yaml)");
  sub->add_option("--threads", o.threads, g_runner.threads_help)->check(CLI::Range(1, 1024));
  sub->add_flag("--resume", o.resume, "continue an interrupted tuning in the output folder");
  sub->add_flag("--algorithms", a->list, "list the algorithms a tuning file may name, and exit");
  add_off_flag(*sub, "--no-plots", o.plots, "skip the convergence figure");
  add_output_options(*sub, "results/<tuning name>", a->out, o.force, a->quiet);
  return with_plugin_option({sub, [a] { return tune_verb(*a); }});
}

}  // namespace pamctl::cli
