/// @file command.cpp
/// Building the app from the verbs' table and running the chosen one (command.hpp).

#include "commands/command.hpp"

#include <algorithm>

namespace pamctl::cli {

std::vector<Command> add_commands(CLI::App& app, std::span<const AddCommand> table) {
  std::vector<Command> out;
  out.reserve(table.size());
  for (const AddCommand add : table) out.push_back(add(app));
  return out;
}

std::string parse_error_text(const CLI::App& app, const CLI::ParseError& e, const char* first_arg) {
  std::string what = e.what();
  const auto subs = app.get_subcommands([](const CLI::App*) { return true; });
  if (first_arg && first_arg[0] != '-' &&
      std::none_of(subs.begin(), subs.end(), [&](const CLI::App* a) { return a->get_name() == first_arg; })) {
    what = "unknown subcommand '" + std::string(first_arg) + "' (allowed:";
    for (const auto* sub : subs) what += " " + sub->get_name();
    what += ")";
  }
  return what;
}

int run_parsed(const std::vector<Command>& commands) {
  for (const auto& c : commands)
    if (c.app->parsed()) return c.run();
  return 0;
}

}  // namespace pamctl::cli
