// Campaigns (docs/campaigns.md): seeds derived by run index, results independent of how the
// campaign is split (threads, shards + merge, MPI ranks), resume after an interrupt, failed runs
// kept, and bad campaign files refused with the file, line and key.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/progress.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using namespace pamctl;
using pamctl::test::slurp;

namespace {

const fs::path kSmoke = fs::path(PAMCTL_SOURCE_DIR) / "scenarios/campaigns/smoke.yaml";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-campaign-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

CampaignOptions options(const fs::path& out) {
  CampaignOptions o;
  o.out = out;
  o.plots = false;  // figures are gnuplot's; the tests compare the data
  return o;
}

// Every file of a result that must be the same bytes whichever way the campaign ran (the worst
// runs' metrics.json also hold their wall time, so of those only the logs).
void expect_same_result(const fs::path& a, const fs::path& b) {
  for (const char* f : {"runs.csv", "summary.md", "summary.csv", "campaign.json", "campaign.yaml", "base.yaml"}) {
    ASSERT_TRUE(fs::exists(a / f)) << a / f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  std::set<std::string> worst;
  for (const auto& e : fs::directory_iterator(a / "worst")) worst.insert(e.path().filename().string());
  ASSERT_FALSE(worst.empty());
  for (const auto& w : worst) {
    EXPECT_EQ(slurp(a / "worst" / w / "log.csv"), slurp(b / "worst" / w / "log.csv")) << w;
    EXPECT_EQ(slurp(a / "worst" / w / "config.yaml"), slurp(b / "worst" / w / "config.yaml")) << w;
  }
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Campaign, DerivedSeedsAreFixedAndDistinct) {
  // The derivation is part of what a campaign file means: these values pin it.
  EXPECT_EQ(derive_seed(2026, 0), derive_seed(2026, 0));
  std::set<std::uint64_t> seen;
  for (std::uint64_t s : {0ull, 1ull, 2026ull})
    for (std::uint64_t i = 0; i < 2000; ++i) seen.insert(derive_seed(s, i));
  EXPECT_EQ(seen.size(), 6000u);
  EXPECT_NE(derive_seed(1, 2), derive_seed(2, 1));
}

TEST(Campaign, RunValuesDependOnlyOnTheSampleIndex) {
  const Campaign c = load_campaign(kSmoke);
  ASSERT_EQ(c.controllers.size(), 3u);
  ASSERT_EQ(c.run_count(), 18u);
  // The same sample: the same draws for every controller (common random numbers).
  for (std::size_t k = 0; k < c.samples; ++k) {
    const auto v0 = campaign_settings(c, 3 * k);
    EXPECT_EQ(v0, campaign_settings(c, 3 * k + 1));
    EXPECT_EQ(v0, campaign_settings(c, 3 * k + 2));
    if (k) {
      EXPECT_NE(v0, campaign_settings(c, 0));
    }
    // Inside each support.
    const double p1 = std::stod(v0[0].second), p2 = std::stod(v0[1].second), sigma = std::stod(v0[2].second);
    EXPECT_GE(p1, 0.8);
    EXPECT_LE(p1, 1.2);
    EXPECT_GE(p2, 1.6);
    EXPECT_LE(p2, 2.4);
    EXPECT_GT(sigma, 0.0);
    EXPECT_LE(sigma, 1e-3);
    EXPECT_EQ(v0[3].first, "sensors.noise_seed");
  }
  // A run computed alone (as a shard or an MPI rank computes it) is the run computed in order.
  const CampaignRow alone = run_campaign_index(c, 13);
  for (std::size_t i = 0; i < 13; ++i) (void)campaign_settings(c, i);
  EXPECT_EQ(campaign_csv_row(c, run_campaign_index(c, 13)), campaign_csv_row(c, alone));
  // A larger campaign with the same seed draws the same first samples.
  std::string text = slurp(kSmoke);
  const auto at = text.find("samples: 6");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "samples: 9");
  const Campaign bigger = parse_campaign(text, "bigger.yaml", kSmoke.parent_path());
  for (std::size_t i = 0; i < c.run_count(); ++i) EXPECT_EQ(campaign_settings(bigger, i), campaign_settings(c, i));
}

TEST(Campaign, ThreadedEqualsShardedAndMerged) {
  const fs::path d = scratch("split");
  const Campaign c = load_campaign(kSmoke);
  const CampaignReport whole = run_campaign(c, options(d / "threaded"), thread_executor(2));
  EXPECT_TRUE(whole.complete);
  EXPECT_EQ(whole.done, 18u);
  std::vector<fs::path> shards;
  for (std::size_t i = 0; i < 3; ++i) {
    CampaignOptions o = options(d / ("shard" + std::to_string(i)));
    o.shard = i;
    o.shards = 3;
    const CampaignReport r = run_campaign(c, o, thread_executor(1));
    EXPECT_EQ(r.done, 6u);
    EXPECT_EQ(lines(slurp(o.out / "runs.csv")), 7u);  // header + its 6 runs
    EXPECT_FALSE(fs::exists(o.out / "summary.md"));   // the summary is the merge's
    shards.push_back(o.out);
  }
  std::reverse(shards.begin(), shards.end());  // the order given does not matter
  (void)merge_campaign(shards, options(d / "merged"));
  expect_same_result(d / "threaded", d / "merged");
  EXPECT_EQ(lines(slurp(d / "merged/runs.csv")), 19u);

  // Merge refuses a missing shard and a shard given twice, naming them.
  try {
    (void)merge_campaign({shards[0], shards[1]}, options(d / "bad"));
    ADD_FAILURE() << "a missing shard was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("6 of 18 runs are in none"), std::string::npos) << e.what();
  }
  try {
    (void)merge_campaign({shards[0], shards[1], shards[2], shards[0]}, options(d / "bad"));
    ADD_FAILURE() << "a shard given twice was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is also in"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "bad"));
  fs::remove_all(d);
}

