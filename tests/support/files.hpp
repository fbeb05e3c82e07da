#pragma once
/// @file files.hpp
/// File helpers shared by the tests.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pamctl::test {

/// The whole file as bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace pamctl::test
