/// @file job_folder.cpp
/// The resumable job folder (job_folder.hpp): state, journal, resume rules, staging.

#include "job_folder.hpp"

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/study/run.hpp"

namespace fs = std::filesystem;

namespace pamctl {

bool holds_job(const fs::path& dir, const JobKind& kind) {
  return fs::is_regular_file(fs::symlink_status(dir / kind.state_file)) &&
         fs::is_regular_file(fs::symlink_status(dir / kResultMarker));
}

void read_job_state(const fs::path& dir, const JobKind& kind, const std::function<void(const nlohmann::json&)>& read) {
  const fs::path f = dir / kind.state_file;
  const std::string text = read_input_bytes(f, std::string(kind.noun) + " state", 1u << 30);
  try {
    read(nlohmann::json::parse(text));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(f.string() + ": not a " + kind.noun + " state file (" + e.what() + ")");
  }
}

bool check_job_target(const fs::path& out, const JobKind& kind, const std::string& fingerprint, bool resume, bool force,
                      const std::function<void(const nlohmann::json&)>& check) {
  const bool has_state = holds_job(out, kind);
  const std::string noun = kind.noun;
  bool complete = false;
  if (resume) {
    if (!has_state)
      throw InputError(out.string() + ": --resume continues an interrupted " + noun + ", but this is not a pamctl " +
                       noun + " result (no " + kind.state_file + ")");
    read_job_state(out, kind, [&](const nlohmann::json& st) {
      if (st.at("fingerprint").get<std::string>() != fingerprint)
        throw InputError(out.string() + ": holds " + noun + " '" + st.at(noun).get<std::string>() +
                         "' with other settings (file or base scenario changed): --resume continues only the same " +
                         noun + "; run it anew with --force");
      complete = st.at("complete").get<bool>();
      if (check) check(st);
    });
  } else if (has_state && !force) {
    std::string name;
    read_job_state(out, kind, [&](const nlohmann::json& st) {
      complete = st.at("complete").get<bool>();
      name = st.at(noun).get<std::string>();
    });
    if (!complete)
      throw InputError(out.string() + ": holds an interrupted " + noun +
                       (kind.refusal_names_job ? " ('" + name + "')" : std::string()) +
                       ": continue it with --resume, or replace it with --force");
    return false;  // a complete earlier result: OutputDir replaces it only when forced
  }
  return complete;
}

JobFolder::JobFolder(const fs::path& out, bool replace, const JobKind& kind, const std::string& name)
    : kind_(kind), out_(out, replace, kind.command, name) {}

void JobFolder::start_journal(const std::string& header, const std::vector<std::string>& rows) {
  journal_.open(out_.path() / kJobJournal, std::ios::binary);
  journal_ << header << "\n";
  for (const auto& r : rows) journal_ << r << "\n";
  journal_.flush();
  if (!journal_) throw std::runtime_error((out_.path() / kJobJournal).string() + ": cannot write the journal");
}

void JobFolder::append(const std::string& row) {
  journal_ << row << "\n" << std::flush;
  if (!journal_) throw std::runtime_error((out_.path() / kJobJournal).string() + ": cannot write the journal");
  out_.keep_on_fast_exit(true);
}

void JobFolder::write_state(const std::string& state_text) {
  write_text_file_atomic(out_.path() / kind_.state_file, state_text);
}

void JobFolder::keep_incomplete(const std::string& state_text) {
  write_state(state_text);
  out_.commit();
}

void JobFolder::complete(const std::string& state_text) {
  write_state(state_text);
  fs::remove(out_.path() / kJobJournal);
  out_.commit();
}

}  // namespace pamctl