#ifdef PAMCTL_MPI_CLI
TEST(Campaign, MpiEqualsThreaded) {
  const fs::path d = scratch("mpi");
  const std::string cli = PAMCTL_CLI, mpi = PAMCTL_MPI_CLI, mpiexec = PAMCTL_MPIEXEC;
  const auto threaded = pamctl::testing::shell(cli + " campaign " + kSmoke.string() + " --no-plots -q -o " +
                                               (d / "threaded").string() + " 2>&1");
  ASSERT_EQ(threaded.rc, 0) << threaded.out;
  // ASan's leak check sees Open MPI's own start-up allocations: off for the MPI processes only.
  const auto ranks =
      pamctl::testing::shell("ASAN_OPTIONS=detect_leaks=0 OMPI_MCA_rmaps_base_oversubscribe=1 " + mpiexec +
                             " --allow-run-as-root --oversubscribe -np 2 " + mpi + " campaign " + kSmoke.string() +
                             " --no-plots -q -o " + (d / "mpi").string() + " 2>&1");
  ASSERT_EQ(ranks.rc, 0) << ranks.out;
  expect_same_result(d / "threaded", d / "mpi");
  fs::remove_all(d);
}
#endif

TEST(Campaign, ResumeAfterAnInterruptGivesTheSameRuns) {
  const fs::path d = scratch("resume");
  const Campaign c = load_campaign(kSmoke);
  (void)run_campaign(c, options(d / "straight"), thread_executor(2));

  // Seven runs, then Ctrl-C (the flag the tool's SIGINT handler sets).
  const CampaignExecutor cut = [](const Campaign& cc, const std::vector<std::size_t>& todo,
                                  const std::function<void(const CampaignRow&)>& done) {
    thread_executor(2)(cc, std::vector<std::size_t>(todo.begin(), todo.begin() + 7), done);
    request_interrupt();
  };
  const CampaignReport part = run_campaign(c, options(d / "cut"), cut);
  clear_interrupt();
  EXPECT_FALSE(part.complete);
  EXPECT_EQ(part.done, 7u);
  EXPECT_EQ(lines(slurp(d / "cut/journal.csv")), 8u);
  EXPECT_FALSE(fs::exists(d / "cut/runs.csv"));
  EXPECT_NE(slurp(d / "cut/campaign.json").find("\"complete\": false"), std::string::npos);

  // Without --resume (and without --force) the interrupted campaign is not replaced.
  try {
    (void)run_campaign(c, options(d / "cut"), thread_executor(2));
    ADD_FAILURE() << "an interrupted campaign was overwritten";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  // Another campaign (here: another seed) cannot resume it.
  std::string other = slurp(kSmoke);
  other.replace(other.find("seed: 2026"), 10, "seed: 2027");
  CampaignOptions ro = options(d / "cut");
  ro.resume = true;
  EXPECT_THROW((void)run_campaign(parse_campaign(other, "other.yaml", kSmoke.parent_path()), ro, thread_executor(1)),
               InputError);

  // The tool resumes it: the 11 runs left, the same runs.csv as the campaign run straight.
  const auto r = pamctl::testing::shell(std::string(PAMCTL_CLI) + " campaign " + kSmoke.string() +
                                        " --no-plots -q --resume -o " + (d / "cut").string() + " 2>&1");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("11 runs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("7 done before"), std::string::npos) << r.out;
  expect_same_result(d / "straight", d / "cut");
  EXPECT_FALSE(fs::exists(d / "cut/journal.csv"));
  // Resuming a complete campaign runs nothing and leaves it as it is.
  const auto again = pamctl::testing::shell(std::string(PAMCTL_CLI) + " campaign " + kSmoke.string() +
                                            " --no-plots -q --resume -o " + (d / "cut").string() + " 2>&1");
  EXPECT_EQ(again.rc, 0) << again.out;
  EXPECT_NE(again.out.find("already complete"), std::string::npos) << again.out;
  fs::remove_all(d);
}

TEST(Campaign, FailedRunsAreResultsAndCounted) {
  // The stuck-encoder fault sends every EAFSMC run on the rig to the safe state.
  const std::string text =
      "name: faulty\nbase: ../faults/encoder-stuck.yaml\ncontrollers: [eafsmc]\nsamples: 2\nseed: 5\n"
      "set: {simulation.duration: 9}\n"
      "parameters:\n  - {path: plant.payload, uniform: [0, 0.2]}\n";
  const Campaign c = parse_campaign(text, "faulty.yaml", kSmoke.parent_path());
  const fs::path d = scratch("faulty");
  const CampaignReport r = run_campaign(c, options(d / "out"), thread_executor(2));
  EXPECT_EQ(r.done, 2u);
  EXPECT_EQ(r.failed, 2u);
  const std::string runs = slurp(d / "out/runs.csv");
  EXPECT_EQ(lines(runs), 3u);
  EXPECT_NE(runs.find(",safe state,"), std::string::npos) << runs;
  const std::string sum = slurp(d / "out/summary.csv");
  EXPECT_NE(sum.find("eafsmc,0,2,0,2,0,0,0,1,"), std::string::npos) << sum;  // 2 runs, both safe state
  fs::remove_all(d);
}

TEST(Campaign, RowsReadBackExactly) {
  const Campaign c = load_campaign(kSmoke);
  CampaignRow r = run_campaign_index(c, 4);
  r.reason = "a reason, with \"quotes\" and commas";
  r.status = "safe state";
  const std::string line = campaign_csv_row(c, r);
  EXPECT_EQ(campaign_csv_row(c, parse_campaign_row(c, line, "here")), line);
  const CampaignRow back = parse_campaign_row(c, line, "here");
  EXPECT_EQ(back.rmse, r.rmse);  // bit for bit
  EXPECT_EQ(back.reason, r.reason);
  EXPECT_THROW((void)parse_campaign_row(c, line + ",1", "here"), InputError);
  EXPECT_THROW((void)parse_campaign_row(c, "99" + line.substr(line.find(',')), "here"), InputError);  // not run 99
  std::string wrong = line;
  wrong.replace(wrong.find(",sta,"), 5, ",smc,");
  EXPECT_THROW((void)parse_campaign_row(c, wrong, "here"), InputError);  // run 4 is sta
}

TEST(Campaign, QuantilesInterpolateLinearly) {
  const std::vector<double> v{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(sorted_quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(sorted_quantile(v, 0.05), 1.2);
  EXPECT_DOUBLE_EQ(sorted_quantile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(sorted_quantile(v, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(sorted_quantile({7.0}, 0.95), 7.0);
}

TEST(Campaign, BadFilesAreRefusedNamingTheKey) {
  const std::string head = "name: bad\nbase: paper-steps\nsamples: 2\n";
  struct Case {
    std::string body;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases{
      {"controllers: [smc]\nparameters:\n  - {path: plant.P3, uniform: [1, 2]}\n",
       {"bad.yaml:6:", "plant.P3", "unknown key"}},
      {"controllers: [smc]\nparameters:\n  - {path: plant.P1, uniform: [-1, 1]}\n",
       {"bad.yaml:6:", "plant.P1", "low end = -1", "> 0"}},
      {"controllers: []\n", {"bad.yaml:4:", "controllers", "empty"}},
      {"controllers: [smc, fast]\n", {"bad.yaml:4:", "unknown controller type 'fast'", "eafsmc"}},
      {"controllers: [smc]\nparameters:\n  - {path: plant.P1, normal: {mean: 1, std: 0.1}}\n",
       {"plant.P1", "lower tail", "give min"}},
      {"controllers: [smc]\nparameters:\n  - {path: plant.P1, uniform: [2, 1]}\n", {"low < high"}},
      {"controllers: [smc]\nparameters:\n  - {path: plant.P1, uniform: [1, 2], choice: [1]}\n", {"exactly one of"}},
      {"controllers: [smc]\nparameters:\n  - {path: sensors.delay, uniform: [0, 3]}\n",
       {"sensors.delay", "a value inside = 1.5"}},
      {"controllers: [smc]\nparameters:\n  - {path: 'controller.lambda[2]', grid: [1]}\n",
       {"index 2 is past the end of 'lambda'"}},
      {"controllers: [smc]\nparameters:\n  - {path: controller.chi_f, grid: [[1, 1]]}\n",
       {"(controller smc)", "chi_f"}},
      {"controllers: [smc]\nset: {sensors.noise_seed: 3}\n", {"noise_seed", "noise_seed: base"}},
      {"controllers: [smc]\nsamples: 0\n", {"samples"}},
      {"controllers: [smc]\nfoo: 1\n", {"unknown key 'foo'"}},
  };
  for (const auto& k : cases) {
    std::string text = head + k.body;
    if (k.body.find("samples:") != std::string::npos) text.replace(text.find("samples: 2\n"), 11, "");
    try {
      (void)parse_campaign(text, "bad.yaml", ".");
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const InputError& e) {
      for (const auto& s : k.says)
        EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << s << " in " << e.what();
    }
  }
  // From the tool: exit 2, the message, and no output folder.
  const fs::path d = scratch("badcli");
  std::ofstream(d / "bad.yaml") << head << "controllers: []\n";
  const auto r = pamctl::testing::shell(std::string(PAMCTL_CLI) + " campaign " + (d / "bad.yaml").string() + " -o " +
                                        (d / "out").string() + " 2>&1");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("empty"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
  const auto s = pamctl::testing::shell(std::string(PAMCTL_CLI) + " campaign " + kSmoke.string() + " --shard 3/3 -o " +
                                        (d / "out").string() + " 2>&1");
  EXPECT_EQ(s.rc, 2) << s.out;
  EXPECT_NE(s.out.find("--shard"), std::string::npos) << s.out;
  fs::remove_all(d);
}

TEST(Campaign, CtrlCLeavesAResumableCampaign) {
  // A real SIGINT to the tool in the middle of a rig campaign (18 runs of 20 s), then --resume.
  const fs::path d = scratch("sigint");
  std::ofstream(d / "rig.yaml") << "name: rig-sigint\nbase: " << PAMCTL_SOURCE_DIR
                                << "/scenarios/robustness/nominal.yaml\ncontrollers: all\nsamples: 2\nseed: 3\n"
                                   "parameters:\n  - {path: plant.payload, uniform: [0, 0.5]}\n";
  const pid_t pid = pamctl::testing::spawn_cli(
      {"campaign", (d / "rig.yaml").string(), "--no-plots", "--no-worst", "--threads", "2", "-o", (d / "cut").string()},
      d / "log");
  ASSERT_GE(pid, 0);
  // Wait for the first finished runs in the staging folder's journal, then Ctrl-C.
  const auto t0 = std::chrono::steady_clock::now();
  for (bool started = false; !started && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120);) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().filename().string().rfind(".cut.tmp-", 0) == 0 && lines(slurp(e.path() / "journal.csv")) >= 3)
        started = true;
  }
  ::kill(pid, SIGINT);
  int st = 0;
  ::waitpid(pid, &st, 0);
  const std::string log = slurp(d / "log");
  ASSERT_TRUE(WIFEXITED(st)) << log;
  if (WEXITSTATUS(st) == 0) GTEST_SKIP() << "the campaign finished before the signal: nothing to resume";
  EXPECT_EQ(WEXITSTATUS(st), 130) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  EXPECT_NE(slurp(d / "cut/campaign.json").find("\"complete\": false"), std::string::npos);
  const std::size_t kept = lines(slurp(d / "cut/journal.csv")) - 1;
  EXPECT_GE(kept, 2u);
  EXPECT_LT(kept, 18u);
  const std::string cli = PAMCTL_CLI, file = (d / "rig.yaml").string();
  const auto resumed = pamctl::testing::shell(cli + " campaign " + file + " --no-plots --no-worst -q --resume -o " +
                                              (d / "cut").string());
  ASSERT_EQ(resumed.rc, 0) << resumed.out;
  const auto straight =
      pamctl::testing::shell(cli + " campaign " + file + " --no-plots --no-worst -q -o " + (d / "straight").string());
  ASSERT_EQ(straight.rc, 0) << straight.out;
  EXPECT_EQ(slurp(d / "cut/runs.csv"), slurp(d / "straight/runs.csv"));
  EXPECT_EQ(lines(slurp(d / "cut/runs.csv")), 19u);
  fs::remove_all(d);
}

// Two SIGINTs 2 ms apart (a fast double Ctrl-C, or `timeout -s INT` on a process group): whether
// the second lands while the first unwinds (the signal-safe fast path) or after, what stays is a
// resumable campaign and no staging folder or lock.
TEST(Campaign, DoubleCtrlCLeavesAResumableCampaignAndNoLitter) {
  const fs::path d = scratch("double-sigint");
  std::ofstream(d / "rig.yaml") << "name: rig-double\nbase: " << PAMCTL_SOURCE_DIR
                                << "/scenarios/robustness/nominal.yaml\ncontrollers: [smc, pid]\nsamples: 40\nseed: 3\n"
                                   "parameters:\n  - {path: plant.payload, uniform: [0, 0.5]}\n";
  const pid_t pid = pamctl::testing::spawn_cli(
      {"campaign", (d / "rig.yaml").string(), "--no-plots", "--no-worst", "--threads", "2", "-o", (d / "cut").string()},
      d / "log");
  ASSERT_GE(pid, 0);
  const auto t0 = std::chrono::steady_clock::now();
  for (bool started = false; !started && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120);) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().filename().string().rfind(".cut.tmp-", 0) == 0 && lines(slurp(e.path() / "journal.csv")) >= 2)
        started = true;
  }
  ::kill(pid, SIGINT);
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGINT);
  int st = 0;
  ::waitpid(pid, &st, 0);
  const std::string log = slurp(d / "log");
  ASSERT_TRUE(WIFEXITED(st)) << log;
  if (WEXITSTATUS(st) == 0) GTEST_SKIP() << "the campaign finished before the signal: nothing to resume";
  EXPECT_EQ(WEXITSTATUS(st), 130) << log;
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().rfind(".cut.", 0), std::string::npos) << "left behind: " << e.path();
  EXPECT_NE(slurp(d / "cut/campaign.json").find("\"complete\": false"), std::string::npos) << log;
  const auto resumed =
      pamctl::testing::shell(std::string(PAMCTL_CLI) + " campaign " + (d / "rig.yaml").string() +
                             " --no-plots --no-worst -q --resume -o " + (d / "cut").string() + " 2>&1");
  ASSERT_EQ(resumed.rc, 0) << resumed.out;
  EXPECT_EQ(lines(slurp(d / "cut/runs.csv")), 81u);
  fs::remove_all(d);
}

// ---- issue 31: hostile campaign files, merges and rows ---------------------------------------------

namespace {

// A campaign of `body` on the paper arm, 1 s runs: quick to run in tests.
const std::string kTinyHead =
    "base: paper-steps\ncontrollers: [smc]\nseed: 4\nset: {simulation.duration: 1, metrics.from: 0.5}\n";

std::string refusal(const std::string& text) {
  try {
    (void)parse_campaign(text, "bad.yaml", ".");
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

std::string numbers(std::size_t n, double from, double step) {
  std::string s = "[";
  for (std::size_t i = 0; i < n; ++i) s += (i ? "," : "") + std::to_string(from + step * static_cast<double>(i));
  return s + "]";
}

std::string cli() { return std::string(PAMCTL_CLI); }

std::string many_keys(int n) {  // "k0: 1, k1: 1, …"
  std::string m;
  for (int i = 0; i < n; ++i) m += (i ? ", k" : "k") + std::to_string(i) + ": 1";
  return m;
}

// The fields of a row without quoted fields (an ok row: no reason).
std::vector<std::string> io_split(const std::string& line, bool& ok) {
  ok = line.find('"') == std::string::npos;
  std::vector<std::string> f(1);
  for (const char ch : line) {
    if (ch == ',')
      f.emplace_back();
    else
      f.back() += ch;
  }
  return f;
}

}  // namespace

TEST(CampaignHostile, NameIsAPlainFolderNameLikeAScenarios) {
  const std::string e = refusal("name: ../../etc\n" + kTinyHead);
  EXPECT_NE(e.find("bad.yaml:1: key 'name'"), std::string::npos) << e;
  EXPECT_NE(e.find("'../../etc' starts with '.'"), std::string::npos) << e;
  EXPECT_NE(refusal("name: sub/dir\n" + kTinyHead).find("'sub/dir' contains '/'"), std::string::npos);
  EXPECT_NE(e.find("results/<name>"), std::string::npos) << e;
  for (const char* bad : {"..", ".hidden", "-rf", "a\\\\b"})
    EXPECT_NE(refusal(std::string("name: '") + bad + "'\n" + kTinyHead).find("key 'name'"), std::string::npos) << bad;
  // From the tool, without -o (the default output results/<name> would be ../etc): exit 2, and
  // nothing is made anywhere.
  const fs::path d = scratch("escape");
  fs::create_directories(d / "w/x");
  std::ofstream(d / "w/x/esc.yaml") << "name: ../../etc\n" << kTinyHead;
  const auto r = pamctl::testing::shell("cd " + (d / "w/x").string() + " && " + cli() + " campaign esc.yaml 2>&1");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("key 'name'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "w/etc"));
  EXPECT_FALSE(fs::exists(d / "w/x/results"));
  fs::remove_all(d);
}

TEST(CampaignHostile, LongListsAreCheckedOncePerKeyAndCapped) {
  const std::string head = "name: big\n" + kTinyHead;
  // 100 000 points of a linspace and 10 000 listed numbers: accepted (checked through their
  // smallest, largest and first fractional value, not one scenario read per value).
  const Campaign lin = parse_campaign(head +
                                          "parameters:\n  - {path: plant.P1, linspace: {from: 0.8, to: 1.2, count: "
                                          "100000}}\n",
                                      "big.yaml", ".");
  EXPECT_EQ(lin.grid_points(), 100000u);
  EXPECT_EQ(lin.run_count(), 100000u);
  EXPECT_EQ(campaign_settings(lin, 99999).front().second, "1.2");
  const Campaign ch = parse_campaign(
      head + "parameters:\n  - {path: plant.P1, choice: " + numbers(10000, 0.8, 4e-5) + "}\n", "big.yaml", ".");
  EXPECT_EQ(ch.random.front().values.size(), 10000u);
  // ... and every listed value still counts: a bad number anywhere, a fraction for a whole-number
  // key, a word the key does not take.
  EXPECT_NE(refusal(head + "parameters:\n  - {path: plant.P1, grid: [1, 1.1, -1, 1.2]}\n").find("the value -1 "),
            std::string::npos);
  EXPECT_NE(refusal(head + "parameters:\n  - {path: sensors.delay, grid: [0, 1, 1.5, 2]}\n").find("the value 1.5 "),
            std::string::npos);
  EXPECT_NE(refusal(head + "parameters:\n  - {path: simulation.integrator, choice: [rk4, dopri5, rk5]}\n")
                .find("the value rk5"),
            std::string::npos);
  // Caps, checked before anything of that size is made, naming the file, line and key.
  struct Case {
    std::string body;
    std::vector<std::string> says;
  };
  std::string words = "[";
  for (int i = 0; i < 60; ++i) words += (i ? ", w" : "w") + std::to_string(i);
  words += "]";
  std::string many = "parameters:\n";
  for (int i = 0; i < 101; ++i) many += "  - {path: 'plant.q" + std::to_string(i) + "', uniform: [0, 1]}\n";
  const std::vector<Case> cases{
      // Counted while the parser streams the file, before a tree of the list is built.
      {"parameters:\n  - {path: plant.P1, choice: " + numbers(20000, 0.8, 1e-6) + "}\n",
       {"bad.yaml:7:", "a list of more than 10 000 entries", "at most 10 000 values", "linspace"}},
      // ... and in the text, before yaml-cpp's scanner holds every token of a flow list.
      {"parameters:\n  - {path: plant.P1, choice: " + numbers(90000, 0.8, 1e-6) + "}\n",
       {"bad.yaml:7:", "more than 50 000 entries in the file's lists"}},
      {"set: {" + many_keys(30000) + "}\n", {"bad.yaml:", "more than 50 000 YAML values"}},
      {"parameters:\n  - {path: plant.P1, linspace: {from: 1, to: 2, count: 100001}}\n",
       {"bad.yaml:7:", "parameters[0].linspace.count", "[2, 100000]"}},
      {"parameters:\n  - {path: plant.P1, linspace: {from: 1, to: 2, count: 1001}}\n"
       "  - {path: plant.P2, linspace: {from: 1, to: 2, count: 1000}}\n",
       {"bad.yaml:8:", "parameters[1]", "'plant.P2'", "at most 1 000 000 grid points"}},
      {"samples: 5000000\ncontrollers: [smc, sta, eafsmc]\n",
       {"key 'samples'", "15 000 000 runs", "at most 10 000 000"}},
      {"parameters:\n  - {path: simulation.integrator, choice: " + words + "}\n  - {path: description, grid: " + words +
           "}\n",
       {"bad.yaml:8:", "parameters[1].grid", "more than 100 different values that are not numbers"}},
      {many, {"bad.yaml:7:", "key 'parameters'", "at most 100 varied keys (got 101)"}},
      {"parameters:\n  - {path: plant.P1, uniform: [-1e308, 1e308]}\n", {"parameters[0].uniform", "entry 1", "1e+300"}},
      {"parameters:\n  - {path: plant.P1, linspace: {from: -1e308, to: 1e308, count: 3}}\n",
       {"parameters[0].linspace.from", "1e+300"}},
      {"parameters:\n  - {path: plant.P1, normal: {mean: 1, std: 1e305}}\n", {"parameters[0].normal.std"}},
      {"parameters:\n  - {path: plant.P1, uniform: 5}\n", {"parameters[0].uniform", "expected a list of 2 numbers"}},
  };
  for (const auto& k : cases) {
    std::string body = k.body;
    std::string text = head + body;
    if (body.find("controllers:") != std::string::npos) text.replace(text.find("controllers: [smc]\n"), 19, "");
    const std::string e = refusal(text);
    for (const auto& s : k.says) EXPECT_NE(e.find(s), std::string::npos) << s << " in " << e.substr(0, 600);
  }
}

TEST(CampaignHostile, AnInterruptStopsThePreCheckAndBeforeTheFirstRunWritesNothing) {
  const std::string text =
      "name: big\n" + kTinyHead + "parameters:\n  - {path: plant.P1, linspace: {from: 0.8, to: 1.2, count: 100000}}\n";
  request_interrupt();
  EXPECT_THROW((void)parse_campaign(text, "big.yaml", "."), Interrupted);
  clear_interrupt();
  // Ctrl-C after the check, before a run ended: no result (not an empty incomplete one) and no
  // staging folder.
  const fs::path d = scratch("early");
  const Campaign c = parse_campaign("name: early\n" + kTinyHead + "samples: 3\n", "early.yaml", ".");
  const CampaignExecutor none = [](const Campaign&, const std::vector<std::size_t>&,
                                   const std::function<void(const CampaignRow&)>&) { request_interrupt(); };
  EXPECT_THROW((void)run_campaign(c, options(d / "out"), none), Interrupted);
  clear_interrupt();
  EXPECT_FALSE(fs::exists(d / "out"));
  EXPECT_TRUE(fs::is_empty(d)) << "a staging folder or lock was left";
  fs::remove_all(d);
}

TEST(CampaignHostile, ProgressEndLineCountsTheRunsDoneAtAnInterrupt) {
  const fs::path d = scratch("progress");
  const Campaign c = parse_campaign("name: prog\n" + kTinyHead + "samples: 6\n", "prog.yaml", ".");
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress p(f, false, false);
    CampaignOptions o = options(d / "out");
    o.worst_runs = false;
    o.progress = &p;
    const CampaignExecutor two = [](const Campaign& cc, const std::vector<std::size_t>& todo,
                                    const std::function<void(const CampaignRow&)>& done) {
      thread_executor(1)(cc, std::vector<std::size_t>(todo.begin(), todo.begin() + 2), done);
      request_interrupt();
    };
    const CampaignReport r = run_campaign(c, o, two);
    clear_interrupt();
    EXPECT_FALSE(r.complete);
    EXPECT_EQ(r.done, 2u);
  }
  std::rewind(f);
  std::string text;
  for (int ch; (ch = std::fgetc(f)) != EOF;) text += static_cast<char>(ch);
  std::fclose(f);
  const std::string last = text.substr(text.rfind("campaign prog:"));
  EXPECT_NE(last.find("2 / 6 runs"), std::string::npos) << text;
  EXPECT_NE(last.find("interrupted"), std::string::npos) << text;
  EXPECT_EQ(text.find("6 / 6 runs"), std::string::npos) << text;
  fs::remove_all(d);
}

TEST(CampaignHostile, MergeRefusesAnInputFolderAsItsOutput) {
  const fs::path d = scratch("mergeself");
  const Campaign c = parse_campaign("name: ms\n" + kTinyHead + "samples: 2\n", "ms.yaml", ".");
  std::vector<fs::path> shards;
  for (std::size_t i = 0; i < 2; ++i) {
    CampaignOptions o = options(d / ("sh" + std::to_string(i)));
    o.shard = i;
    o.shards = 2;
    ASSERT_TRUE(run_campaign(c, o, thread_executor(1)).complete);
    shards.push_back(o.out);
  }
  const std::string before = slurp(d / "sh0/runs.csv");
  fs::create_directory_symlink(d / "sh0", d / "link");
  struct Case {
    fs::path out;
    std::string says;
  };
  for (const Case& k :
       {Case{d / "sh0", "is the shard"}, Case{d / "sh1/", "is the shard"}, Case{d / "x/../sh0", "is the shard"},
        Case{d / "link", "is the shard"}, Case{d / "sh0/merged", "inside the shard"}, Case{d, "holds the shard"}}) {
    CampaignOptions o = options(k.out);
    o.force = true;
    try {
      (void)merge_campaign(shards, o);
      ADD_FAILURE() << "merged into " << k.out;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(k.says), std::string::npos) << k.out << ": " << e.what();
    }
  }
  EXPECT_EQ(slurp(d / "sh0/runs.csv"), before);
  EXPECT_FALSE(fs::exists(d / "sh0/merged"));
  // The tool: exit 2, the shard untouched; a folder of its own works and prints the table.
  const auto r = pamctl::testing::shell(cli() + " campaign merge " + (d / "sh0").string() + " " + (d / "sh1").string() +
                                        " -o " + (d / "sh0").string() + " --force --no-plots 2>&1");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("is the shard"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(d / "sh0/runs.csv"), before);
  const auto ok = pamctl::testing::shell(cli() + " campaign merge " + (d / "sh0").string() + " " +
                                         (d / "sh1").string() + " -o " + (d / "merged").string() + " --no-plots");
  EXPECT_EQ(ok.rc, 0) << ok.out;
  EXPECT_NE(ok.out.find("| controller | runs |"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("\n| smc | 2 |"), std::string::npos) << ok.out;
  fs::remove_all(d);
}

TEST(CampaignHostile, RowsWithMetricsNoRunWritesAreRefused) {
  const Campaign c = parse_campaign("name: rows\n" + kTinyHead + "samples: 2\n", "rows.yaml", ".");
  const CampaignRow r = run_campaign_index(c, 1);
  ASSERT_EQ(r.status, "ok");
  const std::string line = campaign_csv_row(c, r);
  bool ok = true;
  const std::vector<std::string> head = io_split(campaign_csv_header(c), ok);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  };
  const auto with = [&](std::size_t k, const std::string& v) {
    std::vector<std::string> f = io_split(line, ok);
    f[k] = v;
    std::string s;
    for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
    return s;
  };
  struct Case {
    std::string column, value, says;
  };
  for (const Case& k :
       {Case{"rmse_j1", "nan", "finite number ≥ 0"}, Case{"rmse_j1", "-5", "finite number ≥ 0"},
        Case{"energy_j2", "inf", "finite number ≥ 0"}, Case{"tv_j1", "-0.1", "finite number ≥ 0"},
        Case{"saturated_share", "1.5", "share in [0, 1]"}, Case{"saturated_share", "nan", "share in [0, 1]"},
        Case{"sensors.noise_seed", "7", "has the value"}}) {
    try {
      (void)parse_campaign_row(c, with(col(k.column), k.value), "runs.csv:3");
      ADD_FAILURE() << k.column << " = " << k.value << " accepted";
    } catch (const InputError& e) {
      const std::string want = "runs.csv:3: column " + std::to_string(col(k.column) + 1) + " (" + k.column + ")";
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(k.says), std::string::npos) << e.what();
    }
  }
  // What runs do write stays readable: an aborted or refused run has no metrics.
  for (const char* status : {"aborted", "error"}) {
    CampaignRow a = r;
    a.status = status;
    a.reason = "divergence: |e1| = inf";
    a.rmse.clear();
    a.max_abs_e.clear();
    a.total_variation.clear();
    a.energy.clear();
    const std::string al = campaign_csv_row(c, a);
    EXPECT_EQ(campaign_csv_row(c, parse_campaign_row(c, al, "here")), al);
  }
  // merge names the file and line of a doctored runs.csv, and writes nothing.
  const fs::path d = scratch("doctored");
  CampaignOptions o = options(d / "sh0");
  o.shards = 1;
  ASSERT_TRUE(run_campaign(c, o, thread_executor(1)).complete);
  std::string runs = slurp(d / "sh0/runs.csv");
  const std::size_t second = runs.find('\n') + 1;
  const std::string row2 = runs.substr(second, runs.find('\n', second) - second);
  std::vector<std::string> f = io_split(row2, ok);
  f[col("rmse_j1")] = "nan";
  std::string bad;
  for (std::size_t i = 0; i < f.size(); ++i) bad += (i ? "," : "") + f[i];
  runs.replace(second, row2.size(), bad);
  std::ofstream(d / "sh0/runs.csv", std::ios::binary) << runs;
  CampaignOptions mo = options(d / "merged");
  try {
    (void)merge_campaign({d / "sh0"}, mo);
    ADD_FAILURE() << "a NaN RMSE was merged";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((d / "sh0/runs.csv").string() + ":2: column"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "merged"));
  fs::remove_all(d);
}

TEST(CampaignHostile, APerJointKeyTakesOneNumberForEveryJoint) {
  // A scenario.
  const Scenario s = parse_scenario("controller: {type: smc, lambda: 5.9}\n", "one.yaml");
  EXPECT_NE(s.effective_yaml.find("lambda: [5.9, 5.9]"), std::string::npos) << s.effective_yaml;
  try {
    (void)parse_scenario("controller: {type: smc, lambda: -1}\n", "neg.yaml");
    ADD_FAILURE() << "lambda: -1 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("for every joint"), std::string::npos) << e.what();
  }
  // A campaign's set: and a varied per-joint key.
  const Campaign c = parse_campaign(
      "name: lam\n" + kTinyHead + "parameters:\n  - {path: controller.lambda, uniform: [4, 6]}\n", "lam.yaml", ".");
  const Scenario run0 = campaign_scenario(c, 0);
  const std::string v = campaign_settings(c, 0).front().second;
  EXPECT_NE(run0.effective_yaml.find("lambda: [" + v + ", " + v + "]"), std::string::npos) << run0.effective_yaml;
  const Campaign fixed = parse_campaign(
      "name: lam\nbase: paper-steps\ncontrollers: [smc]\nset: {controller.lambda: 5.9}\n", "lam.yaml", ".");
  EXPECT_NE(campaign_scenario(fixed, 0).effective_yaml.find("lambda: [5.9, 5.9]"), std::string::npos);
}

TEST(CampaignHostile, TheToolPrintsTheResultTable) {
  const fs::path d = scratch("table");
  std::ofstream(d / "t.yaml") << "name: tbl\n" << kTinyHead << "samples: 2\n";
  const auto r = pamctl::testing::shell(cli() + " campaign " + (d / "t.yaml").string() + " --no-plots --no-worst -o " +
                                        (d / "out").string() + " 2>/dev/null");
  ASSERT_EQ(r.rc, 0) << r.out;
  const std::string md = slurp(d / "out/summary.md");
  const std::string table = md.substr(md.find("| controller | runs |"));
  EXPECT_NE(r.out.find(table), std::string::npos) << r.out << "\n---\n" << md;
  // -q silences the progress lines (stderr), not the result (stdout).
  const auto q = pamctl::testing::shell(cli() + " campaign " + (d / "t.yaml").string() +
                                        " --no-plots --no-worst -q --force -o " + (d / "out").string() + " 2>&1");
  ASSERT_EQ(q.rc, 0) << q.out;
  EXPECT_NE(q.out.find(table), std::string::npos) << q.out;
  EXPECT_EQ(q.out.find(" runs, "), std::string::npos) << "a progress line under -q: " << q.out;
  EXPECT_NE(q.out.find("results in"), std::string::npos) << q.out;
  fs::remove_all(d);
}

// The one executor of every parallel job (parallel.hpp): each index once, a worker number below
// the thread count, the first exception rethrown once the workers have joined (and the others
// stopped), an interrupt ending the hand-out with Interrupted.
TEST(Campaign, ParallelForRunsEachIndexOnceAndRethrowsTheFirstError) {
  std::vector<int> seen(1000, 0);
  std::atomic<bool> worker_ok{true};
  parallel_for(seen.size(), 4, [&](std::size_t i, unsigned w) {
    if (w >= 4) worker_ok = false;
    ++seen[i];
  });
  EXPECT_TRUE(worker_ok);
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), 1000);
  std::atomic<int> ran{0};
  try {
    parallel_for(100000, 3, [&](std::size_t i, unsigned) {
      ++ran;
      if (i == 10) throw std::runtime_error("ten");
    });
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "ten");
  }
  EXPECT_LT(ran.load(), 100000);
  clear_interrupt();
  std::atomic<int> n{0};
  EXPECT_THROW(parallel_for(100000, 2,
                            [&](std::size_t i, unsigned) {
                              ++n;
                              if (i == 5) request_interrupt();
                            }),
               Interrupted);
  clear_interrupt();
  EXPECT_LT(n.load(), 100000);
  EXPECT_NO_THROW(parallel_for(0, 0, [](std::size_t, unsigned) {}));
}
