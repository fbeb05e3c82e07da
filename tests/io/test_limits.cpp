// Limits before work (issue 14, item 3): the log's memory estimated and refused before a run,
// non-regular input files refused without opening them, the CSV reader's size limits, the
// adaptive integrator's bounded work, and unknown keys explained (look-alike characters, near
// misses, keys given in the wrong section).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"
#include "support/input_files.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

std::string parse_error(const std::string& yaml) {
  const std::string msg = pamctl::test::scenario_error(yaml);
  return msg.empty() ? "<accepted>" : msg;
}

void expect_all(const std::string& msg, const std::vector<std::string>& needles) {
  for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "missing '" << n << "' in:\n" << msg;
}

using TempDir = pamctl::test::InputFilesTest;

template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<not an InputError: ") + e.what() + ">";
  }
  return "<accepted>";
}

struct Built {
  std::unique_ptr<Plant> plant;
  std::unique_ptr<Reference> ref;
  std::unique_ptr<Controller> ctrl;
};
Built build(const Scenario& s) { return {make_plant(s), make_reference(s), make_controller(s)}; }

}  // namespace

// ---- 1. log memory ---------------------------------------------------------------------------------

// The estimate is exact for a complete run: rows, columns and bytes of the log it keeps
// (the log reserves at most one row more than it fills).
TEST(LogBudget, EstimateEqualsTheLogOfASmallRun) {
  for (const std::string extra : {"", "sensors: {noise_std: 1.0e-4}\n", "controller: {type: eafsmc}\n",
                                  "plant: {type: pam-rig}\n", "plant: {type: pam-rig}\ncontroller: {type: fsmc}\n"}) {
    for (const int every : {1, 3, 7, 1000}) {
      for (const double duration : {0.05, 0.0503, 0.211}) {
        SCOPED_TRACE(extra + " log_every " + std::to_string(every) + " duration " + std::to_string(duration));
        Scenario s = parse_scenario(extra + "simulation: {duration: " + std::to_string(duration) +
                                        ", log_every: " + std::to_string(every) + "}\nmetrics: {from: 0}\n",
                                    "small.yaml");
        Built b = build(s);
        const LogEstimate e = estimate_log(*b.plant, *b.ctrl, s.simulation);
        const SimulationResult r = simulate(*b.plant, *b.ref, *b.ctrl, s.simulation);
        ASSERT_FALSE(r.aborted) << r.abort_reason;
        EXPECT_EQ(e.rows, r.log.rows());
        EXPECT_EQ(e.cols, r.log.cols());
        EXPECT_EQ(e.bytes, static_cast<double>(r.log.rows() * r.log.cols() * sizeof(double)));
      }
    }
  }
}

TEST(LogBudget, TooLargeALogIsRefusedBeforeTheRunNamingKeysEstimateAndTheLogEveryThatFits) {
  const Scenario s = parse_scenario("simulation: {duration: 100000}\n", "long.yaml");
  Built b = build(s);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = input_error([&] { (void)simulate(*b.plant, *b.ref, *b.ctrl, s.simulation); });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);  // nothing ran
  expect_all(msg, {"'simulation.duration'", "'simulation.period'", "'simulation.log_every'", "17.1 GiB",
                   "100000001 rows x 23 signals", "100000 / 0.001 / 1", "limit of 2 GiB",
                   "raise simulation.log_every to 9 or more"});
  // 9 fits, 8 does not
  SimulationConfig c = s.simulation;
  c.log_every = 9;
  EXPECT_LE(estimate_log(*b.plant, *b.ctrl, c).bytes, 2048.0 * 1048576.0);
  EXPECT_NO_THROW(check_log_budget(*b.plant, *b.ctrl, c));
  c.log_every = 8;
  EXPECT_GT(estimate_log(*b.plant, *b.ctrl, c).bytes, 2048.0 * 1048576.0);
  EXPECT_THROW(check_log_budget(*b.plant, *b.ctrl, c), InputError);
  // the scenario-level check names the file first
  const std::string named = input_error([&] { check_log_budget(s); });
  EXPECT_EQ(named.rfind("long.yaml: keys 'simulation.duration'", 0), 0u) << named;
}

