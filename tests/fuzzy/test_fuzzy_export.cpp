// EAFSMC's adapted fuzzy systems out through fuzzylite's exporters and back in through its
// importers (issue 21, part 2): each FLL and FIS file, imported by fuzzylite and evaluated at 1000
// random surface values, gives pamctl's own estimate (Eafsmc::evaluate) to within 1e-12.
#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"
#include "support/files.hpp"
#include "support/fuzzylite_bridge.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

using pamctl::test::slurp;

}  // namespace

TEST(FuzzyExport, AdaptedEafsmcSystemsRoundTripThroughFuzzylite) {
  const fs::path d = fs::temp_directory_path() / "pamctl-test-fuzzy-export";
  fs::remove_all(d);
  RunOptions o;
  o.plots = false;
  o.lyapunov = false;
  for (const char* scenario : {"paper-steps", "rig"}) {
    SCOPED_TRACE(scenario);
    const Scenario s =
        std::string(scenario) == "rig"
            ? with_controller(load_scenario(fs::path(PAMCTL_SOURCE_DIR) / "scenarios/robustness/nominal.yaml"),
                              "eafsmc")
            : with_controller(builtin_scenario("paper-steps"), "eafsmc");
    const RunOutcome r = run_scenario(s, d / scenario, o);
    ASSERT_FALSE(r.sim.aborted);
    const Controller* law = r.final_controller.get();
    if (const auto* drive = dynamic_cast<const PamDrive*>(law)) law = &drive->inner();  // the rig drives in volts
    const auto& eaf = dynamic_cast<const Eafsmc&>(*law);
    const auto systems = eaf.fuzzy_systems();
    ASSERT_EQ(systems.size(), 8u);  // F_1, F_2, B_11, B_12, B_21, B_22, H_1, H_2
    // fuzzylite drops rules firing at most macheps (1e-6 by default): 0 keeps every rule.
    const test_support::MachEpsGuard eps(0.0);
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> us(-3.0, 3.0);  // premise gain × s spans eq 46's [−1, 1] and beyond
    double worst = 0;
    for (const auto& sys : systems) {
      SCOPED_TRACE(sys.name);
      for (const char* ext : {".fll", ".fis"}) {
        const fs::path f = d / scenario / "fuzzy" / (sys.name + ext);
        ASSERT_TRUE(fs::exists(f)) << f;
        std::unique_ptr<fl::Engine> e(std::string(ext) == ".fll" ? fl::FllImporter().fromFile(f.string())
                                                                 : fl::FisImporter().fromFile(f.string()));
        std::string why;
        ASSERT_TRUE(e->isReady(&why)) << why;
        // Every consequent reads back as the same double (17 significant digits, small ones too),
        // but for |θ| < 1e-16, which fuzzylite's formatter writes as 0 (export.hpp).
        const fl::OutputVariable* y = e->getOutputVariable(0);
        ASSERT_EQ(y->numberOfTerms(), sys.consequents.size());
        for (std::size_t l = 0; l < sys.consequents.size(); ++l) {
          const double c = sys.consequents[l];
          ASSERT_EQ(dynamic_cast<const fl::Constant&>(*y->getTerm(l)).getValue(), std::abs(c) < 1e-16 ? 0.0 : c)
              << ext << " C" << l;
        }
        if (std::string(ext) == ".fis") {  // FIS has no "not locked" or "no default": as the FLL says
          for (auto* in : e->inputVariables()) in->setLockValueInRange(false);
          e->getOutputVariable(0)->setLockValueInRange(false);
        }
        for (int n = 0; n < 1000; ++n) {
          Eigen::VectorXd sv(2);
          sv << us(rng) / eaf.config().premise_gain[0], us(rng) / eaf.config().premise_gain[1];
          Eigen::VectorXd F, H;
          Eigen::MatrixXd B;
          eaf.evaluate(sv, F, B, H);
          const char kind = sys.name[0];
          const int j = sys.name[2] - '1';
          double ours = 0;
          if (kind == 'F') ours = F[j];
          if (kind == 'B') ours = B(j, sys.name[3] - '1');
          if (kind == 'H') ours = H[j];
          for (std::size_t i = 0; i < e->numberOfInputVariables(); ++i)
            e->getInputVariable(i)->setValue(kind == 'H' ? sv[j] : sv[static_cast<Eigen::Index>(i)]);
          e->process();
          const double theirs = e->getOutputVariable(0)->getValue();
          ASSERT_TRUE(std::isfinite(theirs)) << ext << " point " << n;
          EXPECT_NEAR(theirs, ours, 1e-12 * std::max(1.0, std::abs(ours))) << ext << " point " << n;
          worst = std::max(worst, std::abs(theirs - ours) / std::max(1.0, std::abs(ours)));
        }
      }
    }
    RecordProperty(std::string("max_rel_difference_") + scenario, std::to_string(worst));
    std::printf(
        "fuzzy export round trip (%s): max |fuzzylite - pamctl| / max(1, |pamctl|) = %.3g over 8 systems x 2 "
        "formats x 1000 points\n",
        scenario, worst);
    // The consequents are written in full: a non-trivial adapted value appears with 17 digits.
    EXPECT_NE(slurp(d / scenario / "fuzzy/F_1.fll").find("Constant"), std::string::npos);
  }
}

