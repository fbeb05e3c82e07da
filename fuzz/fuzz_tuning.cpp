// libFuzzer target: arbitrary bytes as a tuning file (tune/tuning.hpp: `pamctl tune`'s reader),
// parsed only (no optimisation, no simulation). Every rejection must be a pamctl::InputError. An
// accepted tuning must have variables whose bounds map the unit cube into [min, max] and back, at
// least one case, at least one objective term with one weight per joint, a budget and a known
// algorithm.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/error.hpp"
#include "pamctl/tune/tuning.hpp"

namespace {
void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_tuning: accepted input breaks its contract: %s\n", what);
  std::abort();
}
}  // namespace

// A `plugins:` path in the input must never reach dlopen (plugin_loader.hpp).
extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  pamctl::allow_plugin_loading(false);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  // load_tuning() rejects NUL bytes and files above 1 MiB before parsing.
  if (in.find('\0') != std::string_view::npos || size > (1u << 20)) return 0;
  try {
    // A base given as a file resolves in a folder that does not exist: built-in and inline only.
    const pamctl::tune::Tuning t = pamctl::tune::parse_tuning(std::string(in), "fuzz.yaml", "/nonexistent-pamctl-fuzz");
    check(!t.variables.empty(), "no variables");
    check(!t.cases.empty(), "no cases");
    check(!t.objective.terms.empty(), "no objective terms");
    check(t.max_evaluations >= 1, "no budget");
    check(t.dof >= 1, "no joints");
    for (const auto& term : t.objective.terms) check(term.joint_weights.size() == t.dof, "joint weights");
    const auto algos = pamctl::tune::algorithms();
    check(std::any_of(algos.begin(), algos.end(), [&](const auto& a) { return a.first == t.algorithm; }),
          "unknown algorithm");
    for (const auto& v : t.variables) {
      check(std::isfinite(v.lo) && std::isfinite(v.hi) && v.lo < v.hi, "bounds");
      check(!v.log || v.lo > 0, "log scale with min <= 0");
      for (const double x : {0.0, 0.5, 1.0}) {
        const double val = v.value(x);
        check(std::isfinite(val) && val >= v.lo - 1e-9 * std::abs(v.lo) && val <= v.hi + 1e-9 * std::abs(v.hi),
              "value() outside [min, max]");
        const double u = v.unit(val);
        check(u >= 0 && u <= 1, "unit() outside [0, 1]");
      }
    }
    check(t.constraint_names().size() == t.constraint_count(), "constraint count");
    (void)t.fingerprint();
  } catch (const pamctl::InputError& e) {
    if (std::getenv("PAMCTL_FUZZ_VERBOSE")) std::fprintf(stderr, "fuzz_tuning: InputError: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_tuning: not an InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
