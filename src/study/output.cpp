#include "pamctl/study/output.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <stdexcept>

#include "pamctl/error.hpp"
#include "pamctl/version.hpp"

namespace pamctl {

namespace fs = std::filesystem;

namespace {

/// The folder with symbolic links and `.`/`..` resolved as far as it exists.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  return r;
}

/// True when `a` is `b` or one of its parents (both resolved).
bool is_same_or_parent(const fs::path& a, const fs::path& b) {
  auto ai = a.begin(), bi = b.begin();
  for (; ai != a.end(); ++ai, ++bi) {
    if (ai->empty()) continue;  // trailing separator
    if (bi == b.end() || *ai != *bi) return false;
  }
  return true;
}

/// Every regular file below `dir`, as relative generic paths (sorted).
std::set<std::string> files_below(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (!e.is_directory()) out.insert(fs::relative(e.path(), dir).generic_string());
  return out;
}

/// The marker's file list, or an explanation why the folder is not a pamctl result.
bool read_marker(const fs::path& dir, std::set<std::string>& listed, std::string& about) {
  std::ifstream f(dir / kResultMarker, std::ios::binary);
  if (!f) return false;
  try {
    const auto j = nlohmann::json::parse(f);
    for (const auto& x : j.at("files")) listed.insert(x.get<std::string>());
    about = j.value("command", std::string("?")) + " of '" + j.value("label", std::string("?")) + "', written " +
            j.value("created_utc", std::string("?"));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

}  // namespace

TargetCheck classify_output_target(const fs::path& target, bool force, const std::string& option) {
  const std::string q = "'" + target.string() + "'";
  auto refuse = [&](const std::string& why) { return TargetCheck{TargetKind::Refused, option + " " + q + ": " + why}; };
  if (target.empty()) return refuse("empty path");
  const fs::path r = resolved(target);
  std::error_code ec;
  const fs::path cwd = resolved(fs::current_path(ec));
  const char* home = std::getenv("HOME");
  const std::string never =
      "; pamctl never writes over it, with or without --force. Choose a new folder, e.g. -o results/run1";
  if (r == r.root_path()) return refuse("is the root folder" + never);
  if (home && *home && is_same_or_parent(r, resolved(home)))
    return refuse(r == resolved(home) ? "is the home folder" + never : "is a parent of the home folder" + never);
  if (is_same_or_parent(r, cwd))
    return refuse(r == cwd ? "is the working folder" + never : "is a parent of the working folder" + never);
  const auto st = fs::symlink_status(target, ec);
  if (ec || st.type() == fs::file_type::not_found) return {TargetKind::Absent, ""};
  if (st.type() == fs::file_type::symlink) return refuse("is a symbolic link" + never);
  if (st.type() != fs::file_type::directory)
    return refuse("exists and is not a folder (pamctl writes a folder of results)" + never);
  if (fs::is_empty(target, ec) && !ec) return {TargetKind::EmptyFolder, ""};
  std::set<std::string> listed;
  std::string about;
  if (!read_marker(target, listed, about)) {
    std::string first;
    for (const auto& e : fs::directory_iterator(target, ec)) {
      first = e.path().filename().string();
      break;
    }
    return refuse("exists and holds files that pamctl did not write (e.g. '" + first +
                  "'); pamctl replaces only its own results (folders with a " + kResultMarker +
                  " marker), with or without --force. Choose another folder or move these files away");
  }
  listed.insert(kResultMarker);
  for (const auto& f : files_below(target))
    if (!listed.count(f))
      return refuse("is a pamctl result (" + about + ") but now also holds '" + f +
                    "', which pamctl did not write; move that file away or choose another folder");
  if (!force)
    return {TargetKind::PamctlResult, option + " " + q + ": holds a previous pamctl result (" + about +
                                          "); pass --force to replace it, or choose another folder"};
  return {TargetKind::PamctlResult, ""};
}

namespace {
/// "out/" and "out//" name the folder "out".
fs::path without_trailing_separator(fs::path p) {
  while (!p.empty() && !p.has_filename() && p != p.root_path()) p = p.parent_path();
  return p;
}
}  // namespace

OutputDir::OutputDir(fs::path target, bool force, std::string command, std::string label, const std::string& option)
    : target_(without_trailing_separator(std::move(target))),
      command_(std::move(command)),
      label_(std::move(label)),
      option_(option),
      force_(force) {
  const TargetCheck c = classify_output_target(target_, force_, option_);
  if (c.kind == TargetKind::Refused || !c.why.empty()) throw InputError(c.why);
  const fs::path parent = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(option_ + " '" + target_.string() + "': cannot create its parent folder: " + ec.message());
  const std::string base = target_.filename().string();
  // The lock: one writer per target. flock on a lock file beside the target; after locking,
  // the file must still be the one at the path (another process may have removed it).
  lock_path_ = parent / ("." + base + ".lock");
  for (int attempt = 0; attempt < 10; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw InputError(option_ + " '" + target_.string() + "': cannot create the lock file " + lock_path_.string());
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char pid[32] = {0};
      const auto n = ::pread(fd, pid, sizeof pid - 1, 0);
      ::close(fd);
      throw InputError(option_ + " '" + target_.string() + "': another pamctl process" +
                       (n > 0 ? " (pid " + std::string(pid, static_cast<std::size_t>(n)) + ")" : std::string()) +
                       " is writing this folder (lock " + lock_path_.string() +
                       "); wait for it to finish or choose another folder");
    }
    struct stat a {
    }, b{};
    if (::fstat(fd, &a) == 0 && ::stat(lock_path_.c_str(), &b) == 0 && a.st_ino == b.st_ino && a.st_dev == b.st_dev) {
      lock_fd_ = fd;
      break;
    }
    ::close(fd);
  }
  if (lock_fd_ < 0)
    throw InputError(option_ + " '" + target_.string() + "': cannot take the lock " + lock_path_.string());
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(lock_fd_, 0) != 0 || ::pwrite(lock_fd_, pid.data(), pid.size(), 0) < 0) {
    // the pid is only informative
  }
  std::random_device rd;
  for (int i = 0; i < 100 && tmp_.empty(); ++i) {
    auto cand = parent / ("." + base + ".tmp-" + std::to_string(rd() % 1000000));
    if (fs::create_directory(cand, ec)) tmp_ = cand;
  }
  if (tmp_.empty()) {
    release();
    throw std::runtime_error("cannot create a staging folder beside " + target_.string());
  }
}

