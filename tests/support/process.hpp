#pragma once
// Runs a shell command line and captures what it writes to stdout (redirect stderr in the command
// to see it: "... 2>&1"); rc is the exit status, -1 when the command did not exit normally.
// spawn_cli starts the pamctl binary under test without a shell, for tests that signal it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

namespace pamctl::testing {

struct Proc {
  int rc;
  std::string out;
};

inline Proc shell(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p != nullptr && std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = p != nullptr ? pclose(p) : -1;
  return {st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

/// Starts pamctl (PAMCTL_CLI) with `args`, in `cwd` (empty: this process's working folder), its
/// stdout and stderr into `log`, stdin from /dev/null; no shell, so a signal reaches pamctl itself.
/// Returns the pid, or -1 (and records a test failure) when it cannot be started.
inline pid_t spawn_cli(const std::vector<std::string>& args, const std::filesystem::path& log,
                       const std::filesystem::path& cwd = {}) {
  std::vector<std::string> all{PAMCTL_CLI};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << PAMCTL_CLI << " (posix_spawn: " << rc << ")";
    return -1;
  }
  return pid;
}

}  // namespace pamctl::testing
