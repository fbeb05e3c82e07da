/// @file identify.cpp
/// `pamctl identify LOG... --params FIT.yaml`: the PAM rig's declared parameters fitted to logged
/// runs (identify/identify.hpp, docs/identification.md).

#include "pamctl/identify/identify.hpp"

#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"

namespace pamctl::cli {

Command add_identify(CLI::App& app) {
  auto id = std::make_shared<identify::IdentifyCommand>();
  auto* sub =
      app.add_subcommand("identify", "fit the PAM rig's declared parameters to logged runs (docs/identification.md)");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("logs", id->logs, "log CSV files to fit (pamctl's log.csv, or mapped by --columns)")->required();
  sub->add_option("--params", id->config, "YAML: the parameters to fit, their bounds, the base model")->required();
  sub->add_option("--columns", id->columns, "YAML column map (default: pamctl's log.csv columns)");
  sub->add_option("--held-out", id->held_out, "logs to predict (not fitted): RMSE identified vs default");
  sub->add_option("--split", id->split, "without --held-out: hold out this last fraction of each log")
      ->check(finite_in(0.0, 0.9, false));
  add_off_flag(*sub, "--no-plots", id->plots, "skip figures");
  add_output_options(*sub, "results/identify", id->out, id->force, id->quiet);
  return {sub, [id] { return identify::run_identify(*id); }};
}

}  // namespace pamctl::cli
