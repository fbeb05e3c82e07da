// libFuzzer target: arbitrary bytes as the log.csv of `pamctl scope` (live/log_reader.hpp: the
// header and the first row, what the offline scope reads before it streams the file). Every
// rejection must be a pamctl::InputError; accepted names must start with "t" and be non-empty,
// printable and at most kScopeLogMaxColumns.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/live/log_reader.hpp"

namespace {
void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_scope_log: accepted log breaks its contract: %s\n", what);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto names = pamctl::live::read_log_signals(in, "log.csv");
    check(!names.empty() && names.front() == "t", "no \"t\" first");
    check(names.size() <= pamctl::live::kScopeLogMaxColumns, "too many columns");
    for (const auto& n : names) {
      check(!n.empty(), "empty name");
      check(std::none_of(
                n.begin(), n.end(),
                [](char c) { return static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f; }),
            "control character in a name");
    }
  } catch (const pamctl::InputError& e) {
    if (std::getenv("PAMCTL_FUZZ_VERBOSE")) std::fprintf(stderr, "fuzz_scope_log: InputError: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scope_log: not an InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
