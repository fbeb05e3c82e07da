// `pamctl tune` through the real binary (PAMCTL_CLI): the smoke tuning's outputs and the refusal
// to overwrite them, a bad file's message and exit code, a real SIGINT leaving a resumable result,
// and --resume giving the uninterrupted run's history byte for byte.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using pamctl::test::slurp;

namespace {

const fs::path kSource = PAMCTL_SOURCE_DIR;
const fs::path kSmoke = kSource / "scenarios/tuning/smoke.yaml";
const std::string kCli = PAMCTL_CLI;
// The interrupted tunings need an algorithm that spends its budget: smoke.yaml's BOBYQA converges
// (objective tolerance) after ~22 evaluations, in under a second even with 20 s cases. ISRES has
// no tolerances set (src/tune/optimizer_nlopt.cpp) and handles the constraints natively: 200
// evaluations of two 20 s cases take ~4 s on 2 threads.
const std::string kRunsToBudget = "algorithm: nlopt:GN_ISRES";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-tune-cli-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

// The smoke file with the base made absolute (the copy lives elsewhere) and some text replaced.
std::string smoke_with(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string s = slurp(kSmoke);
  std::vector<std::pair<std::string, std::string>> all{
      {"base: ../paper-steps.yaml", "base: " + (kSource / "scenarios/paper-steps.yaml").string()}};
  all.insert(all.end(), edits.begin(), edits.end());
  for (const auto& [from, to] : all) {
    std::size_t at = s.find(from);
    if (at == std::string::npos) throw std::logic_error("smoke.yaml has no '" + from + "'");
    for (; at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  }
  return s;
}

// The 1-based line of the first occurrence of `what` in `text`.
std::size_t line_of(const std::string& text, const std::string& what) {
  return lines(text.substr(0, text.find(what))) + 1;
}

// `pamctl ARGS` in the background, stdout and stderr to `log`.

// The journal rows (evaluations) of the tuning being written into `out` (its staging folder,
// `.NAME.tmp-*` beside it), 0 while there is none.
std::size_t staged_evaluations(const fs::path& out) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out.parent_path(), ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("." + out.filename().string() + ".tmp-", 0) == 0) {
      const std::size_t l = lines(slurp(e.path() / "journal.csv"));
      n = std::max(n, l > 0 ? l - 1 : 0);
    }
  }
  return n;
}

struct Cut {
  int status = -1;  ///< the exit status, -1 when the tool did not exit normally
  std::string log;
};

// Runs `pamctl tune FILE -o OUT` and sends SIGINT once at least `after` has passed and
// `evaluations` evaluations are journaled (a loaded machine may take a while to start).
Cut interrupt_tuning(const fs::path& file, const fs::path& out, const fs::path& log, std::chrono::milliseconds after,
                     int signals = 1, std::size_t evaluations = 1) {
  const pid_t pid =
      pamctl::testing::spawn_cli({"tune", file.string(), "-o", out.string(), "--no-plots", "--threads", "2"}, log);
  if (pid < 0) throw std::runtime_error("cannot start " + kCli);
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (std::chrono::steady_clock::now() - t0 >= after && staged_evaluations(out) >= evaluations) break;
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(log)};
  }
  for (int i = 0; i < signals; ++i) {  // a fast double Ctrl-C: 2 ms apart
    if (i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(pid, SIGINT);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(log)};
}

}  // namespace

TEST(TuneCli, SmokeWritesItsResultAndDoesNotOverwriteIt) {
  const fs::path d = scratch("smoke"), out = d / "out";
  const std::string cmd = kCli + " tune " + kSmoke.string() + " -o " + out.string() + " -q 2>&1";
  const auto first = pamctl::testing::shell(cmd);
  ASSERT_EQ(first.rc, 0) << first.out;
  const std::vector<std::string> files{"tuned.yaml", "history.csv", "summary.md"};
  std::vector<std::string> before;
  for (const auto& f : files) {
    ASSERT_TRUE(fs::is_regular_file(out / f)) << f;
    before.push_back(slurp(out / f));
    EXPECT_FALSE(before.back().empty()) << f;
  }
  EXPECT_EQ(lines(before[1]), 31u) << "history.csv: a header and the 30 evaluations";
  EXPECT_NE(before[0].find("controller"), std::string::npos) << before[0];

  const auto again = pamctl::testing::shell(cmd);
  EXPECT_EQ(again.rc, 2) << again.out;
  EXPECT_NE(again.out.find(out.string()), std::string::npos) << again.out;
  for (std::size_t i = 0; i < files.size(); ++i) EXPECT_EQ(slurp(out / files[i]), before[i]) << files[i];
  fs::remove_all(d);
}