void OutputDir::release() noexcept {
  if (lock_fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // while still holding it: a waiting process re-checks the inode
    ::close(lock_fd_);
    lock_fd_ = -1;
  }
}

OutputDir::~OutputDir() {
  if (!committed_ && !tmp_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
  release();
}

void OutputDir::commit() {
  nlohmann::ordered_json m;
  m["pamctl"] = version_string();
  m["command"] = command_;
  m["label"] = label_;
  m["created_utc"] = utc_now();
  m["note"] = "pamctl replaces this folder (with --force) only while it holds nothing but these files";
  m["files"] = files_below(tmp_);
  {
    std::ofstream f(tmp_ / kResultMarker, std::ios::binary);
    f << m.dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + (tmp_ / kResultMarker).string());
  }
  const TargetCheck c = classify_output_target(target_, force_, option_);  // again: it may have changed
  if (c.kind == TargetKind::Refused || !c.why.empty()) throw InputError(c.why);
  if (c.kind == TargetKind::Absent) {
    if (::rename(tmp_.c_str(), target_.c_str()) != 0)
      throw std::runtime_error("cannot move the result into " + target_.string() + ": " + std::strerror(errno));
  } else {
    // Swap the complete new result and the old one in one step; the old one ends at the
    // staging name and is removed after.
    fs::path old = tmp_;
    if (::renameat2(AT_FDCWD, tmp_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      if (errno != EINVAL && errno != ENOSYS)
        throw std::runtime_error("cannot replace " + target_.string() + ": " + std::strerror(errno));
      // A file system without RENAME_EXCHANGE: move the old result aside first.
      old = fs::path(tmp_.string() + ".old");
      if (::rename(target_.c_str(), old.c_str()) != 0)
        throw std::runtime_error("cannot replace " + target_.string() + ": " + std::strerror(errno));
      if (::rename(tmp_.c_str(), target_.c_str()) != 0) {
        const int err = errno;
        (void)::rename(old.c_str(), target_.c_str());  // put the previous result back
        throw std::runtime_error("cannot replace " + target_.string() + ": " + std::strerror(err));
      }
    }
    std::error_code ec;
    fs::remove_all(old, ec);  // the previous result
  }
  committed_ = true;
  release();
}

}  // namespace pamctl
