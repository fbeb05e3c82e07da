// What the command line says when it is used wrongly or when it ends (issue 31's messages): an
// option that would be silently ignored is refused, near misses and look-alike characters get a
// hint, a value that cannot mean what it says is refused, and the summary lines say what was
// asked for and what happened.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pamctl/text_hints.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;

namespace {
using pamctl::testing::Proc;
Proc cli(const std::string& args) { return pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1"); }
fs::path fresh(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("pamctl_msg_" + name);
  fs::remove_all(d);
  return d;
}
const std::string kEafsmc = std::string(PAMCTL_SOURCE_DIR) + "/scenarios/paper-eafsmc.yaml";
bool has(const Proc& p, const std::string& what) { return p.out.find(what) != std::string::npos; }
}  // namespace

TEST(CliMessages, NearMissesAndLookAlikesOfAControllerTypeGetAHint) {
  const Proc near = cli("controllers eafsm");
  EXPECT_EQ(near.rc, 2) << near.out;
  EXPECT_TRUE(has(near, "did you mean 'eafsmc'?")) << near.out;
  // "еafsmc" with a Cyrillic е (U+0435)
  const Proc cyr =
      cli("controllers \xd0\xb5"
          "afsmc");
  EXPECT_EQ(cyr.rc, 2) << cyr.out;
  EXPECT_TRUE(has(cyr, "U+0435")) << cyr.out;
  EXPECT_TRUE(has(cyr, "CYRILLIC SMALL LETTER IE")) << cyr.out;
  EXPECT_TRUE(has(cyr, "did you mean 'eafsmc'?")) << cyr.out;
  const Proc cmp = cli("compare --controllers smc,sfsmc -o " + fresh("cmp").string());
  EXPECT_EQ(cmp.rc, 2) << cmp.out;
  EXPECT_TRUE(has(cmp, "did you mean 'fsmc' or 'sofsmc'?")) << cmp.out;
  EXPECT_FALSE(fs::exists(fresh("cmp")));
  const Proc empty = cli("compare --controllers smc,,pid -o " + fresh("cmp").string());
  EXPECT_EQ(empty.rc, 2) << empty.out;
  EXPECT_TRUE(has(empty, "an empty item")) << empty.out;
}

TEST(CliMessages, ValueHintsAreNearMissesOnly) {
  EXPECT_EQ(pamctl::value_hint("eafmsc", {"eafsmc", "smc"}), "; did you mean 'eafsmc'?");  // a transposition
  EXPECT_EQ(pamctl::value_hint("pdi", {"pid", "ctc"}), "");  // 3 letters: too short to guess
  EXPECT_EQ(pamctl::value_hint("totally-else", {"pid", "ctc"}), "");
  EXPECT_EQ(pamctl::value_hint("fsm", {"fsmc", "sofsmc"}), "; did you mean 'fsmc'?");
}

TEST(CliMessages, ScopeOptionsWithoutLiveAndUdpOptionsWithoutUdpAreRefused) {
  const auto out = fresh("ignored");
  for (const std::string args :
       {"run --port 9000", "run --live-port 9000", "run --bind 0.0.0.0", "run --live-rate 5"}) {
    const Proc p = cli(args + " -o " + out.string());
    EXPECT_EQ(p.rc, 2) << args << ": " << p.out;
    EXPECT_TRUE(has(p, "only with --live")) << args << ": " << p.out;
  }
  const Proc rt = cli("rt --port 47000 --duration 0.1 -o " + out.string());
  EXPECT_EQ(rt.rc, 2) << rt.out;
  EXPECT_TRUE(has(rt, "--port: the plant server's address, only with --hardware udp (this is --hardware sim"))
      << rt.out;
  const Proc host = cli("rt --host 10.0.0.2 --duration 0.1 -o " + out.string());
  EXPECT_EQ(host.rc, 2) << host.out;
  EXPECT_TRUE(has(host, "--host")) << host.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliMessages, FuzzySnapshotTimesThatCannotMeanWhatTheySayAreRefused) {
  const auto out = fresh("snap");
  const Proc empty = cli("run " + kEafsmc + " --fuzzy-snapshots 5,,10 -o " + out.string());
  EXPECT_EQ(empty.rc, 2) << empty.out;
  EXPECT_TRUE(has(empty, "--fuzzy-snapshots '5,,10': an empty item")) << empty.out;
  const Proc tiny = cli("run " + kEafsmc + " --fuzzy-snapshots 1e-300 -o " + out.string());
  EXPECT_EQ(tiny.rc, 2) << tiny.out;
  EXPECT_TRUE(has(tiny, "nearer to t = 0 than to the first sample")) << tiny.out;
  const Proc twice = cli("run " + kEafsmc + " --fuzzy-snapshots 5,5.0001 -o " + out.string());
  EXPECT_EQ(twice.rc, 2) << twice.out;
  EXPECT_TRUE(has(twice, "fall on the same sample, t = 5 s")) << twice.out;
  const Proc word = cli("run " + kEafsmc + " --fuzzy-snapshots 5,x -o " + out.string());
  EXPECT_EQ(word.rc, 2) << word.out;
  EXPECT_TRUE(has(word, "(got 'x')")) << word.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliMessages, SummaryLinesSayWhatWasAskedForAndWhatHappened) {
  const auto d = fresh("summary");
  fs::create_directories(d);
  // PID has no adaptation: its saturated samples are counted, "adaptation frozen" is not said.
  const std::string rig = std::string(PAMCTL_SOURCE_DIR) + "/scenarios/rig-paper-observer.yaml";
  const Proc p = cli("run " + rig + " --controller pid --no-plots -o " + (d / "pid").string());
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_TRUE(has(p, "command saturated in ")) << p.out;
  EXPECT_FALSE(has(p, "adaptation frozen")) << p.out;
  // rt --lockstep asks for neither SCHED_FIFO nor mlockall; --priority 0 not for SCHED_FIFO.
  const Proc rt = cli("rt --lockstep --duration 2.5 -o " + (d / "rt").string());
  ASSERT_EQ(rt.rc, 0) << rt.out;
  EXPECT_TRUE(has(rt, "SCHED_FIFO not requested, mlockall not requested")) << rt.out;
  // A paced run reports the wall time it took, not the computing time as if it were the wall.
  const std::string short_run = (d / "short.yaml").string();
  std::ofstream(short_run) << "name: short\nsimulation: {duration: 0.5}\nmetrics: {from: 0, to: 0.5}\n";
  const Proc paced = cli("run " + short_run + " --pace 1 --no-plots -o " + (d / "paced").string());
  ASSERT_EQ(paced.rc, 0) << paced.out;
  EXPECT_TRUE(has(paced, "paced at 1x real time (computing took")) << paced.out;
  fs::remove_all(d);
}

TEST(CliMessages, EverySubcommandsHelpSaysWhatAnInterruptKeeps) {
  for (const std::string sub :
       {"run", "compare", "soak", "reproduce", "identify", "select-k", "campaign", "campaign merge", "tune", "rt",
        "scope", "plant-server", "controllers", "fdi calibrate"}) {
    const Proc p = cli(sub + " --help");
    EXPECT_EQ(p.rc, 0) << sub << ": " << p.out;
    EXPECT_TRUE(has(p, "130 interrupted (SIGINT/SIGTERM): ")) << sub << ": " << p.out;
  }
  EXPECT_TRUE(has(cli("tune --help"), "continue it with --resume"));
  EXPECT_TRUE(has(cli("campaign --help"), "continue it with --resume"));
  EXPECT_TRUE(has(cli("rt --help"), "safe command"));
  EXPECT_TRUE(has(cli("run --help"), "nothing is written"));
}

TEST(CliMessages, ATakenScopePortIsNamedByTheOptionThatChoseIt) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const std::string port = std::to_string(ntohs(a.sin_port));
  const auto out = fresh("port");
  const Proc rt = cli("rt --live --live-port " + port + " --duration 2.5 -o " + out.string());
  EXPECT_EQ(rt.rc, 2) << rt.out;
  EXPECT_TRUE(has(rt, "--live-port " + port + ": cannot listen")) << rt.out;
  const Proc run = cli("run --live --port " + port + " -o " + out.string());
  EXPECT_EQ(run.rc, 2) << run.out;
  EXPECT_TRUE(has(run, "--port " + port + ": cannot listen")) << run.out;
  EXPECT_FALSE(fs::exists(out));
  ::close(fd);
  const auto empty = fresh("scope-folder");
  fs::create_directories(empty);
  const Proc folder = cli("scope " + empty.string());
  fs::remove_all(empty);
  EXPECT_EQ(folder.rc, 2) << folder.out;
  EXPECT_TRUE(has(folder, "a folder without log.csv or log.aborted.csv")) << folder.out;
}
