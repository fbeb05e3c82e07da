// libFuzzer target: arbitrary bytes as a scenario file. Every rejection must be a
// pamctl::InputError; any other exception, a crash, a hang or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"

// A `plugins:` path in the input must never reach dlopen (plugin_loader.hpp).
extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  pamctl::allow_plugin_loading(false);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // load_scenario() rejects files with NUL bytes or above 16 MiB before parsing; mirror that so
  // the fuzzer explores what the parser really sees.
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find('\0') != std::string::npos || size > (16u << 20)) return 0;
  try {
    const pamctl::Scenario s = pamctl::parse_scenario(text, "fuzz.yaml", "/nonexistent-fuzz-dir");
    // An accepted scenario must reload from its effective configuration.
    (void)pamctl::parse_scenario(s.effective_yaml, "effective.yaml", "/nonexistent-fuzz-dir");
  } catch (const pamctl::InputError& e) {
    // expected rejection; PAMCTL_FUZZ_VERBOSE=1 prints it (when replaying an input by hand)
    if (std::getenv("PAMCTL_FUZZ_VERBOSE")) std::fprintf(stderr, "fuzz_scenario: InputError: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scenario: not an InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