TEST(TuneCli, BadFileNamesFileLineAndKeyAndWritesNothing) {
  const fs::path d = scratch("bad"), file = d / "bad.yaml", out = d / "out";
  const std::string text = smoke_with({{"key: lambda", "key: lamda"}});
  std::ofstream(file) << text;
  const auto r = pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + out.string() + " -q 2>&1");
  EXPECT_EQ(r.rc, 2) << r.out;
  const std::string where = file.string() + ":" + std::to_string(line_of(text, "key: lamda")) + ":";
  EXPECT_NE(r.out.find(where), std::string::npos) << "expected '" << where << "' in: " << r.out;
  EXPECT_NE(r.out.find("key"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lamda"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out)) << r.out;
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".out."), std::string::npos) << "left behind: " << e.path();
  fs::remove_all(d);
}

TEST(TuneCli, SigintLeavesAResumableTuning) {
  const fs::path d = scratch("sigint"), file = d / "long.yaml", out = d / "cut";
  std::ofstream(file) << smoke_with({{"simulation.duration: 4", "simulation.duration: 20"},
                                     {"evaluations: 30", "evaluations: 100000"},
                                     {"algorithm: nlopt:LN_BOBYQA", kRunsToBudget}});
  const Cut cut = interrupt_tuning(file, out, d / "log", std::chrono::milliseconds(1000));
  if (cut.status == 0) {
    fs::remove_all(d);
    GTEST_SKIP() << "the tuning finished before the signal: nothing to check";
  }
  EXPECT_EQ(cut.status, 130) << cut.log;
  EXPECT_NE(cut.log.find("--resume"), std::string::npos) << cut.log;
  EXPECT_NE(cut.log.find(file.string()), std::string::npos) << cut.log;
  ASSERT_TRUE(fs::is_regular_file(out / "journal.csv")) << cut.log;
  EXPECT_GE(lines(slurp(out / "journal.csv")), 2u) << "a header and at least one evaluation";
  EXPECT_NE(slurp(out / "tuning.json").find("\"complete\": false"), std::string::npos) << slurp(out / "tuning.json");
  EXPECT_FALSE(fs::exists(out / "tuned.yaml"));
  EXPECT_FALSE(fs::exists(out / "history.csv"));
  // Not to be overwritten by accident: a plain rerun refuses (continue with --resume or --force).
  const auto plain = pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + out.string() + " -q 2>&1");
  EXPECT_EQ(plain.rc, 2) << plain.out;
  EXPECT_NE(plain.out.find("--resume"), std::string::npos) << plain.out;
  fs::remove_all(d);
}

