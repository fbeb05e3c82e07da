/// @file select_k.cpp
/// `pamctl select-k [SCENARIO]`: the paper's K-selection procedure (study/k_selection.hpp).

#include <cstdio>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/study/k_selection.hpp"

namespace pamctl::cli {

namespace {

struct SelectKArgs {
  std::string file;
  std::vector<double> k_trial{20.0, 10.0};  ///< the recording run's switching gains (the help's default)
};

int select_k(const SelectKArgs& a) {
  Scenario s = scenario_from(a.file);
  const KSelection ks = pamctl::select_k(s, a.k_trial);
  std::printf("K-selection (the paper's procedure, eq 12): run with K = [");
  for (std::size_t i = 0; i < ks.k_trial.size(); ++i) std::printf("%s%g", i ? ", " : "", ks.k_trial[i]);
  std::printf("], record df = (M^ - M) qr_ddot + (C1^ - C1) qr_dot along the run\n");
  for (std::size_t i = 0; i < ks.max_abs_df.size(); ++i)
    std::printf("  joint %zu: max |df| = %.4f at t = %.3f s  ->  suggested K%zu = %.0f\n", i + 1, ks.max_abs_df[i],
                ks.t_at_max[i], i + 1, ks.suggested[i]);
  return kExitOk;
}

}  // namespace

Command add_select_k(CLI::App& app) {
  auto a = std::make_shared<SelectKArgs>();
  auto* sub = app.add_subcommand("select-k", "the paper's K-selection procedure: max |df| along a run, suggested K");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("scenario", a->file, "scenario YAML file or built-in name (default paper-steps)");
  sub->add_option("--k-trial", a->k_trial, "trial switching gains K for the recording run (default 20 10)")
      ->check(finite_in(0.0, 1e6, true));
  return {sub, [a] { return select_k(*a); }};
}

}  // namespace pamctl::cli