TEST(LogBudget, SuggestedLogEveryIsTheSmallestThatFitsForManyLimits) {
  const Scenario base = parse_scenario("", "base.yaml");
  Built b = build(base);
  for (const double mib : {1.0, 3.0, 10.0, 777.0}) {
    for (const double duration : {20.0, 123.4, 5000.0}) {
      SimulationConfig c = base.simulation;
      c.max_log_mib = mib;
      c.duration = duration;
      const double limit = mib * 1048576.0;
      if (estimate_log(*b.plant, *b.ctrl, c).bytes <= limit) continue;
      const std::string msg = input_error([&] { check_log_budget(*b.plant, *b.ctrl, c); });
      // "... log_every to N or more" (no <regex>: GCC 12's -Wmaybe-uninitialized misfires in it under ASan)
      const std::string lead = "log_every to ";
      const auto at = msg.find(lead);
      ASSERT_NE(at, std::string::npos) << msg;
      ASSERT_NE(msg.find(" or more", at), std::string::npos) << msg;
      c.log_every = std::stoi(msg.substr(at + lead.size()));
      EXPECT_LE(estimate_log(*b.plant, *b.ctrl, c).bytes, limit) << msg;
      c.log_every -= 1;
      EXPECT_GT(estimate_log(*b.plant, *b.ctrl, c).bytes, limit) << msg;
    }
  }
}

TEST(LogBudget, TheLimitIsAScenarioKeyWrittenToTheConfigOnlyWhenGiven) {
  const Scenario def = parse_scenario("", "a.yaml");
  EXPECT_EQ(def.simulation.max_log_mib, 2048.0);
  EXPECT_EQ(def.effective_yaml.find("max_log_mib"), std::string::npos) << def.effective_yaml;
  const Scenario small = parse_scenario("simulation: {max_log_mib: 1}\n", "small.yaml");
  EXPECT_NE(small.effective_yaml.find("max_log_mib: 1"), std::string::npos) << small.effective_yaml;
  EXPECT_EQ(parse_scenario(small.effective_yaml, "again.yaml").effective_yaml, small.effective_yaml);
  // 20001 rows x 23 signals x 8 bytes = 3.5 MiB > 1 MiB
  const std::string msg = input_error([&] { check_log_budget(small); });
  expect_all(msg, {"small.yaml: keys", "3.51 MiB", "limit of 1 MiB (simulation.max_log_mib: 1)",
                   "raise simulation.log_every to 4 or more"});
  expect_all(parse_error("simulation: {max_log_mib: 0.5}\n"),
             {"bad.yaml:1: key 'simulation.max_log_mib': expected a number >= 1 (got 0.5)"});
}

TEST(LogBudget, NineHundredNinetyNineThousandSecondsIsAnInputErrorNotBadAlloc) {
  const Scenario s = parse_scenario("simulation: {duration: 999999}\n", "huge.yaml");
  Built b = build(s);
  const std::string msg = input_error([&] { (void)simulate(*b.plant, *b.ref, *b.ctrl, s.simulation); });
  expect_all(msg, {"'simulation.log_every'", "171 GiB", "raise simulation.log_every to 86 or more"});
}

// ---- 2. non-regular input files --------------------------------------------------------------------

TEST_F(TempDir, ScenarioThatIsNotARegularFileIsRefusedAtOnce) {
  const fs::path f = fifo("pipe.yaml");  // opening it would block until a writer comes
  expect_all(input_error([&] { (void)load_scenario(f); }),
             {f.string() + ": scenario file must be a regular file, but this is a FIFO (named pipe)"});
  fs::create_directory(dir_ / "folder.yaml");
  expect_all(input_error([&] { (void)load_scenario(dir_ / "folder.yaml"); }),
             {(dir_ / "folder.yaml").string() + ": scenario file must be a regular file, but this is a directory"});
  if (fs::exists("/dev/zero"))
    expect_all(input_error([&] { (void)load_scenario("/dev/zero"); }),
               {"/dev/zero: scenario file must be a regular file, but this is a character device"});
  expect_all(input_error([&] { (void)load_scenario(dir_ / "absent.yaml"); }),
             {(dir_ / "absent.yaml").string() + ": cannot open scenario file: no such file"});
}

