// Output safety (study/output.hpp): pamctl deletes only what it created, replaces a previous
// result only when asked and only after the new one is complete, one writer per folder; the
// progress lines (study/progress.hpp).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/io/result_name.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

using pamctl::test::slurp;

class OutputSafety : public testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("pamctl_output_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  /// A finished pamctl result at `dir` holding result.txt = text.
  void make_result(const fs::path& dir, const std::string& text) {
    OutputDir o(dir, true, "test", "unit");
    std::ofstream(o.path() / "result.txt") << text;
    o.commit();
  }
  /// Entries of root_ other than `keep` (staging folders, lock files left behind).
  std::vector<std::string> litter(const std::set<std::string>& keep) {
    std::vector<std::string> out;
    for (const auto& name : pamctl::test::folder_entries(root_))
      if (!keep.count(name)) out.push_back(name);
    return out;
  }
  fs::path root_;
};

TEST_F(OutputSafety, AbsentAndEmptyTargetsAreWritten) {
  EXPECT_EQ(classify_output_target(root_ / "new", false).kind, TargetKind::Absent);
  fs::create_directory(root_ / "empty");
  EXPECT_EQ(classify_output_target(root_ / "empty", false).kind, TargetKind::EmptyFolder);
  make_result(root_ / "empty", "x");
  EXPECT_EQ(slurp(root_ / "empty" / "result.txt"), "x");
  EXPECT_TRUE(fs::exists(root_ / "empty" / kResultMarker));
  EXPECT_EQ(litter({"empty"}), std::vector<std::string>{});
  // A trailing separator names the same folder: staging and lock beside it, not inside.
  make_result(fs::path((root_ / "slash").string() + "/"), "y");
  EXPECT_EQ(slurp(root_ / "slash" / "result.txt"), "y");
  EXPECT_FALSE(fs::exists(root_ / "slash" / "..lock"));
  EXPECT_EQ(litter({"empty", "slash"}), std::vector<std::string>{});
}

TEST_F(OutputSafety, AFileASymlinkAndAForeignFolderAreRefusedEvenWithForce) {
  std::ofstream(root_ / "file.txt") << "precious";
  fs::create_directory(root_ / "foreign");
  std::ofstream(root_ / "foreign" / "notes.txt") << "mine";
  fs::create_directory_symlink(root_ / "foreign", root_ / "link");
  for (bool force : {false, true}) {
    const auto f = classify_output_target(root_ / "file.txt", force);
    EXPECT_EQ(f.kind, TargetKind::Refused);
    EXPECT_NE(f.why.find("not a folder"), std::string::npos) << f.why;
    const auto d = classify_output_target(root_ / "foreign", force);
    EXPECT_EQ(d.kind, TargetKind::Refused);
    EXPECT_NE(d.why.find("notes.txt"), std::string::npos) << d.why;
    EXPECT_NE(d.why.find("did not write"), std::string::npos) << d.why;
    EXPECT_EQ(classify_output_target(root_ / "link", force).kind, TargetKind::Refused);
    EXPECT_THROW(OutputDir(root_ / "foreign", force, "test", "unit"), InputError);
    EXPECT_THROW(OutputDir(root_ / "file.txt", force, "test", "unit"), InputError);
  }
  EXPECT_EQ(slurp(root_ / "file.txt"), "precious");
  EXPECT_EQ(slurp(root_ / "foreign" / "notes.txt"), "mine");
  EXPECT_EQ(litter({"file.txt", "foreign", "link"}), std::vector<std::string>{});
}

TEST_F(OutputSafety, RootHomeWorkingFolderAndTheirParentsAreRefused) {
  const fs::path cwd = fs::current_path();
  const char* old_home = std::getenv("HOME");
  const std::string saved = old_home ? old_home : "";
  fs::create_directories(root_ / "home" / "user");
  setenv("HOME", (root_ / "home" / "user").c_str(), 1);
  fs::create_directories(root_ / "work" / "sub");
  fs::current_path(root_ / "work" / "sub");
  for (bool force : {false, true}) {
    for (const fs::path& p : {fs::path("/"), fs::path("."), fs::path(".."), fs::path("../.."), root_ / "work",
                              root_ / "home" / "user", root_ / "home", fs::path("./")}) {
      const auto c = classify_output_target(p, force);
      EXPECT_EQ(c.kind, TargetKind::Refused) << p;
      EXPECT_NE(c.why.find("never"), std::string::npos) << c.why;
    }
  }
  EXPECT_EQ(classify_output_target("out", false).kind, TargetKind::Absent);  // below the working folder: fine
  fs::current_path(cwd);
  if (old_home)
    setenv("HOME", saved.c_str(), 1);
  else
    unsetenv("HOME");
}