// The FSMC family's rule tables (fsmc.hpp: FuzzySlidingModeController::fuzzy_systems): the
// learned table of an ASOFSMC run on the rig (inputs s_j, ṡ_j) and of an e-de-all SOFSMC run on
// the paper arm (inputs e_1, ė_1, e_2, ė_2), each imported by fuzzylite from FLL and FIS and
// evaluated at 1000 random inputs, inside and beyond the saturation, against table_output().
TEST(FuzzyExport, FsmcRuleTablesRoundTripThroughFuzzylite) {
  const fs::path d = fs::temp_directory_path() / "pamctl-test-fuzzy-export-fsmc";
  fs::remove_all(d);
  RunOptions o;
  o.plots = false;
  o.lyapunov = false;
  struct Case {
    const char* name;
    Scenario s;
  };
  std::vector<Case> cases;
  cases.push_back(
      {"rig-asofsmc",
       with_controller(load_scenario(fs::path(PAMCTL_SOURCE_DIR) / "scenarios/robustness/nominal.yaml"), "asofsmc")});
  cases.push_back({"paper-sofsmc-e-de-all",
                   with_controller_section(builtin_scenario("paper-steps"), "{type: sofsmc, input_set: e-de-all}")});
  const test_support::MachEpsGuard eps(0.0);
  for (const auto& [name, s] : cases) {
    SCOPED_TRACE(name);
    const RunOutcome r = run_scenario(s, d / name, o);
    ASSERT_FALSE(r.sim.aborted);
    const Controller* law = r.final_controller.get();
    if (const auto* drive = dynamic_cast<const PamDrive*>(law)) law = &drive->inner();
    const auto& fsmc = dynamic_cast<const FuzzySlidingModeController&>(*law);
    const auto systems = fsmc.fuzzy_systems();
    ASSERT_EQ(systems.size(), 2u);  // U_1, U_2
    const FsmcConfig& c = fsmc.config();
    EXPECT_EQ(systems[0].inputs.size(), c.inputs == FsmcInputs::SurfacePair ? 2u : 4u);
    // Learning moved the table off its initial one: the export carries the learned values.
    EXPECT_NE(introspect(*make_controller(s)).fuzzy_systems()[0].consequents, systems[0].consequents);
    std::mt19937_64 rng(22);
    std::uniform_real_distribution<double> u(-1.5, 1.5);  // beyond ±1: the saturated shoulders
    double worst = 0;
    for (std::size_t j = 0; j < systems.size(); ++j) {
      const auto& sys = systems[j];
      for (const char* ext : {".fll", ".fis"}) {
        const fs::path f = d / name / "fuzzy" / (sys.name + ext);
        ASSERT_TRUE(fs::exists(f)) << f;
        std::unique_ptr<fl::Engine> e(std::string(ext) == ".fll" ? fl::FllImporter().fromFile(f.string())
                                                                 : fl::FisImporter().fromFile(f.string()));
        std::string why;
        ASSERT_TRUE(e->isReady(&why)) << why;
        ASSERT_EQ(e->numberOfInputVariables(), sys.inputs.size());
        if (std::string(ext) == ".fis") {
          for (auto* in : e->inputVariables()) in->setLockValueInRange(false);
          e->getOutputVariable(0)->setLockValueInRange(false);
        }
        std::vector<double> x(sys.inputs.size());
        for (int n = 0; n < 1000; ++n) {
          for (std::size_t i = 0; i < x.size(); ++i) {
            x[i] = u(rng) / sys.gains[i];
            e->getInputVariable(i)->setValue(x[i]);
          }
          e->process();
          const double ours = fsmc.table_output(j, x), theirs = e->getOutputVariable(0)->getValue();
          ASSERT_TRUE(std::isfinite(theirs)) << ext << " point " << n;
          EXPECT_NEAR(theirs, ours, 1e-12 * std::max(1.0, std::abs(ours))) << ext << " point " << n;
          worst = std::max(worst, std::abs(theirs - ours) / std::max(1.0, std::abs(ours)));
        }
      }
    }
    std::printf(
        "fsmc rule-table round trip (%s): max |fuzzylite - pamctl| / max(1, |pamctl|) = %.3g over %zu "
        "tables x 2 formats x 1000 points\n",
        name, worst, systems.size());
  }
}

