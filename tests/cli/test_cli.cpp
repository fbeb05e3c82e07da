// The command-line tool end to end: outputs on success, clear errors and no output on failure.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/process.hpp"

namespace fs = std::filesystem;

namespace {
using pamctl::testing::Proc;
Proc run(const std::string& args) { return pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1"); }
fs::path fresh(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("pamctl_cli_" + name);
  fs::remove_all(d);
  return d;
}
}  // namespace

TEST(Cli, RunWithoutArgumentsWritesLogMetricsConfigAndPlots) {
  const auto dir = fresh("default");
  const Proc p = run("run -o " + dir.string());
  ASSERT_EQ(p.rc, 0) << p.out;
  for (const char* f : {"log.csv", "metrics.json", "config.yaml", "plots/tracking_1.png", "plots/error_2.png",
                        "plots/control_1.png", "plots/surface_2.png"}) {
    ASSERT_TRUE(fs::exists(dir / f)) << f;
    EXPECT_GT(fs::file_size(dir / f), 100u) << f;
  }
  std::ifstream js(dir / "metrics.json");
  const auto j = nlohmann::json::parse(js);
  EXPECT_EQ(j["scenario"], "paper-steps");
  EXPECT_EQ(j["controller"], "smc");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_LT(j["joints"][0]["max_abs_e_rad"].get<double>(), 0.02);
  // Nothing but the result folder is left behind (no staging folders).
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".pamctl_cli_default.tmp"), std::string::npos);
}

TEST(Cli, BadScenarioFailsNamingTheKeyAndWritesNothing) {
  const auto dir = fresh("bad");
  const auto yaml = fs::temp_directory_path() / "pamctl_cli_bad.yaml";
  std::ofstream(yaml) << "simulation:\n  period: -1\n";
  const Proc p = run("run " + yaml.string() + " -o " + dir.string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("simulation.period"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find(yaml.string() + ":2:"), std::string::npos) << p.out;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Cli, BadCommandLineValuesAreRejected) {
  EXPECT_NE(run("select-k --k-trial -5 3").rc, 0);
  EXPECT_NE(run("frobnicate").rc, 0);
  const Proc p = run("run /nonexistent.yaml -o /tmp/pamctl_cli_never");
  EXPECT_EQ(p.rc, 2);
  EXPECT_NE(p.out.find("/nonexistent.yaml"), std::string::npos);
  EXPECT_FALSE(fs::exists("/tmp/pamctl_cli_never"));
}

TEST(Cli, SelectKPrintsTheBoundAndTheSuggestedGains) {
  const Proc p = run("select-k");
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_NE(p.out.find("joint 1: max |df| ="), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("suggested K2 ="), std::string::npos) << p.out;
}
