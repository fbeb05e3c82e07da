#pragma once
/// @file key_hints.hpp
/// "Did you mean" for a key no getter read (io/config_reader.hpp's ConfigSection::finish): the
/// key with its look-alike characters read as ASCII (text_hints.hpp), a near miss among the
/// section's own keys, or the sections where a key of that name belongs — from a KeyCatalogue,
/// every key path a family of documents can hold, gathered by recording the keys a probe reads.

#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace pamctl {

/// Every key path a family of documents can hold ("simulation.duration", list entries as
/// "plant.disturbances[].start"), for "did you mean 'simulation.duration'?" on a key given in
/// the wrong section. Gathered once, on first use, by running `probe` (which must read valid
/// documents that together reach every reader) and recording each key the getters read.
class KeyCatalogue {
 public:
  explicit KeyCatalogue(std::function<void()> probe) : probe_(std::move(probe)) {}
  /// Sorted, without duplicates. Throws what the probe throws (a bug: probes are valid).
  [[nodiscard]] const std::vector<std::string>& paths() const;

 private:
  std::function<void()> probe_;
  mutable std::once_flag once_;
  mutable std::vector<std::string> paths_;
};

/// Records a key path a getter read ("plant.disturbances[2].start"), in the catalogue's form
/// ("plant.disturbances[].start"), while a KeyCatalogue runs its probe on this thread; else nothing.
void record_key_read(const std::string& key_path);

/// The text an unknown-key error ends with ("; did you mean 'simulation.duration'?", or a note on
/// look-alike characters; empty when there is no hint) for `key` of the section at
/// `section_path` ("" at the top level) whose keys are `known`; `catalogue` may be null.
[[nodiscard]] std::string unknown_key_hint(const std::string& key, const std::string& section_path,
                                           const std::vector<std::string>& known, const KeyCatalogue* catalogue);

}  // namespace pamctl