// `--fuzzy-snapshots`: the systems written at t = 5 s of a 20 s run are those a 5 s run ends with
// (the loop is deterministic), byte for byte; a snapshot at the duration is the final export; a
// time outside the run is refused before anything is written, naming the option and the span.
TEST(FuzzyExport, SnapshotsAreTheSystemsAtThoseTimes) {
  const fs::path d = fs::temp_directory_path() / "pamctl-test-fuzzy-snapshots";
  fs::remove_all(d);
  const Scenario s = with_controller(builtin_scenario("paper-steps"), "eafsmc");
  RunOptions o;
  o.plots = false;
  o.fuzzy_snapshots = {5.0, 20.0};
  ASSERT_FALSE(run_scenario(s, d / "full", o).sim.aborted);
  RunOptions plain;
  plain.plots = false;
  ASSERT_FALSE(run_scenario(with_settings(s, {{"simulation.duration", "5"}}, "test"), d / "five", plain).sim.aborted);
  for (const char* name : {"F_1", "F_2", "B_11", "B_12", "B_21", "B_22", "H_1", "H_2"})
    for (const char* ext : {".fll", ".fis"}) {
      const std::string f = std::string(name) + ext;
      EXPECT_EQ(slurp(d / "full/fuzzy/at-5s" / f), slurp(d / "five/fuzzy" / f)) << f;
      EXPECT_EQ(slurp(d / "full/fuzzy/at-20s" / f), slurp(d / "full/fuzzy" / f)) << f;
    }
  EXPECT_NE(slurp(d / "full/fuzzy/at-5s/F_1.fll"), slurp(d / "full/fuzzy/F_1.fll"));  // it adapts after 5 s
  o.fuzzy_snapshots = {5.0, 21.0};
  try {
    (void)run_scenario(s, d / "refused", o);
    ADD_FAILURE() << "a snapshot after the end was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--fuzzy-snapshots: 21 s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(0, 20]"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "refused"));
  fs::remove_all(d);
}

// A system above the export limit (EAFSMC on the 6-link arm: 117 649 rules × 48 systems, about
// 1 GB of FLL/FIS) is not written; NOT-EXPORTED.txt says which system and why.
TEST(FuzzyExport, SystemsAboveTheRuleLimitAreNotWrittenAndSaySo) {
  const fs::path d = fs::temp_directory_path() / "pamctl-test-fuzzy-export-limit";
  fs::remove_all(d);
  fuzzy::FuzzySystem big;
  big.name = "F_1";
  big.consequents.assign(fuzzy::kMaxExportRules + 1, 0.0);
  std::string why;
  EXPECT_FALSE(fuzzy::exportable({big}, &why));
  EXPECT_NE(why.find("F_1 has 20001 rules"), std::string::npos) << why;
  const auto written = fuzzy::write_fuzzy_systems({big}, d);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0].filename(), "NOT-EXPORTED.txt");
  EXPECT_NE(slurp(written[0]).find("limited to 20000 rules per system"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "F_1.fll"));
  big.consequents.resize(fuzzy::kMaxExportRules);
  EXPECT_TRUE(fuzzy::exportable({big}));
  fs::remove_all(d);
}

// fuzzylite keeps its number format in process-wide globals, which the export sets to full
// precision while it writes: exports on several threads at once (pamctl reproduce runs its runs
// in parallel) each write the same full-precision text a lone export writes. Before the export
// took a lock, a thread restoring fuzzylite's 3 decimals left another's file at 3 decimals.
TEST(FuzzyExport, ExportsOnSeveralThreadsAreEachTheLoneExport) {
  const auto c = make_controller(with_controller(builtin_scenario("paper-steps"), "fsmc"));
  const auto systems = introspect(*c).fuzzy_systems();
  ASSERT_FALSE(systems.empty());
  const std::string fis = fuzzy::to_fis(systems[0]), fll = fuzzy::to_fll(systems[0]);
  ASSERT_NE(fis.find("e-01"), std::string::npos) << fis;  // scientific, 16 decimals
  constexpr int kThreads = 4, kRounds = 200;
  std::vector<int> wrong(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < kRounds; ++i)
        if (fuzzy::to_fis(systems[0]) != fis || fuzzy::to_fll(systems[0]) != fll) ++wrong[static_cast<std::size_t>(t)];
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(wrong[static_cast<std::size_t>(t)], 0) << "thread " << t;
}