TEST_F(TempDir, SymlinkToARegularScenarioIsRead) {
  const fs::path real = write("real.yaml", "name: linked\n");
  fs::create_symlink(real, dir_ / "link.yaml");
  EXPECT_EQ(load_scenario(dir_ / "link.yaml").name, "linked");
}

TEST_F(TempDir, CsvReferenceThatIsNotARegularFileIsRefusedAtOnce) {
  const fs::path f = fifo("pipe.csv");
  expect_all(input_error([&] { CsvReference r(f, 2); }),
             {f.string() + ": reference CSV file must be a regular file, but this is a FIFO (named pipe)"});
  fs::create_directory(dir_ / "folder.csv");
  expect_all(input_error([&] { CsvReference r(dir_ / "folder.csv", 2); }),
             {"folder.csv: reference CSV file must be a regular file, but this is a directory"});
  if (fs::exists("/dev/zero"))
    expect_all(input_error([&] { CsvReference r("/dev/zero", 2); }),
               {"/dev/zero: reference CSV file must be a regular file"});
  // through a scenario, as `pamctl run` reads it
  write("ref.yaml", "reference: {type: csv, file: pipe.csv}\n");
  const Scenario s = load_scenario(dir_ / "ref.yaml");
  expect_all(input_error([&] { (void)make_reference(s); }), {"pipe.csv: reference CSV file must be a regular file"});
}

// ---- 3. CSV reader limits ----------------------------------------------------------------------------

TEST_F(TempDir, CsvLimitsNameFileAndLine) {
  const fs::path ok = write("ok.csv", "t,q1,q2\n0,0,0\n# comment\n0.1,0.1,0.2\n0.2,0.2,0.4\n0.3,0.3,0.6\n");
  EXPECT_NO_THROW(CsvReference(ok, 2));
  CsvLimits rows;
  rows.max_rows = 3;
  expect_all(input_error([&] { CsvReference r(ok, 2, rows); }),
             {ok.string() + ":6: more than 3 data rows (the limit of a reference CSV file)"});
  rows.max_rows = 4;
  EXPECT_NO_THROW(CsvReference(ok, 2, rows));
  CsvLimits line;
  line.max_line = 11;  // "0.1,0.1,0.2" has 11
  EXPECT_NO_THROW(CsvReference(ok, 2, line));
  line.max_line = 10;
  expect_all(input_error([&] { CsvReference r(ok, 2, line); }), {ok.string() + ":4: line longer than 10 characters"});
  CsvLimits bytes;
  bytes.max_bytes = 20;
  expect_all(input_error([&] { CsvReference r(ok, 2, bytes); }),
             {ok.string() + ": reference CSV file larger than 20 bytes (60 bytes)"});
}

