/// @file yaml_file.cpp
/// The YAML input files' shared preamble (yaml_file.hpp).

#include "yaml_file.hpp"

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"

namespace pamctl::io {

YamlFile read_yaml_file(const std::filesystem::path& file, const std::string& what, std::uintmax_t max_bytes) {
  YamlFile f;
  f.text = read_text_input(file, what, max_bytes);
  f.source = file.string();
  f.base_dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  return f;
}

void throw_yaml_syntax(const std::string& source, const YAML::Exception& ex) {
  throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
}

YAML::Node load_yaml(const std::string& text, const std::string& source, const std::function<void()>& before) {
  try {
    if (before) before();
    return YAML::Load(text);
  } catch (const YAML::Exception& ex) {
    throw_yaml_syntax(source, ex);
  }
}

}  // namespace pamctl::io
