#pragma once
// Runs a shell command line and captures what it writes to stdout (redirect stderr in the command
// to see it: "... 2>&1"); rc is the exit status, -1 when the command did not exit normally.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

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

}  // namespace pamctl::testing
