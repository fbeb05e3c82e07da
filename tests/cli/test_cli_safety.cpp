// The command-line tool against hostile output targets, interrupts and bad command lines: the
// documented exit codes (0 ok, 2 bad input or usage, 3 aborted, 130 interrupted), nothing of the
// user's destroyed, nothing left behind.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;

namespace {

using pamctl::test::slurp;

struct Proc {
  int rc = -1;
  std::string out;
};

using pamctl::testing::spawn_cli;

int wait_rc(pid_t pid) {
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

Proc run_in(const fs::path& cwd, const std::vector<std::string>& args) {
  const fs::path log = cwd / ".cli.log";
  const pid_t pid = spawn_cli(args, log, cwd);
  Proc p;
  p.rc = wait_rc(pid);
  p.out = slurp(log);
  fs::remove(log);
  return p;
}

/// Processes (other than the test) whose command line mentions `needle`.
std::vector<std::string> processes_mentioning(const std::string& needle) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(needle) != std::string::npos) out.push_back(pid + ": " + cmd);
  }
  return out;
}

class CliSafety : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pamctl_safety_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::copy(fs::path(PAMCTL_SOURCE_DIR) / "scenarios", dir_ / "scenarios", fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(dir_); }
  /// Every entry of dir_ (hidden ones too), for "nothing left behind".
  static std::set<std::string> entries(const fs::path& d) { return pamctl::test::folder_entries(d); }
  fs::path dir_;
};

TEST_F(CliSafety, HostileOutputTargetsAreRefusedAndTouchNothing) {
  std::ofstream(dir_ / "precious.txt") << "do not delete";
  fs::create_directory(dir_ / "foreign");
  std::ofstream(dir_ / "foreign" / "thesis.tex") << "years of work";
  std::ofstream(dir_ / "dotdot.yaml") << "name: ..\nsimulation: {duration: 2}\n";
  std::ofstream(dir_ / "abs.yaml") << "name: " << (dir_ / "foreign").string() << "\nsimulation: {duration: 2}\n";
  std::ofstream(dir_ / "ctrl.yaml") << "name: \"a\\x01b\"\n";
  const std::set<std::string> before = entries(dir_);
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"run", "-o", ".", "--no-plots"}, "is the working folder"},
      {{"run", "-o", ".", "--no-plots", "--force"}, "is the working folder"},
      {{"run", "-o", "..", "--no-plots", "--force"}, "is a parent of the working folder"},
      {{"run", "-o", "/", "--no-plots", "--force"}, "is the root folder"},
      {{"run", "-o", "precious.txt", "--no-plots", "--force"}, "is not a folder"},
      {{"run", "-o", "foreign", "--no-plots"}, "did not write (e.g. 'thesis.tex')"},
      {{"run", "-o", "foreign", "--no-plots", "--force"}, "did not write (e.g. 'thesis.tex')"},
      {{"compare", "-o", "foreign", "--no-plots", "--force"}, "did not write"},
      {{"reproduce", "-o", "foreign", "--no-figures", "--force"}, "did not write"},
      {{"soak", "-o", "foreign", "--duration", "20", "--force"}, "did not write"},
      {{"soak", "-o", "short", "--duration", "5"}, "--duration 5: must be longer than the scenario's metrics.from"},
      {{"run", "dotdot.yaml", "--no-plots"}, "dotdot.yaml:1: key 'name': '..' is not a folder name"},
      {{"run", "abs.yaml", "--no-plots"}, "abs.yaml:1: key 'name'"},
      {{"run", "ctrl.yaml", "--no-plots"}, "control character 0x01"},
  };
  for (const auto& c : cases) {
    const Proc p = run_in(dir_, c.args);
    EXPECT_EQ(p.rc, 2) << c.args[0] << " " << c.args[2] << ": " << p.out;
    EXPECT_NE(p.out.find(c.message), std::string::npos) << p.out;
  }
  EXPECT_EQ(entries(dir_), before);
  EXPECT_EQ(slurp(dir_ / "precious.txt"), "do not delete");
  EXPECT_EQ(slurp(dir_ / "foreign" / "thesis.tex"), "years of work");
  EXPECT_EQ(entries(dir_ / "foreign"), std::set<std::string>{"thesis.tex"});
}

