#pragma once
/// @file common.hpp
/// What several verbs share: the exit statuses and the help's exit footer, the number validator,
/// the scenario argument, the output options (-o, --force, -q), the flags that turn a library
/// option off (--no-plots, ...), --fuzzy-snapshots and the live scope's options (--live, ...).
/// Each binds to the caller's variables (the library's options struct where it has the field), so
/// the defaults stay the library's.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "commands/command.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/live/scope.hpp"

namespace pamctl::cli {

/// The exit-code table (one for every subcommand and for command-line parse errors):
/// 0 ok; 1 internal error; 2 bad input or usage (scenario, CSV, command-line value, refused
/// output folder); 3 a run diverged or aborted; 130 interrupted (SIGINT / SIGTERM).
inline constexpr int kExitOk = 0, kExitInternal = 1, kExitInput = 2, kExitAborted = 3, kExitInterrupted = 130;

/// `pamctl --help`'s footer: the exit table.
inline constexpr const char* kExitTable =
    "Exit status: 0 ok, 2 bad input or usage (the message names the file, key or option), 3 a run diverged "
    "or aborted, 130 interrupted (SIGINT/SIGTERM; what an interrupt keeps: each subcommand's --help), 1 internal "
    "error.\n";
/// A subcommand's footer: the exit table with what an interrupt (Ctrl-C, SIGTERM) keeps.
[[nodiscard]] std::string exit_footer(const std::string& interrupt_keeps);
inline constexpr const char* kKeepsNothing =
    "nothing is written (the staging folder is removed; a second Ctrl-C exits at once and removes it too).";

/// A command-line number checked like a file value: finite, in range, named in the message.
[[nodiscard]] CLI::Validator finite_in(double lo, double hi, bool lo_open);

/// The scenario argument: "" is the built-in paper-steps, a built-in name that one, else a file.
[[nodiscard]] Scenario scenario_from(const std::string& arg);
/// --duration: simulation.duration (and metrics.to when it covers the metrics window); <= 0: s.
[[nodiscard]] Scenario with_duration(Scenario s, double duration);

/// -o/--output (into `out`; "" means `default_dir`, which the help names), --force, -q/--quiet.
void add_output_options(CLI::App& sub, const std::string& default_dir, std::string& out, bool& force, bool& quiet);
/// `out`, or `fallback` when it is "".
[[nodiscard]] std::filesystem::path output_dir(const std::string& out, const std::filesystem::path& fallback);

/// A flag that turns `on` off (--no-plots: RunOptions::plots, ...); `on` keeps its default otherwise.
CLI::Option* add_off_flag(CLI::App& sub, const std::string& name, bool& on, const std::string& help);

/// --fuzzy-snapshots T1,T2,…: numbers, no empty items (the range is checked against the scenario).
[[nodiscard]] std::vector<double> parse_snapshot_times(const std::vector<std::string>& given);

/// --live and its options (run, rt), bound to the scope's options.
struct LiveOptions {
  bool live = false;
  live::ScopeOptions scope;
  std::vector<const CLI::Option*> scope_options;  ///< the port, --bind, --live-rate: only with --live
};
/// --live, the port (`port_names`: run --port,--live-port; rt --live-port), --bind, --live-rate.
void add_live_options(CLI::App& sub, LiveOptions& a, const char* port_names);
/// The scope's options without --live would be silently ignored: refused instead.
void check_live_options(const LiveOptions& a);
/// A warning on stderr when the scope listens beyond this machine.
void warn_if_open(const std::string& bind);

/// --plugin FILE, repeatable (one file per occurrence): plug-in laws (control/plugin_loader.hpp,
/// docs/own-law-cpp.md) loaded before the verb runs, so its scenario, --controller(s), a
/// campaign's runs and a tuning's evaluations (every MPI rank: each runs the verb) know their
/// types. Returns the command with its run wrapped.
[[nodiscard]] Command with_plugin_option(Command c);

}  // namespace pamctl::cli
