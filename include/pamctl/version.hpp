#pragma once
/// @file version.hpp
/// The build's facts, for `pamctl --version` and the result markers.

#include <string>

namespace pamctl {

/// "pamctl 0.1.0".
[[nodiscard]] std::string version_string();
/// Several lines: version, compiler, build type, the SIMD kernels this CPU gets, and the
/// optional components found at build and run time.
[[nodiscard]] std::string build_info();

}  // namespace pamctl
