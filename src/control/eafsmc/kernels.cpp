/// @file kernels.cpp
/// The choice of EAFSMC's kernel table from the CPU's features (kernels.hpp).

#include "kernels.hpp"

#include "../../cpu_features.hpp"
#include "kernels_common.hpp"

namespace pamctl::detail::eafsmc {

#if !PAMCTL_EAFSMC_X86
// No x86-64 target attributes: the SIMD tables are absent (kernels_avx2.cpp, kernels_avx512.cpp
// compile to nothing).
const Kernels* avx2_kernels() noexcept { return nullptr; }
const Kernels* avx512_kernels() noexcept { return nullptr; }
#endif

bool cpu_has_fma() noexcept { return scalar_fma_kernels() != nullptr && cpu_features().fma; }

const Kernels& select_kernels(bool fma, int max_level) noexcept {
  if (!fma || !cpu_has_fma()) return scalar_kernels();
  const CpuFeatures& f = cpu_features();
  if (max_level >= 2 && f.avx512f && avx512_kernels() != nullptr) return *avx512_kernels();
  if (max_level >= 1 && f.avx2 && avx2_kernels() != nullptr) return *avx2_kernels();
  return *scalar_fma_kernels();
}

}  // namespace pamctl::detail::eafsmc
