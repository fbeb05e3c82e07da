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
/// Interrupts: the first SIGINT/SIGTERM unwinds (the staging folder removed, or a resumable
/// partial result committed by campaign and tune); a second one takes the signal-safe fast path
/// (on_fatal_signal_cleanup) and exits at once.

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

/// The fast path of a second SIGINT/SIGTERM, for the signal handler just before it calls
/// _exit: every OutputDir being written has its staging folder removed (or kept, see
/// OutputDir::keep_on_fast_exit) and its lock file unlinked. Async-signal-safe: system calls on
/// buffers prepared when the OutputDir was made; no allocation, no locks. A staging folder that
/// still stays behind (the process was killed with SIGKILL) is removed by the next writer of the
/// same target, which holds the lock and so knows that its owner is gone.
void on_fatal_signal_cleanup() noexcept;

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
  /// What a second SIGINT/SIGTERM (on_fatal_signal_cleanup) does with the staging folder: by
  /// default it is removed; with `keep` it is put in place as it is, with a marker listing what
  /// it holds then. A caller that keeps must hold the staging folder in a state that the next
  /// run accepts (a resumable result: state file and journal) from this call on.
  void keep_on_fast_exit(bool keep) noexcept;

 private:
  void release() noexcept;
  void remove_stale_staging(const std::filesystem::path& parent, const std::string& base);
  void arm_fast_path() noexcept;
  void disarm_fast_path() noexcept;
  void free_slot() noexcept;
  int slot_ = -1;  ///< this folder's slot for the signal handler's fast path, -1: none
  std::filesystem::path target_, tmp_, lock_path_;
  std::string command_, label_, option_;
  bool force_ = false, committed_ = false;
  int lock_fd_ = -1;
};

}  // namespace pamctl