TEST_F(OutputSafety, APreviousResultNeedsForceAndIsReplacedWhole) {
  make_result(root_ / "r", "old");
  fs::create_directories(root_ / "r" / "sub");
  const auto c = classify_output_target(root_ / "r", false);
  EXPECT_EQ(c.kind, TargetKind::PamctlResult);
  EXPECT_NE(c.why.find("--force"), std::string::npos) << c.why;
  EXPECT_THROW(OutputDir(root_ / "r", false, "test", "unit"), InputError);
  EXPECT_EQ(slurp(root_ / "r" / "result.txt"), "old");
  {
    OutputDir o(root_ / "r", true, "test", "unit");
    std::ofstream(o.path() / "other.txt") << "new";
    // Until commit the old result is untouched.
    EXPECT_EQ(slurp(root_ / "r" / "result.txt"), "old");
    o.commit();
  }
  EXPECT_FALSE(fs::exists(root_ / "r" / "result.txt"));
  EXPECT_EQ(slurp(root_ / "r" / "other.txt"), "new");
  EXPECT_NE(slurp(root_ / "r" / kResultMarker).find("other.txt"), std::string::npos);
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
}

TEST_F(OutputSafety, AResultWithAFileAddedLaterIsNotReplaced) {
  make_result(root_ / "r", "old");
  std::ofstream(root_ / "r" / "my-notes.md") << "keep me";
  const auto c = classify_output_target(root_ / "r", true);
  EXPECT_EQ(c.kind, TargetKind::Refused);
  EXPECT_NE(c.why.find("my-notes.md"), std::string::npos) << c.why;
  EXPECT_THROW(OutputDir(root_ / "r", true, "test", "unit"), InputError);
  EXPECT_EQ(slurp(root_ / "r" / "my-notes.md"), "keep me");
}

TEST_F(OutputSafety, AFileAddedDuringTheRunStopsTheReplacement) {
  make_result(root_ / "r", "old");
  OutputDir o(root_ / "r", true, "test", "unit");
  std::ofstream(o.path() / "result.txt") << "new";
  std::ofstream(root_ / "r" / "late.txt") << "written meanwhile";
  EXPECT_THROW(o.commit(), InputError);
  EXPECT_EQ(slurp(root_ / "r" / "late.txt"), "written meanwhile");
  EXPECT_EQ(slurp(root_ / "r" / "result.txt"), "old");
}

TEST_F(OutputSafety, AnUncommittedOutputLeavesNothingAndKeepsTheOldResult) {
  make_result(root_ / "r", "old");
  {
    OutputDir o(root_ / "r", true, "test", "unit");
    std::ofstream(o.path() / "result.txt") << "half";
    EXPECT_TRUE(fs::exists(o.path()));
  }  // an error or an interrupt unwinds here
  EXPECT_EQ(slurp(root_ / "r" / "result.txt"), "old");
  {
    OutputDir o(root_ / "fresh", false, "test", "unit");
    std::ofstream(o.path() / "result.txt") << "half";
  }
  EXPECT_FALSE(fs::exists(root_ / "fresh"));
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
}

TEST_F(OutputSafety, ASecondWriterOfTheSameFolderIsRefused) {
  auto first = std::make_unique<OutputDir>(root_ / "r", false, "test", "unit");
  try {
    OutputDir second(root_ / "r", false, "test", "unit");
    ADD_FAILURE() << "the second writer was not refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another pamctl process (pid " + std::to_string(::getpid())),
              std::string::npos)
        << e.what();
  }
  first->commit();
  first.reset();
  // Released: the next writer (with force, the folder is a result now) gets it.
  OutputDir third(root_ / "r", true, "test", "unit");
  third.commit();
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
}

