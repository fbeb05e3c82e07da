// `--plugin FILE` and a scenario's `plugins:` through the real binaries (PAMCTL_CLI,
// PAMCTL_MPI_CLI): the example's terminal SMC (examples/cpp-plugin/) in controllers, run,
// compare, campaign (threads and MPI ranks), tune and rt --lockstep (its log equal to run's), and
// the refusals and failures of tests/plugins/ with their exit statuses (docs/own-law-cpp.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pamctl/control/plugin_abi.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using pamctl::testing::Proc;

namespace {

const std::string kTsmc = PAMCTL_PLUGIN_TSMC;

Proc cli(const std::string& args) { return pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1"); }
bool has(const Proc& p, const std::string& what) { return p.out.find(what) != std::string::npos; }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-cli-plugin-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A CSV log: its header and rows of numbers.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
};
Csv read_csv(const fs::path& f) {
  Csv c;
  std::ifstream in(f);
  std::string line;
  std::getline(in, line);
  std::stringstream h(line);
  for (std::string n; std::getline(h, n, ',');) c.names.push_back(n);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream r(line);
    for (std::string v; std::getline(r, v, ',');) row.push_back(std::strtod(v.c_str(), nullptr));
    c.rows.push_back(std::move(row));
  }
  return c;
}

TEST(CliPlugin, ControllersListsThePluginsLawWithItsFileAndParameters) {
  const Proc list = cli("controllers --plugin " + kTsmc);
  ASSERT_EQ(list.rc, 0) << list.out;
  EXPECT_TRUE(has(list, "tsmc  ")) << list.out;
  EXPECT_TRUE(has(list, "[two-link and pam-rig plants] [plug-in " + fs::canonical(kTsmc).string() + "]")) << list.out;
  const Proc one = cli("controllers tsmc --plugin " + kTsmc);
  ASSERT_EQ(one.rc, 0) << one.out;
  EXPECT_TRUE(has(one, "beta = [2, 2] [rad^(1-gamma)/s]")) << one.out;
  // Without --plugin the type is unknown, and the built-ins' list is what it was.
  const Proc without = cli("controllers tsmc");
  EXPECT_EQ(without.rc, 2) << without.out;
  EXPECT_TRUE(has(without, "unknown controller 'tsmc'")) << without.out;
  EXPECT_FALSE(has(cli("controllers"), "plug-in"));
}

// run tracks paper-steps (bounds of tests/control/test_plugin.cpp), rt --lockstep writes the same
// log (every column of run's log equal, the rt log adds its timing columns), and a scenario's
// `plugins:` key does what --plugin does.
TEST(CliPlugin, RunAndRtLockstepGiveTheSameLogAndTrackPaperSteps) {
  const fs::path d = scratch("run");
  const std::string plain = (d / "plain.yaml").string();  // paper-steps, 6 s, with the plug-in's law
  std::ofstream(plain) << "name: plain\ncontroller: {type: tsmc}\nsimulation: {duration: 6}\n";
  const Proc run = cli("run " + plain + " --plugin " + kTsmc + " --no-plots -o " + (d / "run").string());
  ASSERT_EQ(run.rc, 0) << run.out;
  const auto m = nlohmann::json::parse(slurp(d / "run/metrics.json"));
  EXPECT_EQ(m["controller"], "tsmc");
  EXPECT_EQ(m["status"], "ok");
  for (int j = 0; j < 2; ++j) EXPECT_LT(m["joints"][j]["rmse_rad"].get<double>(), 0.003) << j;
  // config.yaml names the plug-in that brought the law: it runs again without --plugin.
  const std::string config = slurp(d / "run/config.yaml");
  EXPECT_TRUE(has(Proc{0, config}, "type: tsmc")) << config;
  EXPECT_TRUE(has(Proc{0, config}, "plugins:\n  - " + fs::canonical(kTsmc).string())) << config;
  const Proc rerun = cli("run " + (d / "run/config.yaml").string() + " --no-plots -o " + (d / "rerun").string());
  ASSERT_EQ(rerun.rc, 0) << rerun.out;
  EXPECT_EQ(slurp(d / "rerun/log.csv"), slurp(d / "run/log.csv"));
  const Proc rt = cli("rt " + plain + " --lockstep --plugin " + kTsmc + " -o " + (d / "rt").string());
  ASSERT_EQ(rt.rc, 0) << rt.out;
  const Csv a = read_csv(d / "run/log.csv"), b = read_csv(d / "rt/log.csv");
  ASSERT_EQ(a.rows.size(), b.rows.size());
  ASSERT_GT(a.rows.size(), 5000u);
  ASSERT_GE(b.names.size(), a.names.size());
  for (std::size_t c = 0; c < a.names.size(); ++c) {
    ASSERT_EQ(a.names[c], b.names[c]);
    for (std::size_t k = 0; k < a.rows.size(); ++k) ASSERT_EQ(a.rows[k][c], b.rows[k][c]) << a.names[c] << " row " << k;
  }
  // The scenario's plugins: key, relative to its folder.
  fs::create_directories(d / "lib");
  fs::copy_file(kTsmc, d / "lib/libtsmc.so");
  std::ofstream(d / "s.yaml") << "name: plain\nplugins: [lib/libtsmc.so]\ncontroller: {type: tsmc}\n"
                              << "simulation: {duration: 6}\n";
  const Proc keyed = cli("run " + (d / "s.yaml").string() + " --no-plots -o " + (d / "keyed").string());
  ASSERT_EQ(keyed.rc, 0) << keyed.out;
  EXPECT_EQ(slurp(d / "keyed/log.csv"), slurp(d / "run/log.csv"));
  // config.yaml holds the absolute path: it runs again from elsewhere.
  EXPECT_TRUE(has(Proc{0, slurp(d / "keyed/config.yaml")}, fs::canonical(d / "lib/libtsmc.so").string()));
  const Proc again = cli("run " + (d / "keyed/config.yaml").string() + " --no-plots -o " + (d / "again").string());
  ASSERT_EQ(again.rc, 0) << again.out;
  EXPECT_EQ(slurp(d / "again/log.csv"), slurp(d / "run/log.csv"));
  fs::remove_all(d);
}

