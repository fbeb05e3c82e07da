#include "pamctl/version.hpp"

#include <sstream>
#include <utility>

#include "cpu_features.hpp"

#ifndef PAMCTL_VERSION
#define PAMCTL_VERSION "unknown"
#endif

namespace pamctl {

std::string version_string() { return std::string("pamctl ") + PAMCTL_VERSION; }

std::string kernel_info() {
  std::ostringstream o;
  const auto& f = detail::cpu_features();
  o << "CPU features used by the SIMD kernels (chosen at run time):";
  bool any = false;
  for (const auto& [on, name] :
       {std::pair{f.avx, "AVX"}, std::pair{f.avx2, "AVX2"}, std::pair{f.fma, "FMA3"}, std::pair{f.avx512f, "AVX-512F"}})
    if (on) {
      o << " " << name;
      any = true;
    }
  if (!any) o << " none (scalar kernels)";
  o << "\nEAFSMC dense kernel: "
    << (f.avx512f && f.fma ? "512-bit (AVX-512F + FMA)"
        : f.avx2 && f.fma  ? "256-bit (AVX2 + FMA)"
                           : "128-bit / scalar")
    << "\n";
#if defined(PAMCTL_HAVE_MVEC)
  o << "vector exp for memberships: glibc libmvec\n";
#else
  o << "vector exp for memberships: not built (scalar exp)\n";
#endif
  return o.str();
}

}  // namespace pamctl
