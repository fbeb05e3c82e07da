/// @file build_info.cpp
/// `pamctl --version`'s facts (build_info.hpp): the library's version and kernels (version.hpp),
/// the hardware backends (hw/) and gnuplot (report/).

#include "build_info.hpp"

#include <sstream>

#include "pamctl/hw/comedi_hardware.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/version.hpp"

#ifndef PAMCTL_BUILD_TYPE
#define PAMCTL_BUILD_TYPE "unknown"
#endif

namespace pamctl::cli {

std::string build_info() {
  std::ostringstream o;
  o << version_string() << "\n";
#if defined(__clang__)
  o << "compiler: clang " << __clang_major__ << "." << __clang_minor__ << "." << __clang_patchlevel__;
#elif defined(__GNUC__)
  o << "compiler: GCC " << __GNUC__ << "." << __GNUC_MINOR__ << "." << __GNUC_PATCHLEVEL__;
#else
  o << "compiler: unknown";
#endif
  o << ", C++ " << __cplusplus << ", build type " << PAMCTL_BUILD_TYPE;
#if defined(__SANITIZE_ADDRESS__)
  o << ", AddressSanitizer";
#endif
  o << "\n";
  o << kernel_info();
  o << "hardware backends: sim, udp"
    << (hw::comedi_built() ? ", comedi (comedilib)" : " (comedi: not built, no comedilib)") << "\n";
  o << "figures: gnuplot " << (gnuplot_available() ? "found" : "NOT found (runs work, figures are skipped)") << "\n";
  return o.str();
}

std::string version_text() {
  const std::string b = build_info();
  return b.substr(0, b.find_last_not_of('\n') + 1);
}

}  // namespace pamctl::cli
