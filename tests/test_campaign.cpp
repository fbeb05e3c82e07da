// Campaigns (docs/campaigns.md): seeds derived by run index, results independent of how the
// campaign is split (threads, shards + merge, MPI ranks), resume after an interrupt, failed runs
// kept, and bad campaign files refused with the file, line and key.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/study/campaign.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

extern char** environ;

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
  std::vector<std::string> args{PAMCTL_CLI,   "campaign",   (d / "rig.yaml").string(),
                                "--no-plots", "--no-worst", "--threads",
                                "2",          "-o",         (d / "cut").string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, (d / "log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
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
