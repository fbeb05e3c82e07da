#pragma once
/// @file assets.hpp
/// The live scope's page, embedded at build time: cmake/embed_web.cmake writes the table from
/// web/ (scope.html served as /, the others under their file names) into the build tree.

#include <cstddef>

namespace pamctl::live::detail {

struct Asset {
  const char* url;
  const char* mime;
  const unsigned char* data;
  std::size_t size;
};
extern const Asset kAssets[];
extern const std::size_t kAssetCount;

}  // namespace pamctl::live::detail
