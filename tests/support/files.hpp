#pragma once
/// @file files.hpp
/// File helpers shared by the tests.

#include <filesystem>
#include <fstream>
#include <set>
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

/// The names of every entry of `dir`, hidden ones too (for "nothing left behind").
inline std::set<std::string> folder_entries(const std::filesystem::path& dir) {
  std::set<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

}  // namespace pamctl::test
