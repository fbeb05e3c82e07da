// `pamctl scope` and `pamctl identify` against hostile input files (issue 31): a device, a FIFO, a
// line without end, a header of too many columns, NUL bytes, numbers out of range. Each is refused
// with exit 2 and a message naming the file (and the line), without blocking and without writing
// anything; `scope` stopped by SIGINT exits 130. Every child runs under a hang guard (killed
// after 60 s, which fails the test), so a reader that blocks cannot hang the suite.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
using pamctl::test::slurp;

constexpr auto kHangGuard = std::chrono::seconds(60);  // not a timing check: only "did not hang"

struct Proc {
  int rc = -1;
  bool hung = false;
  std::string out;
};

using pamctl::testing::spawn_cli;

/// Waits for `pid`; after kHangGuard it is killed and reported as hung.
Proc finish(pid_t pid, const fs::path& log) {
  Proc p;
  const auto end = Clock::now() + kHangGuard;
  int st = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) break;
    if (Clock::now() > end) {
      p.hung = true;
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  p.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  p.out = slurp(log);
  fs::remove(log);
  return p;
}

class CliReaders : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pamctl_readers_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  struct Case {
    std::string what;
    std::vector<std::string> args;
    std::string message;
  };
  /// Each case: exit 2 with `message`, not hung, the folder as it was.
  void expect_refused(const std::vector<Case>& cases) {
    const auto before = pamctl::test::folder_entries(dir_);
    for (const auto& c : cases) {
      SCOPED_TRACE(c.what);
      const Proc p = run(c.args);
      EXPECT_FALSE(p.hung) << "did not end: killed after the hang guard";
      EXPECT_EQ(p.rc, 2) << p.out;
      EXPECT_NE(p.out.find(c.message), std::string::npos) << p.out;
      EXPECT_EQ(pamctl::test::folder_entries(dir_), before) << "something was left behind";
    }
  }
  Proc run(const std::vector<std::string>& args) { return finish(spawn_cli(args, log(), dir_), log()); }
  fs::path log() const { return dir_.parent_path() / (dir_.filename().string() + ".log"); }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  fs::path dir_;
};

}  // namespace

TEST_F(CliReaders, ScopeRefusesWhatIsNotAPamctlLog) {
  ASSERT_EQ(::mkfifo((dir_ / "fifo.csv").c_str(), 0644), 0);
  const std::string d = dir_.string() + "/";
  write("noline.csv", std::string(3u << 20, 'x'));              // no newline: 3 MiB, past the 1 MiB line cap
  write("longrow.csv", "t,q1\n" + std::string(2u << 20, '1'));  // a data row without end
  std::string wide = "t";
  for (int c = 0; c < 5000; ++c) wide += ",c" + std::to_string(c);
  write("wide.csv", wide + "\n0\n");
  write("nul.csv", std::string("t,q1\n0,\0\n", 9));
  write("notlog.csv", "time,q1\n0,0\n");
  write("ctrl.csv", "t,q\x1b[31m1\n0,0\n");
  write("short.csv", "t,q1,q2\n0,0\n");
  write("text.csv", "t,q1\n0,abc\n");
  write("range.csv", "t,q1\n0,1e999\n");
  write("time.csv", "t,q1\nnan,0\n");
  fs::create_directory(dir_ / "run");
  fs::create_directory(dir_ / "fiforun");
  ASSERT_EQ(::mkfifo((dir_ / "fiforun" / "log.csv").c_str(), 0644), 0);
  expect_refused({
      {"/dev/zero",
       {"scope", "/dev/zero", "--port", "0"},
       "/dev/zero: log must be a regular file, but this is a character device"},
      {"a FIFO",
       {"scope", d + "fifo.csv", "--port", "0"},
       d + "fifo.csv: log must be a regular file, but this is a FIFO"},
      {"a run folder whose log.csv is a FIFO",
       {"scope", d + "fiforun", "--port", "0"},
       d + "fiforun/log.csv: log must be a regular file, but this is a FIFO"},
      {"a folder without a log",
       {"scope", d + "run", "--port", "0"},
       d + "run: a folder without log.csv or log.aborted.csv"},
      {"no newline",
       {"scope", d + "noline.csv", "--port", "0"},
       d + "noline.csv:1: not a pamctl log (a line longer than 1 MiB"},
      {"a row without end",
       {"scope", d + "longrow.csv", "--port", "0"},
       d + "longrow.csv:2: not a pamctl log (a line longer than 1 MiB"},
      {"5001 columns",
       {"scope", d + "wide.csv", "--port", "0"},
       d + "wide.csv:1: not a pamctl log (a header of 5001 columns; at most 4096)"},
      {"NUL bytes", {"scope", d + "nul.csv", "--port", "0"}, d + "nul.csv:2: not a pamctl log (not text"},
      {"no t first",
       {"scope", d + "notlog.csv", "--port", "0"},
       d + "notlog.csv:1: not a pamctl log (its header starts with 'time'"},
      {"an escape in a name",
       {"scope", d + "ctrl.csv", "--port", "0"},
       d + "ctrl.csv:1: column 2: column name 'q?[31m1'"},
      {"a short row",
       {"scope", d + "short.csv", "--port", "0"},
       d + "short.csv:2: 2 fields, but the header (line 1) has 3 columns"},
      {"text",
       {"scope", d + "text.csv", "--port", "0"},
       d + "text.csv:2: column 'q1' (column 2): 'abc' is not a number"},
      {"1e999",
       {"scope", d + "range.csv", "--port", "0"},
       d + "range.csv:2: column 'q1' (column 2): '1e999' is out of the range"},
      {"time nan",
       {"scope", d + "time.csv", "--port", "0"},
       d + "time.csv:2: column 't' (column 1): time nan is not a finite number"},
  });
}

