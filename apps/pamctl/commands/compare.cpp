/// @file compare.cpp
/// `pamctl compare [SCENARIO] --controllers A,B,…`: one scenario, several controllers, one table
/// of every metric and overlay figures (study/compare.hpp).

#include "pamctl/study/compare.hpp"

#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::cli {

namespace {

struct CompareArgs {
  std::string file, out;
  std::string controllers = "smc,eafsmc";  ///< --controllers (the help's default)
  bool quiet = false;
  std::vector<std::string> fuzzy_snapshot_text;  ///< --fuzzy-snapshots T1,T2,…
  RunOptions options;
};

int compare(const CompareArgs& a) {
  RunOptions opt = a.options;
  opt.fuzzy_snapshots = parse_snapshot_times(a.fuzzy_snapshot_text);
  const auto controllers = parse_controller_list(a.controllers);
  const Scenario s = scenario_from(a.file);
  const std::filesystem::path dir = output_dir(a.out, std::filesystem::path("results") / (s.name + "-compare"));
  Progress progress = Progress::for_stderr(a.quiet);
  opt.progress = &progress;
  const CompareResult r = run_compare(s, controllers, dir, opt);
  std::printf("%s", r.table_markdown.c_str());
  std::printf("results in %s (comparison.md, comparison.csv, one folder per controller%s)\n", dir.c_str(),
              opt.plots ? ", plots/" : "");
  if (r.any_aborted()) {
    std::fprintf(stderr, "pamctl: at least one controller ABORTED (see the table); its folder holds no result\n");
    return kExitAborted;
  }
  return kExitOk;
}

}  // namespace

Command add_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto* sub = app.add_subcommand("compare", "one scenario, several controllers: one table of every metric, overlays");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("scenario", a->file, "scenario YAML file or built-in name (default paper-steps)");
  sub->add_option("--controllers", a->controllers, "comma-separated controller types (default smc,eafsmc)");
  add_output_options(*sub, "results/<scenario>-compare", a->out, a->options.force, a->quiet);
  add_off_flag(*sub, "--no-plots", a->options.plots, "skip figures");
  sub->add_flag("--svg", a->options.svg, "also write SVG figures");
  sub->add_flag("--mat", a->options.mat, "also write each run's log.mat (MATLAB/Simulink)");
  sub->add_option("--fuzzy-snapshots", a->fuzzy_snapshot_text,
                  "also write each fuzzy controller's systems at these times [s] to <controller>/fuzzy/at-<T>s/");
  return with_plugin_option({sub, [a] { return compare(*a); }});
}

}  // namespace pamctl::cli
