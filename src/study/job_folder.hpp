#pragma once
/// @file job_folder.hpp
/// The resumable result folder of a long job: a campaign (campaign.json) or a tuning
/// (tuning.json). Internal to the library (campaign_job.cpp and tune's driver).
///
/// A job's folder holds its inputs, a state file (its fingerprint, whether it is complete) and,
/// while it is incomplete, journal.csv: a header and one row per finished piece of work (a run,
/// an evaluation), appended a whole row at a time and flushed. The staging folder (OutputDir) is
/// such a folder at every instant from the first state on, so an interrupt keeps what is done
/// and `--resume` continues from the journal; a complete job writes its state first, then drops
/// the journal.

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pamctl/study/output.hpp"

namespace pamctl {

/// The kind of job: the names in its messages and files.
struct JobKind {
  const char* noun;        ///< "campaign", "tuning" (messages; the state's key that holds the job's name)
  const char* command;     ///< "campaign", "tune": the result marker's command
  const char* state_file;  ///< "campaign.json", "tuning.json"
  bool refusal_names_job;  ///< the refusal to replace an interrupted result names the job ('NAME')
};

inline constexpr const char* kJobJournal = "journal.csv";

/// Whether `dir` holds a result of this kind: its state file and the result marker.
[[nodiscard]] bool holds_job(const std::filesystem::path& dir, const JobKind& kind);

/// `dir`'s state file parsed, then `read` of it: a JSON error of either (not JSON, a key missing
/// or of another type) is an InputError "FILE: not a NOUN state file (…)".
void read_job_state(const std::filesystem::path& dir, const JobKind& kind,
                    const std::function<void(const nlohmann::json&)>& read);

/// The rules of a job's target `out`: with `resume` it holds a result of the same job (same
/// fingerprint; `check` then says what else must match: a campaign's shard); without, an
/// interrupted result is replaced only when `force`d. Throws InputError saying why. Returns true
/// when `resume` finds the job complete (nothing left to do).
bool check_job_target(const std::filesystem::path& out, const JobKind& kind, const std::string& fingerprint,
                      bool resume, bool force, const std::function<void(const nlohmann::json&)>& check = {});

/// The staging folder of a job (OutputDir, replacing the target when forced or resumed) with its
/// journal.
class JobFolder {
 public:
  JobFolder(const std::filesystem::path& out, bool replace, const JobKind& kind, const std::string& name);
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return out_.path(); }
  [[nodiscard]] OutputDir& output() noexcept { return out_; }
  /// Starts the journal: the header and the rows kept from before (resume).
  void start_journal(const std::string& header, const std::vector<std::string>& rows);
  /// Appends one row (flushed); from here on a second Ctrl-C keeps the staging folder.
  void append(const std::string& row);
  void close_journal() { journal_.close(); }
  /// Writes the state file (atomically).
  void write_state(const std::string& state_text);
  /// The state (incomplete) written and the folder put in place: what `--resume` continues.
  void keep_incomplete(const std::string& state_text);
  /// The state (complete) first, then the journal goes (stopped in between, the result is
  /// complete), then the folder is put in place.
  void complete(const std::string& state_text);

 private:
  JobKind kind_;
  OutputDir out_;
  std::ofstream journal_;
};

}  // namespace pamctl
