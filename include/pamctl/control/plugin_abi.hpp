#pragma once
/// @file plugin_abi.hpp
/// The plug-in ABI's descriptor (plugin.hpp fills it in a plug-in, plugin_loader.hpp compares it
/// in pamctl): plain data, so the loader can read any plug-in's before trusting its C++ types.

#include <cstdint>

namespace pamctl {

/// The pamctl version of these headers: the descriptor's pamctl_version on both sides (a plug-in
/// compiled against another pamctl's headers says that one). CMakeLists.txt checks at configure
/// time that it is project(pamctl VERSION ...).
inline constexpr const char* kPluginPamctlVersion = "0.1.0";

/// The plug-in ABI's number: raised when PluginDescriptor, the entry points or the meaning of a
/// row change in a way the fields below do not show.
inline constexpr std::uint32_t kPluginAbi = 1;

/// What makes a plug-in's C++ types compatible with the pamctl that loads it. Plain C layout, so
/// the loader can read (abi, size) of any plug-in before trusting the rest.
struct PluginDescriptor {
  std::uint32_t abi;                  ///< kPluginAbi of the headers it was built with (read first)
  std::uint32_t size;                 ///< sizeof(PluginDescriptor)
  char pamctl_version[24];            ///< the pamctl package it was built against ("0.1.0")
  char compiler[24];                  ///< "gcc 12", "clang 16": the major version decides the C++ ABI's details
  std::uint32_t libstdcxx;            ///< __GLIBCXX__ (libstdc++'s release date), 0 for another library
  std::int32_t cxx11_abi;             ///< _GLIBCXX_USE_CXX11_ABI (std::string's layout), -1 unknown
  std::int32_t asan;                  ///< built with AddressSanitizer (1) or not (0)
  std::int32_t eigen_version;         ///< EIGEN_WORLD_VERSION·10000 + MAJOR·100 + MINOR
  std::int32_t eigen_align;           ///< EIGEN_MAX_STATIC_ALIGN_BYTES (follows -march)
  std::int32_t eigen_malloc_aligned;  ///< EIGEN_MALLOC_ALREADY_ALIGNED (who frees Eigen's heap)
  /// sizeof of the types that cross the boundary, in kPluginSizeNames' order.
  std::uint32_t sizes[8];
};

/// The types whose sizes PluginDescriptor::sizes holds.
inline constexpr const char* kPluginSizeNames[8] = {"std::string",     "std::any",   "std::function", "std::vector",
                                                    "Eigen::VectorXd", "Controller", "Measurement",   "ControllerType"};

}  // namespace pamctl
