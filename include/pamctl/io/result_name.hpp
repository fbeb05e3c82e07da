#pragma once
/// @file result_name.hpp
/// A scenario's `name` is the folder name of its default output (results/<name>/): a plain
/// file name, checked with the other input errors.

#include <cstdio>
#include <string>

namespace pamctl {

/// What is allowed, for messages.
inline constexpr const char* kResultNameRule =
    "a plain folder name of 1 to 100 bytes: no '/', '\\', control characters, not '.' or '..', not starting with "
    "'.' or '-'";

/// Empty when `name` is a plain file name, else what is wrong with it.
inline std::string result_name_problem(const std::string& name) {
  if (name.empty()) return "empty name";
  if (name.size() > 100) return "name of " + std::to_string(name.size()) + " bytes";
  if (name == "." || name == "..") return "'" + name + "' is not a folder name";
  if (name.front() == '.' || name.front() == '-') return "'" + name + "' starts with '" + name.front() + "'";
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '/' || c == '\\') return "'" + name + "' contains '" + c + "'";
    if (u < 0x20 || u == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "0x%02x", u);
      return std::string("the name contains the control character ") + b;
    }
  }
  return "";
}

}  // namespace pamctl
