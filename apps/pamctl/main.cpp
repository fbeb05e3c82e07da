// pamctl — the command-line tool: the verbs of commands/table.cpp (one file each in commands/;
// command.hpp says how to add one), the SIGINT/SIGTERM handler and the exit-code mapping (the
// table: commands/common.hpp). pamctl-mpi shares this main; its start_tool is start_mpi.cpp's.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>

#include "build_info.hpp"
#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/study/output.hpp"
#include "start.hpp"

using namespace pamctl;
using namespace pamctl::cli;

namespace {

/// First SIGINT/SIGTERM: ask the work to stop (it unwinds, removes its staging folder or keeps
/// a resumable result, exits 130). A second one: the signal-safe fast path (staging folders
/// removed or, for campaign and tune, kept as resumable results; lock files removed), then exit.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "counted in the signal handler");

extern "C" void on_signal(int) {
  const int n = g_signals.fetch_add(1) + 1;
  if (n == 2 && pamctl::hardware_guarded()) {
    constexpr char msg[] =
        "pamctl: stopping: the real-time loop writes the safe command and deactivates the hardware first; "
        "interrupt once more to exit at once without that\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    return;
  }
  if (pamctl::interrupt_requested()) {
    constexpr char msg[] = "pamctl: interrupted again, exiting now\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    pamctl::on_fatal_signal_cleanup();
    ::_exit(kExitInterrupted);
  }
  pamctl::request_interrupt();
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

/// The chosen verb's exit status, its exceptions mapped to the exit-code table.
int run_verb(const std::vector<Command>& commands) {
  try {
    return run_parsed(commands);
  } catch (const Interrupted&) {
    std::fprintf(stderr, "\npamctl: interrupted; nothing was written (the staging folder was removed)\n");
    return kExitInterrupted;
  } catch (const InputError& e) {
    std::fprintf(stderr, "pamctl: error: %s\n", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    if (interrupt_requested()) {
      std::fprintf(stderr, "\npamctl: interrupted (%s)\n", e.what());
      return kExitInterrupted;
    }
    std::fprintf(stderr, "pamctl: internal error: %s\n", e.what());
    return kExitInternal;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const auto tool = start_tool(&argc, &argv);  // pamctl-mpi: MPI's session until main returns
  install_signal_handlers();
  CLI::App app{"pamctl: sliding-mode and adaptive fuzzy control of pneumatic-muscle manipulators"};
  app.require_subcommand(1);
  app.footer(kExitTable);
  app.set_version_flag("--version", version_text, "print the version and the build's facts");
  const std::vector<Command> commands = add_commands(app, command_table());
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --help-all, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "pamctl: error: %s\nRun 'pamctl --help' for the subcommands and options.\n",
                 parse_error_text(app, e, argc > 1 ? argv[1] : nullptr).c_str());
    return kExitInput;
  }
  return run_verb(commands);
}