// Ctrl-C ends `pamctl scope` with 130, like every subcommand (it had exited 0).
TEST_F(CliReaders, ScopeExits130OnSigint) {
  write("log.csv", "t,q1,u1\n0,0,5\n0.001,0.1,5\n");
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
    const pid_t pid = spawn_cli({"scope", (dir_ / "log.csv").string(), "--port", "0"}, log(), dir_);
    const auto end = Clock::now() + kHangGuard;
    while (slurp(log()).find("(Ctrl-C stops)") == std::string::npos && Clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, sig);
    const Proc p = finish(pid, log());
    EXPECT_FALSE(p.hung);
    EXPECT_EQ(p.rc, 130) << p.out;
    EXPECT_NE(p.out.find("scope of " + (dir_ / "log.csv").string() + ": http://127.0.0.1:"), std::string::npos)
        << p.out;
    EXPECT_NE(p.out.find("pamctl: scope interrupted"), std::string::npos) << p.out;
    EXPECT_EQ(pamctl::test::folder_entries(dir_), std::set<std::string>{"log.csv"});
  }
}

TEST_F(CliReaders, IdentifyRefusesHostileLogs) {
  ASSERT_EQ(::mkfifo((dir_ / "fifo.csv").c_str(), 0644), 0);
  const std::string d = dir_.string() + "/";
  write("p.yaml", "segment: 2\nparameters:\n  muscle.force_scale: {min: 0.5, max: 1.5}\n");
  write("line.csv", "t,u1,q1\n" + std::string(3u << 20, '1'));  // one data line of 3 MiB
  std::string wide = "t,u1,q1";
  for (int c = 0; c < 5000; ++c) wide += ",c" + std::to_string(c);
  write("wide.csv", wide + "\n");
  write("manyfields.csv", "t,u1,q1\n" + std::string(200000, ',') + "\n");
  write("nul.csv", std::string("t,u1,q1\n0,5,0\n0.1,\0,0\n", 22));
  write("range.csv", "t,u1,q1\n0,5,0\n0.1,5,1e999\n");
  write("inf.csv", "t,u1,q1\n0,5,0\n0.1,5,-inf\n");
  const std::vector<std::string> tail{"--params", d + "p.yaml", "--no-plots", "-o", d + "out"};
  auto args = [&](const std::string& log) {
    std::vector<std::string> a{"identify", log};
    a.insert(a.end(), tail.begin(), tail.end());
    return a;
  };
  write("nul.yaml", std::string("segment: 2\0\n", 12));
  write("log.csv", "t,u1,q1\n0,5,0\n0.1,5,0\n");
  expect_refused({
      {"--params /dev/zero",
       {"identify", d + "log.csv", "--params", "/dev/zero", "-o", d + "out"},
       "/dev/zero: identification file must be a regular file, but this is a character device"},
      {"--params FIFO",
       {"identify", d + "log.csv", "--params", d + "fifo.csv", "-o", d + "out"},
       d + "fifo.csv: identification file must be a regular file, but this is a FIFO"},
      {"--params with NUL",
       {"identify", d + "log.csv", "--params", d + "nul.yaml", "-o", d + "out"},
       d + "nul.yaml: not a text file (contains NUL bytes)"},
      {"--columns FIFO",
       {"identify", d + "log.csv", "--params", d + "p.yaml", "--columns", d + "fifo.csv", "-o", d + "out"},
       d + "fifo.csv: column map must be a regular file, but this is a FIFO"},
      {"/dev/zero", args("/dev/zero"), "/dev/zero: log file must be a regular file, but this is a character device"},
      {"a FIFO", args(d + "fifo.csv"), d + "fifo.csv: log file must be a regular file, but this is a FIFO"},
      {"a 3 MiB line", args(d + "line.csv"), d + "line.csv:2: line longer than 1 MiB"},
      {"5003 header fields", args(d + "wide.csv"), d + "wide.csv:1: the header has 5003 fields, more than the 4096"},
      {"200001 fields in a row", args(d + "manyfields.csv"),
       d + "manyfields.csv:2: expected 3 fields like the header (line 1), found 200001"},
      {"NUL bytes", args(d + "nul.csv"), d + "nul.csv:3: not a text file (contains NUL bytes)"},
      {"1e999", args(d + "range.csv"),
       d + "range.csv:3: column 'q1' (column 3): '1e999' is out of the range of a double"},
      {"-inf", args(d + "inf.csv"), d + "inf.csv:3: column 'q1' (column 3): -inf (not a finite number)"},
  });
}
