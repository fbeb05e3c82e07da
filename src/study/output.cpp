#include "pamctl/study/output.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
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
#include <vector>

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

/// The marker's fields but its file list (commit() adds "files"; the fast path writes them).
nlohmann::ordered_json marker_head(const std::string& command, const std::string& label) {
  nlohmann::ordered_json m;
  m["pamctl"] = version_string();
  m["command"] = command;
  m["label"] = label;
  m["created_utc"] = utc_now();
  m["note"] = "pamctl replaces this folder (with --force) only while it holds nothing but these files";
  return m;
}

}  // namespace

// ---- the second signal's fast path --------------------------------------------------------
//
// Every OutputDir being written has a slot here: fixed buffers, written before the slot is
// armed, so that the signal handler of a second SIGINT/SIGTERM (on_fatal_signal_cleanup) can
// remove or keep the staging folder and remove the lock with async-signal-safe system calls
// only (openat, getdents64, unlinkat, write, renameat2, no allocation, no locks).
namespace {

constexpr std::size_t kSlots = 8, kPathMax = 4096, kPrefixMax = 2048;
enum SlotState : int { kFree = 0, kFilling = 1, kArmed = 2, kOwned = 3 };

struct StagingSlot {
  std::atomic<int> state{kFree};
  std::atomic<bool> keep{false};
  char tmp[kPathMax] = {0}, target[kPathMax] = {0}, lock[kPathMax] = {0};
  char marker_prefix[kPrefixMax] = {0};  ///< the marker up to and including `"files": [`
};
std::array<StagingSlot, kSlots> g_slots;

bool copy_path(char* dst, const std::string& src, std::size_t cap) {
  if (src.size() + 1 > cap) return false;
  std::memcpy(dst, src.c_str(), src.size() + 1);
  return true;
}

/// Calls f(name, is_dir) for every entry of the directory `fd` but "." and ".." (getdents64
/// into a buffer on the stack; the entry's type from d_type, or fstatat where the file system
/// does not give it). Returns whether there was an entry. Async-signal-safe.
template <class F>
bool for_each_entry(int fd, F&& f) noexcept {
  alignas(8) char buf[4096];
  bool any = false;
  for (;;) {
    const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
    if (n <= 0) return any;
    for (long off = 0; off < n;) {
      const auto* d = reinterpret_cast<const struct dirent64*>(buf + off);
      off += d->d_reclen;
      const char* name = d->d_name;
      if (name[0] == '.' && (name[1] == 0 || (name[1] == '.' && name[2] == 0))) continue;
      any = true;
      bool is_dir = d->d_type == DT_DIR;
      if (d->d_type == DT_UNKNOWN) {
        struct stat st {};
        is_dir = ::fstatat(fd, name, &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISDIR(st.st_mode);
      }
      f(name, is_dir);
    }
  }
}

/// Removes every entry of the directory `fd` refers to (closes it), `depth` levels at most.
void remove_below_fd(int fd, int depth) noexcept {
  for (int pass = 0; pass < 4; ++pass) {  // entries created meanwhile by a worker thread
    (void)::lseek(fd, 0, SEEK_SET);
    const bool any = for_each_entry(fd, [&](const char* name, bool is_dir) {
      if (is_dir && depth > 0) {
        const int sub = ::openat(fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
        if (sub >= 0) remove_below_fd(sub, depth - 1);
        (void)::unlinkat(fd, name, AT_REMOVEDIR);
      } else {
        (void)::unlinkat(fd, name, 0);
      }
    });
    if (!any) break;
  }
  ::close(fd);
}

void remove_tree_signal_safe(const char* path) noexcept {
  const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd >= 0) remove_below_fd(fd, 16);
  (void)::rmdir(path);
}

void write_all(int fd, const char* p, std::size_t n) noexcept {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w <= 0) return;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

/// Writes `"rel/name"` for every regular file below the directory `fd` (closes it). Names that
/// would need JSON escaping are written with their bytes as \u00XX.
void list_files_json(int out, int fd, char* rel, std::size_t rel_len, bool& first, int depth) noexcept {
  (void)for_each_entry(fd, [&](const char* name, bool is_dir) {
    if (depth == 0 && std::strcmp(name, kResultMarker) == 0) return;
    const std::size_t len = std::strlen(name);
    if (rel_len + len + 2 > kPathMax) return;
    std::memcpy(rel + rel_len, name, len + 1);
    if (is_dir) {
      if (depth >= 16) return;
      const int sub = ::openat(fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
      if (sub < 0) return;
      rel[rel_len + len] = '/';
      rel[rel_len + len + 1] = 0;
      list_files_json(out, sub, rel, rel_len + len + 1, first, depth + 1);
      return;
    }
    write_all(out, first ? "\n  \"" : ",\n  \"", first ? 4 : 5);
    first = false;
    for (const char* c = rel; *c; ++c) {
      const auto u = static_cast<unsigned char>(*c);
      if (u < 0x20 || u == '"' || u == '\\' || u >= 0x7f) {
        constexpr char hex[] = "0123456789abcdef";
        const char e[6] = {'\\', 'u', '0', '0', hex[u >> 4], hex[u & 15]};
        write_all(out, e, 6);
      } else {
        write_all(out, c, 1);
      }
    }
    write_all(out, "\"", 1);
  });
  ::close(fd);
}

/// Keeps a staging folder as the result: its marker lists what is there now; then it is moved
/// to the target (an earlier result there is swapped out and removed).
void keep_signal_safe(StagingSlot& s) noexcept {
  const int dir = ::open(s.tmp, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (dir < 0) return;
  const int m = ::openat(dir, kResultMarker, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (m < 0) {
    ::close(dir);
    remove_tree_signal_safe(s.tmp);
    return;
  }
  write_all(m, s.marker_prefix, std::strlen(s.marker_prefix));
  char rel[kPathMax] = {0};
  bool first = true;
  list_files_json(m, ::dup(dir), rel, 0, first, 0);
  write_all(m, "\n ]\n}\n", 6);
  ::close(m);
  ::close(dir);
  if (::syscall(SYS_renameat2, AT_FDCWD, s.tmp, AT_FDCWD, s.target, RENAME_NOREPLACE) == 0) return;
  if (::syscall(SYS_renameat2, AT_FDCWD, s.tmp, AT_FDCWD, s.target, RENAME_EXCHANGE) == 0) {
    remove_tree_signal_safe(s.tmp);  // the earlier result, now at the staging name
    return;
  }
  remove_tree_signal_safe(s.tmp);  // cannot put it in place: leave nothing behind
}

}  // namespace

void on_fatal_signal_cleanup() noexcept {
  for (auto& s : g_slots) {
    int armed = kArmed;
    if (!s.state.compare_exchange_strong(armed, kOwned)) {
      // The normal path owns it (committing or removing it now): leave the folder to it, but
      // do not leave the lock behind.
      if (armed == kOwned && s.lock[0]) (void)::unlink(s.lock);
      continue;
    }
    if (s.keep.load())
      keep_signal_safe(s);
    else
      remove_tree_signal_safe(s.tmp);
    (void)::unlink(s.lock);
  }
}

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
  remove_stale_staging(parent, base);
  std::random_device rd;
  for (int i = 0; i < 100 && tmp_.empty(); ++i) {
    auto cand = parent / ("." + base + ".tmp-" + std::to_string(rd() % 1000000));
    if (fs::create_directory(cand, ec)) tmp_ = cand;
  }
  if (tmp_.empty()) {
    release();
    throw std::runtime_error("cannot create a staging folder beside " + target_.string());
  }
  arm_fast_path();
}

void OutputDir::remove_stale_staging(const fs::path& parent, const std::string& base) {
  // We hold the lock: a staging folder of this target that is still there belongs to a process
  // that died (or was killed) before it could remove it.
  const std::string prefix = "." + base + ".tmp-";
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > prefix.size() && n.compare(0, prefix.size(), prefix) == 0) stale.push_back(e.path());
  }
  for (const auto& p : stale) fs::remove_all(p, ec);
}

void OutputDir::arm_fast_path() noexcept {
  for (std::size_t i = 0; i < g_slots.size(); ++i) {
    int free = kFree;
    if (!g_slots[i].state.compare_exchange_strong(free, kFilling)) continue;
    StagingSlot& sl = g_slots[i];
    try {
      std::error_code ec;
      std::string prefix = marker_head(command_, label_).dump(1);
      prefix.resize(prefix.size() - 2);  // "\n}"
      prefix += ",\n \"files\": [";
      const bool ok = copy_path(sl.tmp, fs::absolute(tmp_, ec).string(), kPathMax) &&
                      copy_path(sl.target, fs::absolute(target_, ec).string(), kPathMax) &&
                      copy_path(sl.lock, fs::absolute(lock_path_, ec).string(), kPathMax) &&
                      copy_path(sl.marker_prefix, prefix, kPrefixMax);
      if (!ok) {
        sl.state.store(kFree);
        return;
      }
    } catch (...) {
      sl.state.store(kFree);
      return;
    }
    sl.keep.store(false);
    slot_ = static_cast<int>(i);
    sl.state.store(kArmed);
    return;
  }
}

void OutputDir::keep_on_fast_exit(bool keep) noexcept {
  if (slot_ >= 0) g_slots[static_cast<std::size_t>(slot_)].keep.store(keep);
}

void OutputDir::disarm_fast_path() noexcept {
  if (slot_ < 0) return;
  StagingSlot& sl = g_slots[static_cast<std::size_t>(slot_)];
  int armed = kArmed;
  sl.state.compare_exchange_strong(armed, kOwned);  // from now on the normal path removes or commits
}

void OutputDir::free_slot() noexcept {
  if (slot_ < 0) return;
  g_slots[static_cast<std::size_t>(slot_)].state.store(kFree);
  slot_ = -1;
}

void OutputDir::release() noexcept {
  if (lock_fd_ >= 0) {
    ::unlink(lock_path_.c_str());  // while still holding it: a waiting process re-checks the inode
    ::close(lock_fd_);
    lock_fd_ = -1;
  }
}

OutputDir::~OutputDir() {
  disarm_fast_path();
  if (!committed_ && !tmp_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
  release();
  free_slot();
}

void OutputDir::commit() {
  nlohmann::ordered_json m = marker_head(command_, label_);
  m["files"] = files_below(tmp_);
  {
    std::ofstream f(tmp_ / kResultMarker, std::ios::binary);
    f << m.dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + (tmp_ / kResultMarker).string());
  }
  const TargetCheck c = classify_output_target(target_, force_, option_);  // again: it may have changed
  if (c.kind == TargetKind::Refused || !c.why.empty()) throw InputError(c.why);
  disarm_fast_path();  // a second signal from here on leaves the folders to this path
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
  free_slot();
}

}  // namespace pamctl
