// EAFSMC's warm start (issue 21, part 2, the other way): `controller.warm_start: DIR` reads the
// F̂_j, b̂_jk, ĥ_j files an earlier run wrote (FLL, or FIS) through fuzzylite's importers. The
// warm controller starts at the earlier run's final consequents, tracks the paper's steps better
// in its first 5 s than a cold one, and refuses files of another rule grid, naming file and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"
#include "support/files.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

// One folder per process: CTest runs each test of the suite in its own process, two at a time,
// and one's TearDown must not remove the other's files.
const fs::path kDir = fs::temp_directory_path() / ("pamctl-test-warm-start-" + std::to_string(::getpid()));

Scenario scenario(const std::string& controller_yaml, const std::string& extra = "") {
  return parse_scenario("name: warm-test\ncontroller:\n" + controller_yaml + extra, "warm-test.yaml", kDir);
}

const Eafsmc& eafsmc_of(const Controller& c) { return dynamic_cast<const Eafsmc&>(c); }

std::string error_of(const std::string& controller_yaml) {
  try {
    (void)scenario(controller_yaml);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

class WarmStart : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(kDir);
    RunOptions o;
    o.plots = false;
    cold_ = new RunOutcome(run_scenario(scenario("  type: eafsmc\n"), kDir / "cold", o));
  }
  static void TearDownTestSuite() {
    delete cold_;
    fs::remove_all(kDir);
  }
  static RunOutcome* cold_;
};
RunOutcome* WarmStart::cold_ = nullptr;

TEST_F(WarmStart, StartsAtTheEarlierRunsFinalConsequents) {
  ASSERT_FALSE(cold_->sim.aborted);
  const EafsmcState& end = eafsmc_of(*cold_->final_controller).state();
  for (const char* dir : {"cold/fuzzy", "cold"}) {  // the fuzzy/ folder, or the run's folder
    SCOPED_TRACE(dir);
    const auto warm = make_controller(scenario(std::string("  type: eafsmc\n  warm_start: ") + dir + "\n"));
    const EafsmcState& start = eafsmc_of(*warm).state();
    // Equal but for |θ| < 1e-16, which fuzzylite's formatter writes as 0 (fuzzy/export.hpp).
    EXPECT_LE((Eigen::MatrixXd(start.grid) - Eigen::MatrixXd(end.grid)).cwiseAbs().maxCoeff(), 1e-16);
    EXPECT_LE((start.theta_h - end.theta_h).cwiseAbs().maxCoeff(), 1e-16);
    EXPECT_GT(Eigen::MatrixXd(start.grid).leftCols(2).cwiseAbs().maxCoeff(), 1.0);  // adapted, not θ_f0 = 0
  }
  // FIS files alone give the same start.
  fs::create_directories(kDir / "fis-only");
  for (const auto& e : fs::directory_iterator(kDir / "cold/fuzzy"))
    if (e.path().extension() == ".fis") fs::copy_file(e.path(), kDir / "fis-only" / e.path().filename());
  const auto from_fis = make_controller(scenario("  type: eafsmc\n  warm_start: fis-only\n"));
  const auto from_fll = make_controller(scenario("  type: eafsmc\n  warm_start: cold/fuzzy\n"));
  EXPECT_EQ(Eigen::MatrixXd(eafsmc_of(*from_fis).state().grid), Eigen::MatrixXd(eafsmc_of(*from_fll).state().grid));
  EXPECT_EQ(eafsmc_of(*from_fis).state().theta_h, eafsmc_of(*from_fll).state().theta_h);
}

// The figure: a warm-started paper-steps run tracks better in its first 5 s.
TEST_F(WarmStart, TracksBetterInTheFirstFiveSeconds) {
  RunOptions o;
  o.plots = false;
  const std::string window = "metrics:\n  from: 0\n  to: 5\n";
  const RunOutcome cold = run_scenario(scenario("  type: eafsmc\n", window), kDir / "cold-5", o);
  const RunOutcome warm =
      run_scenario(scenario("  type: eafsmc\n  warm_start: cold/fuzzy\n", window), kDir / "warm-5", o);
  ASSERT_FALSE(cold.sim.aborted);
  ASSERT_FALSE(warm.sim.aborted);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto &c = cold.metrics.joints[j], &w = warm.metrics.joints[j];
    std::printf(
        "warm start, first 5 s, joint %zu: RMSE %.4e -> %.4e rad (%.1f %%), IAE %.4e -> %.4e, rms(s) %.4e -> %.4e\n",
        j + 1, c.rmse, w.rmse, 100.0 * (w.rmse / c.rmse - 1.0), c.iae, w.iae, c.rms_s, w.rms_s);
    EXPECT_LT(w.rmse, c.rmse) << "joint " << j + 1;
    EXPECT_LT(w.iae, c.iae) << "joint " << j + 1;
    EXPECT_LT(w.rms_s, 0.9 * c.rms_s) << "joint " << j + 1;
  }
  // The effective configuration records the warm start, so the run can be repeated from it.
  EXPECT_NE(pamctl::test::slurp(kDir / "warm-5/config.yaml").find("warm_start: cold/fuzzy"), std::string::npos);
}

TEST_F(WarmStart, RefusesFilesOfAnotherRuleGridNamingFileAndKey) {
  // Another controller type.
  std::string e = error_of("  type: smc\n  warm_start: cold/fuzzy\n");
  EXPECT_NE(e.find("warm_start"), std::string::npos) << e;
  EXPECT_NE(e.find("eafsmc has"), std::string::npos) << e;
  // No such folder.
  e = error_of("  type: eafsmc\n  warm_start: nowhere\n");
  EXPECT_NE(e.find("nowhere: no such folder"), std::string::npos) << e;
  EXPECT_NE(e.find("controller.warm_start"), std::string::npos) << e;
  // Five membership functions per input instead of seven: another grid.
  e = error_of("  type: eafsmc\n  mf_grid: paper-eq46-5\n  warm_start: cold/fuzzy\n");
  EXPECT_NE(e.find("F_1.fll"), std::string::npos) << e;
  EXPECT_NE(e.find("terms"), std::string::npos) << e;
  // Other premise gains: the same term names with other memberships.
  e = error_of("  type: eafsmc\n  premise_gain: [2, 2]\n  warm_start: cold/fuzzy\n");
  EXPECT_NE(e.find("membership differs"), std::string::npos) << e;
  // A damaged file: fuzzylite's complaint, with the file's name.
  fs::create_directories(kDir / "bad");
  for (const auto& f : fs::directory_iterator(kDir / "cold/fuzzy"))
    fs::copy_file(f.path(), kDir / "bad" / f.path().filename());
  {
    std::string t = pamctl::test::slurp(kDir / "bad/B_12.fll");
    t.replace(t.find("Constant"), 8, "Konstant");
    std::ofstream(kDir / "bad/B_12.fll", std::ios::binary) << t;
  }
  e = error_of("  type: eafsmc\n  warm_start: bad\n");
  EXPECT_NE(e.find("B_12.fll"), std::string::npos) << e;
  // A B̂ outside the projection set: a tighter σ_min than the run had (its b̂_11 reaches ≈ 0.2).
  e = error_of("  type: eafsmc\n  projection:\n    sigma_min: 0.5\n  warm_start: cold/fuzzy\n");
  EXPECT_NE(e.find("projection set"), std::string::npos) << e;
}

}  // namespace