// Two SIGINTs in quick succession: whether the second lands while the first unwinds (the
// signal-safe fast path) or after, what stays is a resumable tuning and no staging folder or
// lock beside it.
TEST(TuneCli, DoubleSigintLeavesAResumableTuningAndNoLitter) {
  const fs::path d = scratch("double"), file = d / "long.yaml", out = d / "cut";
  std::ofstream(file) << smoke_with({{"simulation.duration: 4", "simulation.duration: 20"},
                                     {"evaluations: 30", "evaluations: 100000"},
                                     {"algorithm: nlopt:LN_BOBYQA", kRunsToBudget}});
  const Cut cut = interrupt_tuning(file, out, d / "log", std::chrono::milliseconds(700), 2);
  if (cut.status == 0) {
    fs::remove_all(d);
    GTEST_SKIP() << "the tuning finished before the signal: nothing to check";
  }
  EXPECT_EQ(cut.status, 130) << cut.log;
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().rfind(".cut.", 0), std::string::npos) << "left behind: " << e.path();
  ASSERT_TRUE(fs::is_regular_file(out / "journal.csv")) << cut.log;
  EXPECT_NE(slurp(out / "tuning.json").find("\"complete\": false"), std::string::npos) << slurp(out / "tuning.json");
  const auto resumed = pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + out.string() +
                                              " --resume --no-plots --threads 2 -q 2>&1 & sleep 2; kill -INT $!; wait");
  // --resume takes it (and is cut again by the shell's SIGINT, keeping the journal once more).
  EXPECT_EQ(resumed.out.find("error"), std::string::npos) << resumed.out;
  EXPECT_TRUE(resumed.out.find("evaluations kept in") != std::string::npos ||
              resumed.out.find("replayed") != std::string::npos)
      << resumed.out;
  fs::remove_all(d);
}

// The cut lands at a deterministic point of the tuning: once 12 evaluations are journaled, past
// the first generation of 8 (ISRES with population 8 and a budget of 40: five generations), so the
// resumed optimiser replays across a generation and then evaluates the rest. (It was a cut after
// 700 ms of a 200-evaluation budget: five times the evaluations for the same assertions.)
TEST(TuneCli, ResumeAfterSigintGivesTheUninterruptedHistory) {
  const fs::path d = scratch("resume"), file = d / "tuning.yaml";
  std::ofstream(file) << smoke_with({{"simulation.duration: 4", "simulation.duration: 20"},
                                     {"evaluations: 30", "evaluations: 40"},
                                     {"algorithm: nlopt:LN_BOBYQA", kRunsToBudget},
                                     {"seed: 1", "seed: 1\npopulation: 8"}});
  const Cut cut = interrupt_tuning(file, d / "cut", d / "log", std::chrono::milliseconds(0), 1, 12);
  if (cut.status == 0) {
    fs::remove_all(d);
    GTEST_SKIP() << "the tuning finished before the signal: nothing to resume";
  }
  ASSERT_EQ(cut.status, 130) << cut.log;
  const std::size_t kept = lines(slurp(d / "cut/journal.csv")) - 1;
  EXPECT_GE(kept, 12u);
  EXPECT_LT(kept, 40u);
  const std::string tail = " --no-plots --threads 2 -q 2>&1";
  const auto resumed =
      pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + (d / "cut").string() + " --resume" + tail);
  ASSERT_EQ(resumed.rc, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("replayed"), std::string::npos) << resumed.out;
  const auto straight =
      pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + (d / "straight").string() + tail);
  ASSERT_EQ(straight.rc, 0) << straight.out;
  const std::string history = slurp(d / "straight/history.csv");
  EXPECT_GT(lines(history), kept + 1);
  EXPECT_EQ(slurp(d / "cut/history.csv"), history);
  EXPECT_EQ(slurp(d / "cut/tuned.yaml"), slurp(d / "straight/tuned.yaml"));
  EXPECT_NE(slurp(d / "cut/tuning.json").find("\"complete\": true"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "cut/journal.csv")) << "the journal goes once the tuning is complete";
  // A second --resume has nothing left to do.
  const auto done =
      pamctl::testing::shell(kCli + " tune " + file.string() + " -o " + (d / "cut").string() + " --resume" + tail);
  EXPECT_EQ(done.rc, 0) << done.out;
  EXPECT_EQ(slurp(d / "cut/history.csv"), history);
  fs::remove_all(d);
}

TEST(TuneCli, AlgorithmsListsTheBackends) {
  const auto r = pamctl::testing::shell(kCli + " tune --algorithms 2>&1");
  EXPECT_EQ(r.rc, 0) << r.out;
  for (const char* a : {"cmaes ", "pagmo:cmaes", "pagmo:pso", "nlopt:LN_BOBYQA"})
    EXPECT_NE(r.out.find(a), std::string::npos) << a << " in: " << r.out;
}
