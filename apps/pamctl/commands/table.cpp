/// @file table.cpp
/// The tool's verbs, one row each, in `pamctl --help`'s order (command.hpp). A verb is its file
/// commands/<verb>.cpp, which defines the add_<verb> named in its row.

#include "commands/command.hpp"

namespace pamctl::cli {

Command add_run(CLI::App&);           // commands/run.cpp
Command add_select_k(CLI::App&);      // commands/select_k.cpp
Command add_compare(CLI::App&);       // commands/compare.cpp
Command add_soak(CLI::App&);          // commands/soak.cpp
Command add_controllers(CLI::App&);   // commands/controllers.cpp
Command add_reproduce(CLI::App&);     // commands/reproduce.cpp
Command add_rt(CLI::App&);            // commands/rt.cpp
Command add_scope(CLI::App&);         // commands/scope.cpp
Command add_plant_server(CLI::App&);  // commands/plant_server.cpp
Command add_identify(CLI::App&);      // commands/identify.cpp
Command add_campaign(CLI::App&);      // commands/campaign.cpp (and its merge)
Command add_tune(CLI::App&);          // commands/tune.cpp
Command add_fdi(CLI::App&);           // commands/fdi.cpp (calibrate)

std::span<const AddCommand> command_table() {
  // clang-format off
  static constexpr AddCommand kTable[] = {
      add_run,
      add_select_k,
      add_compare,
      add_soak,
      add_controllers,
      add_reproduce,
      add_rt,
      add_scope,
      add_plant_server,
      add_identify,
      add_campaign,
      add_tune,
      add_fdi,
  };
  // clang-format on
  return kTable;
}

}  // namespace pamctl::cli
