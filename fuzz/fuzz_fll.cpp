// libFuzzer target: arbitrary bytes as an FLL or FIS file (the first byte chooses) read by the
// warm-start reader (fuzzy/import.hpp: read_consequents, behind `controller.warm_start`), against
// the paper EAFSMC's F_1 (49 rules over s1, s2) and H_1 (7 rules over s1). Every rejection must be
// a pamctl::InputError; an accepted file must give one finite consequent per rule.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/import.hpp"

namespace {
void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_fll: contract broken: %s\n", what);
  std::abort();
}

const pamctl::Eafsmc& controller() {
  static const pamctl::Eafsmc c{pamctl::EafsmcConfig{}};
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > (1u << 20)) return 0;
  const auto systems = controller().fuzzy_systems();  // F_1, F_2, B_11, …, H_1, H_2
  const auto& sys = (data[0] & 2) ? systems.back() : systems.front();
  const std::string ext = (data[0] & 1) ? ".fis" : ".fll";
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("pamctl-fuzz-fll-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const auto file = dir / (sys.name + ext);
  {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const auto theta = pamctl::fuzzy::read_consequents(file, sys);
    check(theta.size() == sys.consequents.size(), "one consequent per rule");
    for (const double v : theta) check(std::isfinite(v), "finite consequents");
  } catch (const pamctl::InputError&) {
    // a clear rejection
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_fll: rejected with a non-InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