TEST_F(CliSafety, APreviousResultIsReplacedOnlyWithForce) {
  std::ofstream(dir_ / "short.yaml") << "simulation: {duration: 2}\nmetrics: {from: 0.5}\n";
  Proc p = run_in(dir_, {"run", "short.yaml", "--no-plots"});
  ASSERT_EQ(p.rc, 0) << p.out;
  ASSERT_TRUE(fs::exists(dir_ / "results" / "short" / "log.csv")) << "a scenario without name: is named after its file";
  const std::string log = slurp(dir_ / "results" / "short" / "log.csv");
  p = run_in(dir_, {"run", "short.yaml", "--no-plots", "--controller", "pid"});
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("pass --force to replace it"), std::string::npos) << p.out;
  EXPECT_EQ(slurp(dir_ / "results" / "short" / "log.csv"), log);
  p = run_in(dir_, {"run", "short.yaml", "--no-plots", "--controller", "pid", "--force"});
  EXPECT_EQ(p.rc, 0) << p.out;
  EXPECT_NE(slurp(dir_ / "results" / "short" / "log.csv"), log);
  EXPECT_NE(slurp(dir_ / "results" / "short" / "config.yaml").find("type: pid"), std::string::npos);
  EXPECT_EQ(entries(dir_ / "results"), std::set<std::string>{"short"});
}

TEST_F(CliSafety, TwoWritersOfOneFolderTheSecondIsRefused) {
  // A long soak holds the folder; a run into the same folder meanwhile is refused at once.
  const pid_t first = spawn_cli({"soak", "--duration", "3600", "-o", "shared", "-q"}, dir_ / "first.log", dir_);
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(dir_ / ".shared.lock") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(fs::exists(dir_ / ".shared.lock"));
  const Proc second = run_in(dir_, {"run", "-o", "shared", "--no-plots", "--force"});
  EXPECT_EQ(second.rc, 2) << second.out;
  EXPECT_NE(second.out.find("another pamctl process (pid " + std::to_string(first) + ")"), std::string::npos)
      << second.out;
  ::kill(first, SIGTERM);
  EXPECT_EQ(wait_rc(first), 130) << slurp(dir_ / "first.log");
  EXPECT_EQ(entries(dir_), (std::set<std::string>{"first.log", "scenarios"}));
}

// SIGINT / SIGTERM at several moments of every long command: exit 130, "interrupted", no result,
// no staging folder, no lock file, no gnuplot left running; a previous result survives intact.
// Each moment is counted from a sign that the work is under way (the output lock, or the
// staging folder's figures/), not from the start: a sanitizer build may take a second to reach
// main() on a loaded machine.
TEST_F(CliSafety, InterruptsLeaveNothingBehind) {
  const auto figures_started = [&] {
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().rfind(".out.tmp-", 0) == 0 && fs::exists(e.path() / "figures")) return true;
    return false;
  };
  const auto locked = [&] { return fs::exists(dir_ / ".out.lock"); };
  const auto wait_for = [](const std::function<bool()>& ready) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!ready() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return ready();
  };
  struct Case {
    std::vector<std::string> args;
    bool at_figures;  ///< else: once the output is locked
    double after_s;
    int signal;
    std::string moment;
  };
  const std::vector<Case> cases{
      {{"reproduce", "-o", "out"}, false, 0.0, SIGINT, "first runs"},
      {{"reproduce", "-o", "out"}, false, 0.5, SIGTERM, "simulations"},
      // (without the campaigns, which would come first and take most of the time to the figures)
      {{"reproduce", "-o", "out", "--no-noise", "--no-campaign", "--no-faults"},
       true,
       0.3,
       SIGINT,
       "figures (gnuplot children)"},
      {{"reproduce", "-o", "out", "--noise-only"}, false, 0.5, SIGTERM, "noise-robustness runs"},
      {{"compare", "scenarios/soak/eafsmc-rig-1h.yaml", "--controllers", "smc,pid", "-o", "out"},
       false,
       0.3,
       SIGINT,
       "first controller"},
      {{"soak", "-o", "out"}, false, 0.3, SIGTERM, "simulation"},
      {{"run", "scenarios/soak/eafsmc-rig-1h.yaml", "-o", "out"}, false, 0.2, SIGINT, "simulation"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args[0] + " interrupted during " + c.moment);
    const pid_t pid = spawn_cli(c.args, dir_ / "run.log", dir_);
    EXPECT_TRUE(wait_for(c.at_figures ? std::function<bool()>(figures_started) : std::function<bool()>(locked)));
    std::this_thread::sleep_for(std::chrono::duration<double>(c.after_s));
    ::kill(pid, c.signal);
    EXPECT_EQ(wait_rc(pid), 130) << slurp(dir_ / "run.log");
    EXPECT_NE(slurp(dir_ / "run.log").find("interrupted"), std::string::npos) << slurp(dir_ / "run.log");
    EXPECT_EQ(entries(dir_), (std::set<std::string>{"run.log", "scenarios"}));
    EXPECT_EQ(processes_mentioning(dir_.string() + "/.out.tmp"), std::vector<std::string>{});
  }
  // An interrupted --force replacement keeps the previous result as it was.
  ASSERT_EQ(run_in(dir_, {"run", "-o", "out", "--no-plots"}).rc, 0);
  const std::string log = slurp(dir_ / "out" / "log.csv");
  const pid_t pid = spawn_cli({"reproduce", "-o", "out", "--force"}, dir_ / "run.log", dir_);
  EXPECT_TRUE(wait_for(locked));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_rc(pid), 130);
  EXPECT_EQ(slurp(dir_ / "out" / "log.csv"), log);
  EXPECT_EQ(entries(dir_), (std::set<std::string>{"run.log", "scenarios", "out"}));
}

