#pragma once
/// @file cpu_features.hpp
/// The x86-64 SIMD features of this CPU, for the run-time choice of kernels (EAFSMC's passes over
/// Θ, the vector-exp memberships). Internal to the library (src/ only): detected once, then read.

namespace pamctl::detail {

struct CpuFeatures {
  bool avx = false, avx2 = false, fma = false, avx512f = false;
};

inline const CpuFeatures& cpu_features() noexcept {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const CpuFeatures f = [] {
    __builtin_cpu_init();
    CpuFeatures c;
    c.avx = __builtin_cpu_supports("avx") != 0;
    c.avx2 = __builtin_cpu_supports("avx2") != 0;
    c.fma = __builtin_cpu_supports("fma") != 0;
    c.avx512f = __builtin_cpu_supports("avx512f") != 0;
    return c;
  }();
#else
  static const CpuFeatures f{};
#endif
  return f;
}

}  // namespace pamctl::detail
