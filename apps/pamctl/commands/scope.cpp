/// @file scope.cpp
/// `pamctl scope RUN|log.csv`: the live scope's page over a finished run's log, served until
/// Ctrl-C (live/scope.hpp, docs/live.md).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/live/run_files.hpp"

namespace pamctl::cli {

namespace {

struct ScopeArgs {
  std::string log;
  live::ScopeOptions options;
};

int scope(const ScopeArgs& a) {
  std::filesystem::path csv = a.log;
  if (std::filesystem::is_directory(csv)) {
    if (!std::filesystem::exists(csv / "log.csv") && !std::filesystem::exists(csv / "log.aborted.csv"))
      throw InputError(a.log + ": a folder without log.csv or log.aborted.csv (give a pamctl run's folder or a log)");
    csv = std::filesystem::exists(csv / "log.csv") ? csv / "log.csv" : csv / "log.aborted.csv";
  }
  // The header and the safe-state reason from config.yaml and metrics.json beside the log (bounded
  // reads; a missing or malformed file leaves its fields unknown), else the folder's name.
  live::ScopeMeta meta = live::read_run_meta(csv, {});
  if (meta.scenario.empty()) meta.scenario = std::filesystem::absolute(csv).parent_path().filename().string();
  warn_if_open(a.options.bind);
  const live::Scope scope(csv, meta, a.options);
  std::fprintf(stderr, "scope of %s: %s (Ctrl-C stops)\n", csv.c_str(), scope.url().c_str());
  while (!interrupt_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fprintf(stderr, "\npamctl: scope interrupted (it wrote nothing)\n");
  return kExitInterrupted;  // like every subcommand stopped by SIGINT / SIGTERM
}

}  // namespace

Command add_scope(CLI::App& app) {
  auto a = std::make_shared<ScopeArgs>();
  auto* sub =
      app.add_subcommand("scope", "the live scope's page on a finished run's log.csv, until Ctrl-C (docs/live.md)");
  sub->footer(exit_footer("the page stops being served; nothing is written."));
  sub->add_option("log", a->log, "a run's folder or its log.csv")->required();
  sub->add_option("--port,--live-port", a->options.port, "TCP port (default 8080; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  sub->add_option("--bind", a->options.bind, "the address to listen on (default 127.0.0.1, this machine only)");
  return {sub, [a] { return scope(*a); }};
}

}  // namespace pamctl::cli