TEST(CliPlugin, CompareCampaignAndTuneRunThePluginsLaw) {
  const fs::path d = scratch("verbs");
  const Proc cmp =
      cli("compare paper-steps --plugin " + kTsmc + " --controllers smc,tsmc --no-plots -o " + (d / "cmp").string());
  ASSERT_EQ(cmp.rc, 0) << cmp.out;
  EXPECT_TRUE(has(cmp, "tsmc")) << cmp.out;
  std::ofstream(d / "camp.yaml") << "name: plugin-camp\nbase: paper-steps\ncontrollers: [smc, tsmc]\nsamples: 2\n"
                                 << "seed: 1\nset: {simulation.duration: 2, metrics.from: 0.5}\n"
                                 << "parameters:\n  - {path: plant.P1, uniform: [0.9, 1.1]}\n";
  const Proc camp = cli("campaign " + (d / "camp.yaml").string() + " --plugin " + kTsmc +
                        " --threads 2 --no-plots -o " + (d / "camp").string());
  ASSERT_EQ(camp.rc, 0) << camp.out;
  EXPECT_TRUE(has(Proc{0, slurp(d / "camp/runs.csv")}, "tsmc")) << camp.out;
#ifdef PAMCTL_MPI_CLI
  const Proc ranks = pamctl::testing::shell(
      std::string("ASAN_OPTIONS=detect_leaks=0 OMPI_MCA_rmaps_base_oversubscribe=1 ") + PAMCTL_MPIEXEC +
      " --allow-run-as-root --oversubscribe -np 2 " + PAMCTL_MPI_CLI + " campaign " + (d / "camp.yaml").string() +
      " --plugin " + kTsmc + " --no-plots -q -o " + (d / "mpi").string() + " 2>&1");
  ASSERT_EQ(ranks.rc, 0) << ranks.out;
  EXPECT_EQ(slurp(d / "mpi/runs.csv"), slurp(d / "camp/runs.csv"));
#endif
  std::ofstream(d / "tune.yaml") << "name: tune-tsmc\ncontroller: tsmc\nbase: paper-steps\n"
                                 << "parameters:\n  - {key: beta, min: 0.5, max: 10, scale: log}\n"
                                 << "cases:\n  - {name: nominal, set: {simulation.duration: 3, metrics.from: 0.5}}\n"
                                 << "objective: {over: worst, terms: [{metric: rmse, weight: 1}]}\n"
                                 << "budget: {evaluations: 8}\nalgorithm: nlopt:LN_BOBYQA\nseed: 1\n";
  const Proc tune = cli("tune " + (d / "tune.yaml").string() + " --plugin " + kTsmc + " -o " + (d / "tune").string());
  ASSERT_EQ(tune.rc, 0) << tune.out;
  EXPECT_TRUE(has(tune, "tune: 8 evaluations")) << tune.out;
  EXPECT_TRUE(has(Proc{0, slurp(d / "tune/tuned.yaml")}, "type: tsmc")) << tune.out;
  fs::remove_all(d);
}

