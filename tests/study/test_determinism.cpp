// Determinism: the same scenario (and noise seed) gives bit-identical logs. Every case runs twice
// through the study API into two folders and the written files are compared byte for byte (logs
// hold shortest round-trip text, so equal text is equal bits). Timing values (metrics.json,
// tables) are not compared. Runs are shortened to keep the suite fast under the sanitizers.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/study/compare.hpp"
#include "pamctl/study/reproduce.hpp"
#include "pamctl/study/run.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

// One scenario to run twice. `scenario` is a built-in name or a file under the source tree;
// `controller` (optional) switches the controller by name; runs stop at `duration` seconds.
struct Case {
  std::string scenario;
  std::string controller = "";
  double duration = 3.0;
};

// Adding a scenario is one line here (noise: its sensors.noise_seed makes the run repeatable).
const std::vector<Case> kCases{
    {"paper-steps", "smc"},
    {"paper-steps", "eafsmc"},
    {"paper-ellipse", "eafsmc"},
    {"scenarios/robustness/sensor-noise.yaml"},          // encoder + pressure noise, seeded
    {"scenarios/faults/encoder-dropout.yaml", "", 6.6},  // noise + a fault and the supervisor
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.scenario << " " << c.controller; }

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string n = fs::path(info.param.scenario).stem().string();
  if (!info.param.controller.empty()) n += "_" + info.param.controller;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

Scenario shortened(Scenario s, double duration) {
  s.simulation.duration = std::min(s.simulation.duration, duration);
  s.metrics.t_from = std::min(s.metrics.t_from, s.simulation.duration / 2);
  s.metrics.t_to = std::min(s.metrics.t_to, s.simulation.duration);
  return s;
}

Scenario make(const Case& c) {
  const bool file = c.scenario.find('/') != std::string::npos;
  Scenario s = file ? load_scenario(fs::path(PAMCTL_SOURCE_DIR) / c.scenario) : builtin_scenario(c.scenario);
  if (!c.controller.empty()) s = with_controller(s, c.controller);
  return shortened(s, c.duration);
}

using pamctl::test::slurp;

// The files whose bytes must repeat: logs and effective configurations (not metrics.json and
// tables, which carry wall and step times).
bool compared(const fs::path& p) {
  const std::string f = p.filename().string();
  return (f.rfind("log", 0) == 0 && p.extension() == ".csv") || f == "config.yaml";
}

// Relative paths of the compared files under dir, sorted.
std::vector<fs::path> files_under(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && compared(e.path())) out.push_back(fs::relative(e.path(), dir));
  std::sort(out.begin(), out.end());
  return out;
}

// Line (1-based) where two texts first differ, for the failure message.
std::size_t first_difference_line(const std::string& a, const std::string& b) {
  const auto m = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
  return static_cast<std::size_t>(std::count(a.begin(), m.first, '\n')) + 1;
}

// Same compared files in both folders, byte for byte; returns how many were compared.
std::size_t expect_identical_trees(const fs::path& a, const fs::path& b) {
  const auto fa = files_under(a), fb = files_under(b);
  EXPECT_EQ(fa, fb) << "different files in " << a << " and " << b;
  std::size_t n = 0;
  for (const auto& rel : fa) {
    if (!fs::exists(b / rel)) continue;
    const std::string x = slurp(a / rel), y = slurp(b / rel);
    EXPECT_FALSE(x.empty()) << rel;
    EXPECT_TRUE(x == y) << rel << ": " << x.size() << " vs " << y.size() << " bytes, first difference on line "
                        << first_difference_line(x, y);
    ++n;
  }
  return n;
}

class Determinism : public testing::Test {
 protected:
  void SetUp() override {
    std::string name = testing::UnitTest::GetInstance()->current_test_info()->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    dir_ = fs::temp_directory_path() / ("pamctl_determinism_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

RunOptions no_plots() {
  RunOptions o;
  o.plots = false;
  return o;
}

class DeterminismRun : public Determinism, public testing::WithParamInterface<Case> {};

TEST_P(DeterminismRun, SameScenarioTwiceGivesIdenticalFiles) {
  const Scenario s = make(GetParam());
  const RunOutcome first = run_scenario(s, dir_ / "a", no_plots());
  const RunOutcome second = run_scenario(s, dir_ / "b", no_plots());
  EXPECT_EQ(first.sim.aborted, second.sim.aborted);
  EXPECT_EQ(expect_identical_trees(dir_ / "a", dir_ / "b"), 2u);  // log(.aborted).csv + config.yaml
  // A noisy scenario must depend on its seed, or the check above proves nothing about the noise.
  if (s.simulation.sensors.noise_std > 0) {
    Scenario other = s;
    ++other.simulation.sensors.noise_seed;
    (void)run_scenario(other, dir_ / "c", no_plots());
    const fs::path log = first.sim.aborted ? "log.aborted.csv" : "log.csv";
    EXPECT_NE(slurp(dir_ / "a" / log), slurp(dir_ / "c" / log)) << "noise_seed has no effect";
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, DeterminismRun, testing::ValuesIn(kCases), case_name);

// One scenario, several controllers (pamctl compare).
TEST_F(Determinism, CompareTwiceGivesIdenticalFiles) {
  const Scenario s = shortened(builtin_scenario("paper-steps"), 3.0);
  const std::vector<std::string> controllers{"smc", "eafsmc", "fsmc", "pid", "ctc"};
  (void)run_compare(s, controllers, dir_ / "a", no_plots());
  (void)run_compare(s, controllers, dir_ / "b", no_plots());
  EXPECT_EQ(expect_identical_trees(dir_ / "a", dir_ / "b"), 2 * controllers.size());
}

// The whole study (pamctl reproduce) runs its (reference, controller) pairs on a thread pool, in
// whatever order the threads take them. A few of its runs, repeated one at a time here exactly as
// reproduce() sets them up, must give the same files (one study run instead of two keeps the test
// short).
TEST_F(Determinism, ReproduceParallelRunsMatchSequentialRuns) {
  ReproduceOptions opt;
  opt.figures = false;
  opt.noise_robustness = false;  // writes no run folders (test_noise_robustness.cpp)
  opt.campaign_samples = 0;      // nor does the robustness campaign (3/4 of the study's time)
  opt.fault_samples = 0;         // nor the fault campaign
  (void)reproduce(dir_ / "study", opt);
  const std::vector<std::pair<std::string, std::string>> picks{
      {"paper-steps", "eafsmc"}, {"paper-ellipse", "fcmac-smc"}, {"paper-ellipse", "smc"}};
  const auto controllers = study_controllers();
  for (const auto& [ref, label] : picks) {
    SCOPED_TRACE(ref + "/" + label);
    const auto sc = std::find_if(controllers.begin(), controllers.end(),
                                 [&, &label = label](const StudyController& c) { return c.label == label; });
    ASSERT_NE(sc, controllers.end());
    (void)run_scenario(study_scenario(ref, *sc), dir_ / "alone" / ref / label, no_plots());  // as in reproduce()
    EXPECT_EQ(expect_identical_trees(dir_ / "study" / "runs" / ref / label, dir_ / "alone" / ref / label), 2u);
  }
}

}  // namespace