TEST_F(TempDir, CsvLineWithoutEndIsStoppedAtTheLineLimit) {
  // 64 MiB of digits without a newline: refused at line 3 having held at most 64 KiB of it.
  const fs::path p = dir_ / "endless.csv";
  {
    std::ofstream f(p, std::ios::binary);
    f << "t,q1,q2\n0,0,0\n1,";
    const std::string chunk(1 << 20, '1');
    for (int i = 0; i < 64; ++i) f << chunk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  expect_all(input_error([&] { CsvReference r(p, 2); }),
             {p.string() + ":3: line longer than 65536 characters (the limit of a reference CSV line)"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST_F(TempDir, CsvLargerThanTheDefaultLimitIsRefusedBeforeReading) {
  const fs::path p = dir_ / "sparse.csv";
  std::ofstream(p) << "t,q1,q2\n";
  fs::resize_file(p, (std::uintmax_t{256} << 20) + 1);  // sparse: no disk used
  expect_all(input_error([&] { CsvReference r(p, 2); }), {p.string() + ": reference CSV file larger than 256 MiB"});
}

// ---- 4. the adaptive integrator --------------------------------------------------------------------

TEST(AdaptiveIntegrator, ToleranceRangesAreCheckedAtReadTime) {
  expect_all(parse_error("simulation: {integrator: dopri5, abs_tol: 1.0e-300}\n"),
             {"bad.yaml:1: key 'simulation.abs_tol': expected a number >= 1e-14 (got 1e-300)"});
  expect_all(parse_error("simulation: {integrator: dopri5, rel_tol: 1.0e-300}\n"),
             {"bad.yaml:1: key 'simulation.rel_tol': expected a number in [1e-12, 1] (got 1e-300)"});
  expect_all(parse_error("simulation: {rel_tol: 2}\n"), {"key 'simulation.rel_tol': expected a number in [1e-12, 1]"});
  EXPECT_NO_THROW((void)parse_scenario("simulation: {integrator: dopri5, abs_tol: 1.0e-14, rel_tol: 1.0e-12}\n", "a"));
}

TEST(AdaptiveIntegrator, ImpossibleTolerancesAbortTheRunInsteadOfHanging) {
  // Set past the reader's ranges (a library caller): the run stops as numerical trouble.
  for (const double tol : {1e-300, 1e-30}) {
    SCOPED_TRACE(tol);
    Scenario s = parse_scenario("simulation: {integrator: dopri5, duration: 1}\nmetrics: {from: 0}\n", "tol.yaml");
    s.simulation.abs_tol = s.simulation.rel_tol = tol;
    Built b = build(s);
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationResult r = simulate(*b.plant, *b.ref, *b.ctrl, s.simulation);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
    ASSERT_TRUE(r.aborted);
    expect_all(r.abort_reason,
               {"numerical trouble: the adaptive integrator (dopri5)",
                "in the control period from t = ", "simulation.abs_tol / simulation.rel_tol are too tight"});
    EXPECT_GE(r.log.rows(), 1u);  // the samples before the trouble are kept
  }
}

TEST(AdaptiveIntegrator, TightestAllowedTolerancesStillRunOnTheRig) {
  Scenario s = parse_scenario(
      "plant: {type: pam-rig}\nsimulation: {integrator: dopri5, duration: 0.2, abs_tol: 1.0e-14, rel_tol: 1.0e-12}\n"
      "metrics: {from: 0}\n",
      "tight.yaml");
  Built b = build(s);
  const SimulationResult r = simulate(*b.plant, *b.ref, *b.ctrl, s.simulation);
  EXPECT_FALSE(r.aborted) << r.abort_reason;
}

// ---- 5. a too-short duration names the user's keys ---------------------------------------------------

TEST(ShortDuration, NamesSimulationDurationAndMetricsFromAsWritten) {
  expect_all(parse_error("name: short\nsimulation:\n  duration: 1\n"),
             {"bad.yaml:3: key 'simulation.duration': the run (simulation.duration = 1 s) ends before the metrics "
              "window starts (metrics.from = 2 s); make simulation.duration longer than 2 s or metrics.from smaller "
              "than 1 s"});
  // the default duration: named at metrics.from, the line the user wrote
  expect_all(parse_error("metrics:\n  from: 30\n"),
             {"bad.yaml:2: key 'metrics.from': the run (simulation.duration = 20 s, the default) ends before",
              "metrics.from = 30 s"});
  EXPECT_EQ(parse_error("simulation: {duration: 1}\n").find("metrics.to"), std::string::npos);
  EXPECT_NO_THROW((void)parse_scenario("simulation: {duration: 1}\nmetrics: {from: 0.5}\n", "ok.yaml"));
}

// ---- 6. non-ASCII look-alike characters --------------------------------------------------------------

TEST(UnknownKey, CyrillicLookAlikeIsPointedOut) {
  expect_all(parse_error("simul\u0430tion: {duration: 5}\n"),
             {"bad.yaml:1: unknown key 'simul\u0430tion' (allowed here: ",
              "; the key contains non-ASCII character U+0430 (CYRILLIC SMALL LETTER A, looks like 'a') at position 5 "
              "(counting from 0); did you mean 'simulation'?"});
}

TEST(UnknownKey, GreekLookAlikeInANestedSection) {
  expect_all(
      parse_error("simulation:\n  durati\u03bfn: 5\n"),
      {"bad.yaml:2: unknown key 'simulation.durati\u03bfn'",
       "U+03BF (GREEK SMALL LETTER OMICRON, looks like 'o') at position 6", "did you mean 'simulation.duration'?"});
}

TEST(UnknownKey, InvisibleCharacterAndInvalidUtf8) {
  expect_all(parse_error("plant:\n  P1\u200b: 1\n"),
             {"unknown key 'plant.P1\u200b'", "U+200B (ZERO WIDTH SPACE) at position 2", "did you mean 'plant.P1'?"});
  expect_all(parse_error("pl\xe9nt: {}\n"), {"contains byte 0xE9, which is not UTF-8 text, at position 2"});
  // a non-ASCII character outside the table: named by its code point
  expect_all(parse_error("simulati\u00f6n: {}\n"),
             {"contains non-ASCII character U+00F6 at position 8", "did you mean 'simulation'?"});
}

TEST(UnknownKey, LookAlikeInAChoiceValue) {
  expect_all(parse_error("controller: {type: \u0455mc}\n"), {"key 'controller.type': expected one of smc, ",
                                                             "(got '\u0455mc'); the value contains non-ASCII character "
                                                             "U+0455 (CYRILLIC SMALL LETTER DZE, looks like 's') at "
                                                             "position 0 (counting from 0); did you mean 'smc'?"});
}

// ---- 7. did you mean ---------------------------------------------------------------------------------

namespace {
// Places a key 'lambda' can go: controller.lambda and controllers.<type>.lambda for every
// registered type that declares one.
std::size_t lambda_places() {
  std::size_t n = 1;
  for (const auto& t : controller_types())
    for (const auto& p : controller_parameters(t))
      if (p.key == "lambda") ++n;
  return n;
}
}  // namespace

TEST(UnknownKey, MisplacedKeyPointsToItsSection) {
  expect_all(parse_error("duration: 5\n"),
             {"bad.yaml:1: unknown key 'duration' (allowed here: ",
              "supervisor); did you mean 'simulation.duration' or 'plant.disturbances[].duration'?"});
  expect_all(parse_error("simulation: {noise_std: 0.1}\n"), {"did you mean 'sensors.noise_std'?"});
  expect_all(parse_error("plant: {hf_cutoff: 5}\n"), {"did you mean 'metrics.hf_cutoff'?"});
  expect_all(parse_error("lambda: [1, 2]\n"),
             {"did you mean 'controller.lambda', 'controllers.asofsmc.lambda' or 'controllers.eafsmc.lambda' (or " +
              std::to_string(lambda_places() - 3) + " more places)?"});
}

TEST(UnknownKey, NearMissSpellingInTheSameSection) {
  expect_all(parse_error("simulation: {duraton: 5}\n"),
             {"unknown key 'simulation.duraton'", "did you mean 'simulation.duration'?"});
  expect_all(parse_error("simulation: {Duration: 5}\n"), {"did you mean 'simulation.duration'?"});
  expect_all(parse_error("simulaton: {}\n"), {"did you mean 'simulation'?"});
  expect_all(parse_error("controller: {switchnig: sign}\n"), {"did you mean 'controller.switching'?"});
  // near misses in other sections when nothing here comes close
  expect_all(parse_error("durration: 5\n"), {"did you mean 'simulation.duration'"});
  // nothing close: no guess
  EXPECT_EQ(parse_error("simulation: {xyzzy: 1}\n").find("did you mean"), std::string::npos);
  EXPECT_EQ(parse_error("controller: {B: 1}\n").find("did you mean"), std::string::npos);  // one letter: no guess
}

TEST(UnknownKey, LongKeysCostNoGuesswork) {
  const std::string key(1000, 'd');
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = parse_error("simulation: {" + key + ": 1}\n" + key + ": 2\n");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  expect_all(msg, {"unknown key 'simulation." + key + "'"});
  EXPECT_EQ(msg.find("did you mean"), std::string::npos);
}

TEST(UnknownKey, KeyOfAnotherTypeSaysSo) {
  expect_all(parse_error("controller: {type: smc, chi_f: [1, 2]}\n"),
             {"unknown key 'controller.chi_f'",
              "'controller.chi_f' is a key of this section only with another "
              "'controller.type'"});
  expect_all(parse_error("plant: {supply_pressure: 4.0e5}\n"),
             {"'plant.supply_pressure' is a key of this section only with another 'plant.type'"});
}