// A law that throws at t >= 3 s: an aborted run (exit 3) whose reason names the message and the
// time; a bad status likewise; a constructor's throw is bad input (exit 2).
TEST(CliPlugin, AFailingLawEndsTheRunCleanly) {
  const fs::path d = scratch("fail");
  const std::string plugin = " --plugin " + std::string(PAMCTL_PLUGIN_FAILING_LAWS);
  const auto scenario = [&](const std::string& type) {
    const fs::path f = d / (type + ".yaml");
    std::ofstream(f) << "controller: {type: " << type << "}\nsimulation: {duration: 5}\n";
    return f.string();
  };
  const Proc thrown = cli("run " + scenario("test-throw") + plugin + " --no-plots -o " + (d / "t").string());
  EXPECT_EQ(thrown.rc, 3) << thrown.out;
  EXPECT_TRUE(has(thrown,
                  "the law raised an error at t = 3.000000 s (sample 3000): exception in update(): "
                  "deliberate failure of the test law (std::runtime_error)"))
      << thrown.out;
  const Proc rt = cli("rt " + scenario("test-throw") + " --lockstep" + plugin + " -o " + (d / "rt").string());
  EXPECT_EQ(rt.rc, 3) << rt.out;
  EXPECT_TRUE(has(rt, "at t = 3.000000 s (sample 3000): exception in update(): deliberate failure")) << rt.out;
  const Proc bad = cli("run " + scenario("test-bad-status") + plugin + " --no-plots -o " + (d / "b").string());
  EXPECT_EQ(bad.rc, 3) << bad.out;
  EXPECT_TRUE(has(bad, "non-finite value in controller at t = 3.000000 s")) << bad.out;
  const Proc ctor = cli("run " + scenario("test-ctor-throws") + plugin + " --no-plots -o " + (d / "c").string());
  EXPECT_EQ(ctor.rc, 2) << ctor.out;
  EXPECT_TRUE(has(ctor, "pamctl: error: controller 'test-ctor-throws' (plug-in ")) << ctor.out;
  EXPECT_TRUE(has(ctor, "the test law's constructor fails on purpose")) << ctor.out;
  EXPECT_FALSE(fs::exists(d / "c"));
  fs::remove_all(d);
}

// Refused plug-ins: exit 2, the message names the file and what is expected, nothing is written.
TEST(CliPlugin, RefusedPluginsExitTwoNamingTheFileAndWriteNothing) {
  const fs::path d = scratch("refused");
  const auto refused = [&](const std::string& file, const std::string& words) {
    const Proc p = cli("run paper-steps --plugin " + file + " --no-plots -o " + (d / "out").string());
    EXPECT_EQ(p.rc, 2) << p.out;
    EXPECT_TRUE(has(p, "pamctl: error: --plugin: ")) << p.out;
    EXPECT_TRUE(has(p, words)) << p.out;
    EXPECT_FALSE(fs::exists(d / "out")) << file;
  };
  refused(PAMCTL_PLUGIN_WRONG_ABI,
          "refused: built for another pamctl or C++ toolchain (pamctl version: the plug-in "
          "has '0.0.9', this pamctl '" +
              std::string(pamctl::kPluginPamctlVersion) + "'");
  refused(PAMCTL_PLUGIN_NOT_A_PLUGIN, "not a pamctl plug-in: it has no pamctl_plugin_descriptor() entry point");
  refused(PAMCTL_PLUGIN_CLASH, "controller type 'smc' is a built-in controller of pamctl");
  refused((d / "missing.so").string(), "plug-in file '" + (d / "missing.so").string() + "' does not exist");
  fs::copy_file(kTsmc, d / "libcopy.so");
  const Proc twice = cli("controllers --plugin " + kTsmc + " --plugin " + (d / "libcopy.so").string());
  EXPECT_EQ(twice.rc, 2) << twice.out;
  EXPECT_TRUE(has(twice, "controller type 'tsmc' is registered already by plug-in " + fs::canonical(kTsmc).string()))
      << twice.out;
  fs::remove_all(d);
}

}  // namespace
