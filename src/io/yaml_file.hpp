#pragma once
/// @file yaml_file.hpp
/// The preamble every YAML input file shares (scenario, campaign and tuning files): the file
/// read within limits (read_text_input: a regular file, bounded, no NUL bytes), the folder its
/// relative paths resolve from, and yaml-cpp's complaint as "FILE:LINE: YAML syntax error: …".
/// Internal to the library.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace pamctl::io {

/// A YAML input file's text, read within `max_bytes` (read_text_input names the file otherwise;
/// `what`: "campaign file").
struct YamlFile {
  std::string text;
  std::string source;              ///< the file as named (messages: "FILE:LINE: …")
  std::filesystem::path base_dir;  ///< its folder ("." for a bare name): where `base:` and other paths resolve
};
[[nodiscard]] YamlFile read_yaml_file(const std::filesystem::path& file, const std::string& what,
                                      std::uintmax_t max_bytes);

/// "SOURCE:LINE: YAML syntax error: MSG" of a yaml-cpp exception.
[[noreturn]] void throw_yaml_syntax(const std::string& source, const YAML::Exception& ex);

/// The text's (first) document, YAML::Load; `before` (a check of the text that may throw
/// yaml-cpp's exceptions too: a campaign counts its values first) runs first. A syntax error is
/// an InputError worded by throw_yaml_syntax.
[[nodiscard]] YAML::Node load_yaml(const std::string& text, const std::string& source,
                                   const std::function<void()>& before = {});

}  // namespace pamctl::io
