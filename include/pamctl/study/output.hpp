#pragma once
/// @file output.hpp
/// Output safety: pamctl deletes only what it created.
///
/// Every result folder that pamctl writes (run, compare, reproduce, soak) carries a marker file,
/// `.pamctl-result.json`, that lists every file of the result. An output target is accepted
/// when it does not exist, is an empty folder, or (with `force`) is a previous pamctl result
/// that holds nothing but the files its marker lists. A file, a symbolic link, a folder of
/// other files, `/`, the home folder, the working folder or any of their parents are refused,
/// with or without `force`, by an InputError (exit 2) that says how to proceed.
///
/// Writing is staged: the result is built in a hidden sibling folder (`.NAME.tmp-*`) and put in
/// place only when complete. A previous result is swapped out atomically (renameat2
/// RENAME_EXCHANGE) and only then removed, so a crash at any moment leaves either the old or
/// the new complete result under the target name. A lock file beside the target
/// (`.NAME.lock`, flock) makes a second process that writes the same target fail at once.

#include <filesystem>
#include <string>

namespace pamctl {

/// Name of the marker file inside every pamctl result folder.
inline constexpr const char* kResultMarker = ".pamctl-result.json";

/// What a target folder is, as far as output safety is concerned.
enum class TargetKind {
  Absent,        ///< does not exist: written fresh
  EmptyFolder,   ///< an empty folder: replaced
  PamctlResult,  ///< a previous pamctl result holding only its listed files: replaced with force
  Refused,       ///< anything else
};

struct TargetCheck {
  TargetKind kind = TargetKind::Refused;
  std::string why;  ///< for Refused (and PamctlResult without force): the message
};

/// Classifies `target` (no side effects). `option` names the command-line option or key that
/// chose it, for messages ("-o" or "the scenario name").
TargetCheck classify_output_target(const std::filesystem::path& target, bool force, const std::string& option = "-o");

/// A result folder being written: checked, locked and staged at construction; put in place by
/// commit(). Destroying it uncommitted (an error, an interrupt) removes the staging folder and
/// leaves the target untouched.
class OutputDir {
 public:
  /// `command` ("run", "compare", ...) and `label` (scenario name) go into the marker.
  OutputDir(std::filesystem::path target, bool force, std::string command, std::string label,
            const std::string& option = "-o");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// The staging folder: write every file here.
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return tmp_; }
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  /// Writes the marker (listing every file of the staging folder) and puts the result in place,
  /// replacing a previous result (re-checked now) only after the new one is complete.
  void commit();

 private:
  void release() noexcept;
  std::filesystem::path target_, tmp_, lock_path_;
  std::string command_, label_, option_;
  bool force_ = false, committed_ = false;
  int lock_fd_ = -1;
};

}  // namespace pamctl
