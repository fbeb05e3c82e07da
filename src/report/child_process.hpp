#pragma once
/// @file child_process.hpp
/// Child processes (gnuplot) that an interrupt stops: internal to the library.

#include <filesystem>
#include <string>
#include <vector>

namespace pamctl::detail {

/// Runs `argv` (argv[0] looked up in PATH, no shell) with stdin from /dev/null and stderr into
/// `stderr_file`, in its own process group, and waits for it. While it runs, an interrupt
/// (interrupt.hpp) terminates it (SIGTERM, then SIGKILL after 1 s) and throws Interrupted.
/// Returns the exit status (128 + signal number when it was killed by a signal). Throws
/// std::runtime_error when it cannot be started.
int run_child(const std::vector<std::string>& argv, const std::filesystem::path& stderr_file);

/// True when `program` is an executable file in one of PATH's folders.
bool in_path(const std::string& program);

}  // namespace pamctl::detail