TEST_F(CliSafety, ExitCodesFollowTheTable) {
  std::ofstream(dir_ / "bad.yaml") << "simulation:\n  period: -1\n";
  const fs::path literal = fs::path(PAMCTL_SOURCE_DIR) / "scenarios" / "paper-eafsmc-literal.yaml";
  struct Case {
    std::vector<std::string> args;
    int rc;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"run", "-o", "ok", "--no-plots"}, 0, "results in ok"},
      {{"--version"}, 0, "pamctl 0.1.0"},
      {{"--help"}, 0, "Exit status: 0 ok, 2 bad input"},
      {{"run", "bad.yaml", "-o", "bad"}, 2, "bad.yaml:2: key 'simulation.period'"},
      {{}, 2, "A subcommand is required"},
      {{"frobnicate"},
       2,
       "unknown subcommand 'frobnicate' (allowed: run select-k compare soak controllers reproduce rt scope "
       "plant-server "
       "identify campaign"},  // (later subcommands follow)
      {{"run", "--bogus"}, 2, "--bogus"},
      {{"soak", "--duration", "nan"}, 2, "--duration: expected a finite number in (0, 1e+07] (got 'nan')"},
      {{"soak", "--duration", "-5"}, 2, "--duration"},
      {{"soak", "--duration", "abc"}, 2, "expected a number (got 'abc')"},
      {{"select-k", "--k-trial", "inf", "1"}, 2, "--k-trial"},
      {{"compare", "--controllers", "smc,lqr"}, 2, "unknown controller 'lqr'"},
      {{"run", "--controller", "lqr"}, 2, "unknown controller 'lqr'"},
      {{"run", literal.string(), "-o", "lit", "--no-plots"}, 3, "ABORTED"},
      {{"rt", "--hardware", "comedi", "-o", "rtc"},
       2,
       "--hardware comedi: the comedi backend drives proportional valves"},
      {{"rt", "--overrun", "late"}, 2, "--overrun: late not in {skip,catch-up}"},
      {{"rt", "--priority", "-3"}, 2, "--priority"},
  };
  for (const auto& c : cases) {
    const Proc p = run_in(dir_, c.args);
    EXPECT_EQ(p.rc, c.rc) << (c.args.empty() ? "(none)" : c.args[0]) << ": " << p.out;
    EXPECT_NE(p.out.find(c.message), std::string::npos) << p.out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
  EXPECT_TRUE(fs::exists(dir_ / "lit" / "log.aborted.csv"));
}

TEST_F(CliSafety, VersionNamesTheBuild) {
  const Proc p = run_in(dir_, {"--version"});
  ASSERT_EQ(p.rc, 0);
  for (const char* s : {"pamctl 0.1.0", "compiler: ", "build type", "SIMD kernels", "EAFSMC dense kernel", "gnuplot"})
    EXPECT_NE(p.out.find(s), std::string::npos) << s << "\n" << p.out;
}

TEST_F(CliSafety, LongCommandsShowProgressUnlessQuiet) {
  Proc p = run_in(dir_, {"soak", "--duration", "30", "-o", "a"});
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_NE(p.out.find("soak soak-eafsmc-rig-1h: 30 / 30 s simulated"), std::string::npos) << p.out;
  p = run_in(dir_, {"soak", "--duration", "30", "-o", "b", "--quiet"});
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_EQ(p.out.find("s simulated,"), std::string::npos) << p.out;
  p = run_in(dir_, {"compare", "--controllers", "smc,pid", "-o", "c", "--no-plots"});
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_NE(p.out.find("compare paper-steps: 2 / 2 runs"), std::string::npos) << p.out;
}

}  // namespace
