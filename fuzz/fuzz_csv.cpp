// libFuzzer target: arbitrary bytes as a reference CSV for a 2-joint plant. Every rejection must
// be a pamctl::InputError; an accepted file must sample to finite values everywhere.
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

#include "pamctl/error.hpp"
#include "pamctl/reference/reference.hpp"

namespace {
// One file per process, removed at exit (the path object is never destroyed, so the exit
// handler may still use it).
const std::filesystem::path& temp_file() {
  static const std::filesystem::path* p = [] {
    auto* q = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                        ("pamctl_fuzz_csv_" + std::to_string(::getpid()) + ".csv"));
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove(temp_file(), ec);
    });
    return q;
  }();
  return *p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& p = temp_file();
  {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const pamctl::CsvReference ref(p, 2);
    pamctl::ReferenceSample r(2);
    for (double t : {-1.0, 0.0, 0.0137, 0.5, 1.0, 3.3, 1e6}) {
      ref.sample(t, r);
      for (int j = 0; j < 2; ++j)
        if (!std::isfinite(r.q[j]) || !std::isfinite(r.dq[j]) || !std::isfinite(r.ddq[j])) {
          std::fprintf(stderr, "fuzz_csv: non-finite sample at t = %g, joint %d\n", t, j + 1);
          std::abort();
        }
    }
  } catch (const pamctl::InputError& e) {
    // expected rejection; PAMCTL_FUZZ_VERBOSE=1 prints it (when replaying an input by hand)
    if (std::getenv("PAMCTL_FUZZ_VERBOSE")) std::fprintf(stderr, "fuzz_csv: InputError: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_csv: not an InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
