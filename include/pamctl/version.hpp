#pragma once
/// @file version.hpp
/// The library's build facts, for the result markers, the Python module and `pamctl --version`
/// (whose whole text, with the hardware backends and gnuplot, is apps/pamctl/build_info.cpp).

#include <string>

namespace pamctl {

/// "pamctl 0.1.0".
[[nodiscard]] std::string version_string();
/// Three lines: the SIMD features of this CPU the kernels use (chosen at run time), the EAFSMC
/// dense kernel they select, and whether the memberships' batched exp is glibc's libmvec.
[[nodiscard]] std::string kernel_info();

}  // namespace pamctl
