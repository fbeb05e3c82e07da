#pragma once
/// @file config_reader.hpp
/// Strict, self-documenting YAML section reader used by every scenario loader.
///
/// Each getter reads one key, checks type and range, and records the value it resolved
/// (given or default) into the *effective* configuration, so the config written next to a
/// result is exactly what ran. `finish()` rejects keys nobody read. Every error is an
/// InputError of the form  "FILE:LINE: key 'a.b.c': what is allowed (got X)".

#include <yaml-cpp/yaml.h>

#include <functional>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "pamctl/error.hpp"
#include "pamctl/io/key_hints.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

class ConfigSection {
 public:
  /// `catalogue` (optional, shared by every sub-section) lets finish() suggest where an
  /// unknown key belongs.
  ConfigSection(YAML::Node node, std::string path, std::string file, YAML::Node effective,
                const KeyCatalogue* catalogue = nullptr);

  [[nodiscard]] bool has(const std::string& key) const;
  double number(const std::string& key, double def, Range r = Range::any());
  long integer(const std::string& key, long def, long lo, long hi);
  bool boolean(const std::string& key, bool def);
  std::string text(const std::string& key, const std::string& def);
  std::string choice(const std::string& key, const std::string& def, const std::vector<std::string>& allowed);
  /// A list of numbers; `size` 0 means any non-empty length. With `size` > 0 (one entry per
  /// joint) one number instead of a list is every entry's value (`lambda: 5.9` is [5.9, 5.9] on
  /// two joints; the effective configuration records the list).
  std::vector<double> vector(const std::string& key, const std::vector<double>& def, std::size_t size,
                             Range r = Range::any());
  /// Exactly `size` numbers given as a list (not per joint: one number is refused), required.
  std::vector<double> list(const std::string& key, std::size_t size, Range r = Range::any());
  /// As list, with a default when the key is absent (coordinates, limits, a membership
  /// function's parameters: one number is refused, it would not mean "every entry").
  std::vector<double> list(const std::string& key, const std::vector<double>& def, std::size_t size,
                           Range r = Range::any());
  /// A list of lists of numbers (e.g. step levels per joint).
  std::vector<std::vector<double>> matrix(const std::string& key, const std::vector<std::vector<double>>& def,
                                          std::size_t rows, Range r = Range::any());
  /// A sub-mapping (absent: an empty section whose getters give defaults).
  ConfigSection section(const std::string& key);
  /// True when the key holds a list.
  [[nodiscard]] bool is_list(const std::string& key) const;
  /// A list of mappings, one section per entry (each must be finish()ed by the caller).
  std::vector<ConfigSection> section_list(const std::string& key);
  /// Marks a key as accepted here without reading it (it then appears in "allowed here").
  void allow(const std::string& key) { mark(key); }
  /// Throws for any key that no getter read (listing the keys this section accepts, pointing
  /// out non-ASCII look-alike characters, and suggesting near-miss spellings here and the
  /// sections where a key of that name belongs), for a key given twice, and for a key that
  /// is not plain text.
  void finish() const;

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::string key_path(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  [[nodiscard]] std::string where(const YAML::Node& n) const;
  std::vector<double> read_list(const std::string& key, const std::vector<double>& def, std::size_t size, Range r,
                                bool per_joint);
  void mark(const std::string& key);  ///< key read (or allowed) here
  YAML::Node node_;
  std::string path_, file_;
  YAML::Node eff_;
  const KeyCatalogue* catalogue_ = nullptr;
  mutable std::vector<std::string> read_;
};

}  // namespace pamctl
