#pragma once
/// @file command.hpp
/// A verb of the tool (`pamctl run`, `pamctl tune`, ...) and the table of them: each verb is one
/// file here, commands/<verb>.cpp, whose add_<verb>(CLI::App&) declares its subcommand with its
/// options bound straight to the library's options struct, and returns what runs it. The table
/// (command_table(), commands/table.cpp) lists the verbs in `pamctl --help`'s order; main.cpp
/// builds the app from it, parses, runs the chosen verb and maps errors to the exit status.
///
/// A new verb: its file commands/<verb>.cpp (defining `Command add_<verb>(CLI::App&)`) and its row
/// in commands/table.cpp (tests/cli/test_cli_command_table.cpp does it for a toy verb).

#include <CLI/CLI.hpp>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace pamctl::cli {

/// A declared verb: its subcommand, and what runs it once the command line is parsed (its exit
/// status; it may throw InputError, Interrupted, ... which main maps to the exit-code table).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Declares one verb on the app (add_run, add_tune, ...).
using AddCommand = Command (*)(CLI::App& app);

/// The tool's verbs, in `pamctl --help`'s order (commands/table.cpp).
[[nodiscard]] std::span<const AddCommand> command_table();

/// Declares every verb of `table` on `app`, in order.
[[nodiscard]] std::vector<Command> add_commands(CLI::App& app, std::span<const AddCommand> table);

/// A command-line parse error's message; when `first_arg` names no subcommand (and is no option),
/// "unknown subcommand 'X' (allowed: run select-k ...)" instead.
[[nodiscard]] std::string parse_error_text(const CLI::App& app, const CLI::ParseError& e, const char* first_arg);

/// Runs the verb the parsed command line chose (the app requires one); 0 when none was.
int run_parsed(const std::vector<Command>& commands);

}  // namespace pamctl::cli
