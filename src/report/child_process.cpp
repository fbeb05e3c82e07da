#include "child_process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "pamctl/interrupt.hpp"

extern char** environ;

namespace pamctl::detail {

bool in_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p(path);
  for (std::size_t a = 0; a <= p.size();) {
    const std::size_t b = std::min(p.find(':', a), p.size());
    const std::string dir = b > a ? p.substr(a, b - a) : ".";
    if (::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
    a = b + 1;
  }
  return false;
}

int run_child(const std::vector<std::string>& argv, const std::filesystem::path& stderr_file) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawnattr_t at;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&at);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // Own process group: a terminal's Ctrl-C reaches pamctl only, which then stops the child
  // itself (and reports "interrupted", not a failed child). Default signal dispositions.
  sigset_t def;
  sigemptyset(&def);
  sigaddset(&def, SIGINT);
  sigaddset(&def, SIGTERM);
  sigaddset(&def, SIGPIPE);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&at, &def);
  posix_spawnattr_setsigmask(&at, &none);
  posix_spawnattr_setpgroup(&at, 0);
  posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, &at, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&at);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  using namespace std::chrono;
  int status = 0;
  bool stopping = false;
  auto stop_at = steady_clock::now();
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw std::runtime_error("waiting for " + argv[0] + ": " + std::strerror(errno));
    if (interrupt_requested()) {
      if (!stopping) {
        ::kill(pid, SIGTERM);
        stopping = true;
        stop_at = steady_clock::now();
      } else if (steady_clock::now() - stop_at > seconds(1)) {
        ::kill(pid, SIGKILL);
      }
    }
    std::this_thread::sleep_for(milliseconds(2));
  }
  if (stopping) throw Interrupted("interrupted");
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace pamctl::detail
