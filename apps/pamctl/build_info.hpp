#pragma once
/// @file build_info.hpp
/// `pamctl --version`: the build's facts.

#include <string>

namespace pamctl::cli {

/// Several lines: version, compiler, build type, the SIMD kernels this CPU gets, and the
/// optional components found at build and run time.
[[nodiscard]] std::string build_info();
/// build_info() without its last newline: --version's text (CLI11 ends it with one).
[[nodiscard]] std::string version_text();

}  // namespace pamctl::cli
