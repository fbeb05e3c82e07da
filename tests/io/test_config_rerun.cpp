// config.yaml is what ran: every config.yaml that `reproduce` and `compare` write, run again
// with `pamctl run`'s own path (load_scenario + run_scenario), gives the same log byte for byte,
// and names the controller that ran.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "pamctl/io/scenario.hpp"
#include "pamctl/study/compare.hpp"
#include "pamctl/study/reproduce.hpp"
#include "pamctl/study/run.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using namespace pamctl;
using pamctl::test::slurp;

namespace {

class ConfigRerun : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pamctl_rerun_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Re-runs every config.yaml below `root`; returns how many were checked.
  std::size_t rerun_all(const fs::path& root) {
    std::size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      if (e.path().filename() != "config.yaml") continue;
      const fs::path run = e.path().parent_path();
      SCOPED_TRACE(fs::relative(run, root).string());
      const Scenario s = load_scenario(e.path());
      RunOptions o;
      o.plots = false;
      const fs::path again = dir_ / "again" / std::to_string(reruns_++);
      const RunOutcome r = run_scenario(s, again, o);
      const char* log = r.sim.aborted ? "log.aborted.csv" : "log.csv";
      EXPECT_TRUE(fs::exists(run / log)) << "the original run and the re-run disagree on aborting";
      const std::string a = slurp(run / log), b = slurp(again / log);
      EXPECT_FALSE(a.empty());
      EXPECT_TRUE(a == b) << log << " differs (" << a.size() << " vs " << b.size() << " bytes)";
      EXPECT_EQ(slurp(run / "config.yaml"), slurp(again / "config.yaml")) << "config.yaml is not a fixed point";
      ++n;
    }
    return n;
  }
  fs::path dir_;
  std::size_t reruns_ = 0;
};

TEST_F(ConfigRerun, EveryReproduceConfigGivesTheSameLog) {
  ReproduceOptions opt;
  opt.figures = false;
  opt.noise_robustness = false;  // writes no run folders (test_noise_robustness.cpp)
  opt.campaign_samples = 0;      // nor does the robustness campaign (3/4 of the study's time)
  opt.fault_samples = 0;         // nor the fault campaign
  (void)reproduce(dir_ / "study", opt);
  // Each study run's config names its own controller (not the scenario's smc).
  EXPECT_NE(slurp(dir_ / "study/runs/paper-steps/eafsmc/config.yaml").find("  type: eafsmc\n"), std::string::npos);
  EXPECT_NE(slurp(dir_ / "study/runs/paper-steps/eafsmc-printed-gains/config.yaml").find("paper-corrected"),
            std::string::npos);
  EXPECT_NE(slurp(dir_ / "study/runs/paper-ellipse/asofsmc-all/config.yaml").find("input_set: e-de-all"),
            std::string::npos);
  EXPECT_NE(slurp(dir_ / "study/runs/paper-steps/eafsmc-paper-literal/config.yaml").find("paper-literal"),
            std::string::npos);
  EXPECT_EQ(rerun_all(dir_ / "study"), 2 * study_controllers().size() + 1);
}

TEST_F(ConfigRerun, EveryCompareConfigGivesTheSameLog) {
  Scenario rig = load_scenario(fs::path(PAMCTL_SOURCE_DIR) / "scenarios/robustness/nominal.yaml");
  rig = with_settings(rig, {{"simulation.duration", "3"}, {"metrics.from", "1"}, {"metrics.to", "3"}}, "test");
  const std::vector<std::string> all = controller_types();
  RunOptions o;
  o.plots = false;
  (void)run_compare(rig, all, dir_ / "rig", o);
  for (const auto& c : all)
    EXPECT_NE(slurp(dir_ / "rig" / c / "config.yaml").find("  type: " + c + "\n"), std::string::npos) << c;
  EXPECT_EQ(rerun_all(dir_ / "rig"), all.size());
  // A scenario with a controllers.<type> entry: the entry's values are what ran.
  const Scenario steps = with_settings(builtin_scenario("paper-steps"),
                                       {{"simulation.duration", "3"},
                                        {"metrics.from", "1"},
                                        {"metrics.to", "3"},
                                        {"controllers", "{pid: {Kp: [123, 45]}}"}},
                                       "test");
  (void)run_compare(steps, {"smc", "pid"}, dir_ / "steps", o);
  EXPECT_NE(slurp(dir_ / "steps/pid/config.yaml").find("Kp: [123, 45]"), std::string::npos);
  EXPECT_EQ(rerun_all(dir_ / "steps"), 2u);
}

}  // namespace