namespace {
/// Runs `body` in a forked child that then takes the second signal's fast path
/// (on_fatal_signal_cleanup) and _exits, as the signal handler does; returns its exit status.
template <class F>
int in_child_then_fast_exit(F body) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    body();
    on_fatal_signal_cleanup();
    ::_exit(130);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST_F(OutputSafety, ASecondSignalRemovesTheStagingFolderAndTheLock) {
  make_result(root_ / "old", "old");
  const int rc = in_child_then_fast_exit([&] {
    auto* o = new OutputDir(root_ / "r", false, "test", "unit");  // never destroyed: the process exits
    fs::create_directories(o->path() / "sub" / "deeper");
    std::ofstream(o->path() / "a.txt") << "half";
    std::ofstream(o->path() / "sub" / "deeper" / "b.txt") << "half";
    auto* p = new OutputDir(root_ / "old", true, "test", "unit");  // replacing a result: it stays
    std::ofstream(p->path() / "result.txt") << "new, half";
  });
  EXPECT_EQ(rc, 130);
  EXPECT_FALSE(fs::exists(root_ / "r"));
  EXPECT_EQ(slurp(root_ / "old" / "result.txt"), "old");
  EXPECT_EQ(litter({"old"}), std::vector<std::string>{});  // no .tmp-*, no .lock
}

TEST_F(OutputSafety, ASecondSignalKeepsAResumableResultWhereAsked) {
  const int rc = in_child_then_fast_exit([&] {
    auto* o = new OutputDir(root_ / "r", false, "tune", "unit");
    std::ofstream(o->path() / "journal.csv") << "x\n1\n";
    fs::create_directories(o->path() / "figures");
    std::ofstream(o->path() / "figures" / "f.png") << "png";
    o->keep_on_fast_exit(true);
  });
  EXPECT_EQ(rc, 130);
  EXPECT_EQ(slurp(root_ / "r" / "journal.csv"), "x\n1\n");
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
  // A complete pamctl result (its marker lists every file): the next run replaces it with force
  // and refuses without.
  EXPECT_EQ(classify_output_target(root_ / "r", true).kind, TargetKind::PamctlResult);
  EXPECT_TRUE(classify_output_target(root_ / "r", true).why.empty()) << classify_output_target(root_ / "r", true).why;
  EXPECT_FALSE(classify_output_target(root_ / "r", false).why.empty());
  const std::string marker = slurp(root_ / "r" / kResultMarker);
  EXPECT_NE(marker.find("\"figures/f.png\""), std::string::npos) << marker;
  EXPECT_NE(marker.find("\"command\": \"tune\""), std::string::npos) << marker;
  // Kept over an earlier result of the same target: swapped in whole, the earlier one removed.
  const int rc2 = in_child_then_fast_exit([&] {
    auto* o = new OutputDir(root_ / "r", true, "tune", "unit");
    std::ofstream(o->path() / "journal.csv") << "x\n1\n2\n";
    o->keep_on_fast_exit(true);
  });
  EXPECT_EQ(rc2, 130);
  EXPECT_EQ(slurp(root_ / "r" / "journal.csv"), "x\n1\n2\n");
  EXPECT_FALSE(fs::exists(root_ / "r" / "figures"));
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
}

TEST_F(OutputSafety, StagingFoldersOfADeadWriterAreRemovedByTheNextOne) {
  fs::create_directories(root_ / ".r.tmp-123456" / "sub");
  std::ofstream(root_ / ".r.tmp-123456" / "sub" / "x") << "left by a killed process";
  fs::create_directories(root_ / ".r.tmp-654321.old");
  fs::create_directories(root_ / ".other.tmp-1");  // another target's: not ours to remove
  std::ofstream(root_ / ".r.lock") << "999999";    // a lock file nobody holds
  OutputDir o(root_ / "r", false, "test", "unit");
  std::ofstream(o.path() / "result.txt") << "new";
  EXPECT_FALSE(fs::exists(root_ / ".r.tmp-123456"));
  EXPECT_FALSE(fs::exists(root_ / ".r.tmp-654321.old"));
  EXPECT_TRUE(fs::exists(root_ / ".other.tmp-1"));
  o.commit();
  fs::remove_all(root_ / ".other.tmp-1");
  EXPECT_EQ(litter({"r"}), std::vector<std::string>{});
}

TEST(ResultName, PlainFolderNamesOnly) {
  for (const char* ok : {"paper-steps", "run_1", "a", "ümlaut-run", "x.y"})
    EXPECT_EQ(result_name_problem(ok), "") << ok;
  for (const std::string& bad : {std::string(""), std::string("."), std::string(".."), std::string("a/b"),
                                 std::string("/abs"), std::string("..\\x"), std::string(".hidden"), std::string("-rf"),
                                 std::string("tab\tname"), std::string("nl\n"), std::string(101, 'a')})
    EXPECT_NE(result_name_problem(bad), "") << bad;
}

TEST(ProgressLines, PlainLinesCountDoneAndTotalAndEnd) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress p(f, false, false);
    p.begin("study", 3, "runs");
    p.advance("a");
    p.advance("b");
    p.advance("c");
    p.end();
  }
  std::rewind(f);
  std::string text;
  for (int c; (c = std::fgetc(f)) != EOF;) text += static_cast<char>(c);
  std::fclose(f);
  EXPECT_NE(text.find("study: 1 / 3 runs"), std::string::npos) << text;
  EXPECT_NE(text.find("ETA"), std::string::npos) << text;
  EXPECT_NE(text.find("study: 3 / 3 runs"), std::string::npos) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos) << "plain lines only when not on a terminal";
}

TEST(ProgressLines, QuietWritesNothingAndATerminalRewritesOneLine) {
  std::FILE* q = std::tmpfile();
  std::FILE* t = std::tmpfile();
  {
    Progress quiet(q, true, true), term(t, true, false);
    for (Progress* p : {&quiet, &term}) {
      p->begin("soak", 100, "s simulated");
      p->set(50);
      p->end();
    }
  }
  EXPECT_EQ(std::ftell(q), 0L);
  std::rewind(t);
  std::string text;
  for (int c; (c = std::fgetc(t)) != EOF;) text += static_cast<char>(c);
  EXPECT_NE(text.find("\r\033[K[########################] soak: 100 / 100 s simulated"), std::string::npos) << text;
  EXPECT_NE(text.find("[############............] soak: 50 / 100"), std::string::npos) << text;  // the bar
  std::fclose(q);
  std::fclose(t);
}

}  // namespace
