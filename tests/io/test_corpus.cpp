// A corpus of malformed inputs (tests/corpus/): every file must be rejected with a
// pamctl::InputError whose message names the file (and line) plus the key and what is allowed.
// Binary, huge and non-regular inputs (FIFOs, folders, devices) are generated into a temporary folder at test time. The
// CLI tests check exit code 2, the message on stderr and that no output folder is left behind.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/reference/reference.hpp"
#include "support/input_files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

const fs::path kCorpus = fs::path(PAMCTL_SOURCE_DIR) / "tests" / "corpus";

struct Case {
  Case(std::string f, std::vector<std::string> n, std::string nm = "", std::string b = "")
      : file(std::move(f)), needles(std::move(n)), names(std::move(nm)), bug(std::move(b)) {}
  std::string file;                  ///< under tests/corpus/scenarios or tests/corpus/csv
  std::vector<std::string> needles;  ///< substrings the message must contain
  std::string names;                 ///< file the message must name ("" = the input itself)
  std::string bug;                   ///< non-empty: a known library bug, the case is skipped with this note
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.file; }

// Outcome of loading an input: the InputError's message, or a description of what went wrong.
struct Outcome {
  bool input_error = false;
  std::string message;
};

Outcome load_scenario_and_reference(const fs::path& p) {
  try {
    const Scenario s = load_scenario(p);
    (void)make_reference(s);  // a csv reference is only read here
    check_log_budget(s);      // what a run checks before it starts
    return {false, "<accepted without error>"};
  } catch (const InputError& e) {
    return {true, e.what()};
  } catch (const std::exception& e) {
    return {false, std::string("<not an InputError: ") + e.what() + ">"};
  }
}

Outcome load_csv(const fs::path& p) {
  try {
    const CsvReference ref(p, 2);
    return {false, "<accepted without error>"};
  } catch (const InputError& e) {
    return {true, e.what()};
  } catch (const std::exception& e) {
    return {false, std::string("<not an InputError: ") + e.what() + ">"};
  }
}

void expect_rejected(const Outcome& o, const std::string& path, const std::vector<std::string>& needles) {
  ASSERT_TRUE(o.input_error) << o.message;
  EXPECT_EQ(o.message.rfind(path, 0), 0u) << "message does not start with the file path " << path << ":\n" << o.message;
  for (const auto& n : needles)
    EXPECT_NE(o.message.find(n), std::string::npos) << "missing '" << n << "' in:\n" << o.message;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string n = fs::path(info.param.file).stem().string();
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

// ---- scenario corpus ---------------------------------------------------------------------------------

// The registered controller types in alphabetical order ("allowed here" lists are sorted).
std::string sorted_type_list() {
  std::vector<std::string> t = controller_types();
  std::sort(t.begin(), t.end());
  std::string out;
  for (const auto& s : t) out += (out.empty() ? "" : ", ") + s;
  return out;
}

const std::vector<Case>& scenario_cases() {
  static const std::vector<Case> cases{
      // truncated files and YAML syntax errors
      {"truncated-mid-list.yaml", {":4: YAML syntax error", "end of sequence flow not found"}, ""},
      {"truncated-mid-mapping.yaml", {":2: YAML syntax error", "end of map flow not found"}, ""},
      {"syntax-bad-indent.yaml", {":3: YAML syntax error", "illegal map value"}, ""},
      {"syntax-unclosed-quote.yaml",
       {"YAML syntax error"},
       "",
       "a double-quoted scalar left open at end of file ('name: \"unterminated\\ndescription: x\\n') is accepted: "
       "name becomes 'unterminated description: x' and `pamctl run` simulates with exit code 0 (yaml-cpp 0.7 "
       "does not report the missing closing quote)"},
      {"syntax-tab-indent.yaml", {":2: YAML syntax error"}, ""},
      // NaN / Inf
      {"nan-duration.yaml",
       {":2: key 'simulation.duration': expected a number in (0, 1e+07], NaN and Inf are not allowed (got '.nan')"},
       ""},
      {"inf-period.yaml",
       {":2: key 'simulation.period': expected a number in (0, 1], NaN and Inf are not allowed (got '.inf')"},
       ""},
      {"nan-in-list.yaml", {":3: key 'controller.K': entry 1: expected a number >= 0 (got '.nan')"}, ""},
      {"overflow-to-inf.yaml",
       {":2: key 'plant.P1': expected a number > 0, NaN and Inf are not allowed (got '1e400')"},
       ""},
      // negative / zero / huge periods and durations
      {"negative-period.yaml", {":2: key 'simulation.period': expected a number in (0, 1] (got -0.001)"}, ""},
      {"zero-period.yaml", {":2: key 'simulation.period': expected a number in (0, 1] (got 0)"}, ""},
      {"zero-duration.yaml", {":2: key 'simulation.duration': expected a number in (0, 1e+07] (got 0)"}, ""},
      {"negative-duration.yaml", {":2: key 'simulation.duration': expected a number in (0, 1e+07] (got -20)"}, ""},
      {"too-many-samples.yaml", {":2: key 'simulation.duration': duration / period exceeds 1e9 samples"}, ""},
      {"duration-out-of-range.yaml",
       {":2: key 'simulation.duration': expected a number in (0, 1e+07] (got 1e+12)"},
       ""},
      // joint counts
      {"three-gains-two-joints.yaml",
       {":3: key 'controller.K': expected a list of 2 numbers (one per joint) (got 3 entries)"},
       ""},
      {"three-initial-q.yaml",
       {":2: key 'plant.initial_q': expected a list of 2 numbers (one per joint) (got 3 entries)"},
       ""},
      {"three-level-rows.yaml",
       {":4: key 'reference.levels': expected a list of 2 lists of numbers (one per joint) (got 3 entries)"},
       ""},
      {"empty-level-row.yaml", {":3: key 'reference.levels': row 2: expected a non-empty list of numbers"}, ""},
      // wrong types
      {"string-for-number.yaml", {":2: key 'simulation.duration': expected a number in (0, 1e+07] (got 'twenty')"}, ""},
      {"mapping-for-list.yaml",
       {":2: key 'controller.lambda': expected a list of 2 numbers, each a number > 0 (got a mapping)"},
       ""},
      {"list-for-mapping.yaml", {":1: key 'plant': expected a mapping of keys (got a list)"}, ""},
      {"scalar-document.yaml", {":1: key '<top level>': expected a mapping of keys (got 'just some text')"}, ""},
      {"list-for-text.yaml", {":1: key 'name': expected a text value (got a list)"}, ""},
      {"bad-boolean.yaml", {":2: key 'plant.gravity': expected true or false (got 'maybe')"}, ""},
      {"fdi-bad-gain.yaml", {":3: key 'fdi.chamber_gain': expected a number in (0, 1] (got 1.5)"}, ""},
      {"fdi-window-max-below-window.yaml",
       {":4: key 'fdi.isolation_window_max': expected a number in [0.02, 1] (got 0.01)"},
       ""},
      {"fdi-bad-margin.yaml", {":3: key 'fdi.isolation_margin': expected a number in [0, 1e+06] (got -1)"}, ""},
      {"fdi-unknown-key.yaml", {":3: unknown key 'fdi.encoder_treshold'", "did you mean 'fdi.encoder_threshold'?"}, ""},
      {"fdi-bad-safe-action.yaml",
       {":3: key 'fdi.safe_action.valve': expected one of hold, vent, equalise (got 'dump')"},
       ""},
      {"fdi-safe-action-unknown-component.yaml",
       {":3: unknown key 'fdi.safe_action.valves'", "did you mean 'fdi.safe_action.valve'?"},
       ""},
      {"supervisor-safe-action-torque-arm.yaml",
       {":3: key 'supervisor.safe_action': 'vent' needs plant type pam-rig"},
       ""},
      {"safety-valve-bad-conductance.yaml",
       {":3: key 'plant.safety_valve.sonic_conductance': expected a number in (0, 1e-05] (got -1e-08)"},
       ""},
      {"fractional-integer.yaml",
       {":2: key 'simulation.substeps': expected an integer in [1, 100000] (got '2.5')"},
       ""},
      {"max-substeps-negative.yaml",
       {":3: key 'simulation.max_substeps': expected an integer in [0, 100000] (got -3)"},
       ""},
      // unknown keys at several depths
      {"unknown-key-top.yaml",
       {":2: unknown key 'simulaton' (allowed here: actuator, controller, ",
        "description, faults, fdi, hardware, metrics, name, plant, reference, sensors, "
        "simulation, supervisor)"},
       ""},
      {"unknown-key-depth2.yaml",
       {":3: unknown key 'plant.mass' (allowed here: P1, P2, g, gravity, initial_dq, initial_q, length, "
        "start_on_reference, type)"},
       ""},
      {"unknown-key-depth3.yaml",
       {":5: unknown key 'controller.estimate.P3' (allowed here: P1, P2, g, gravity, length)"},
       ""},
      {"unknown-key-in-mf-list.yaml",
       {":4: unknown key 'controller.mf_grid[0].colour' (allowed here: name, params, shape)"},
       ""},
      // controller types and enum values
      {"unknown-controller-type.yaml",
       {":2: key 'controller.type': expected one of " + controller_type_list() + " (got 'lqr')"},
       ""},
      {"unknown-controllers-entry.yaml",
       {":2: unknown key 'controllers.lqr' (allowed here: " + sorted_type_list() + ")"},
       ""},
      {"controllers-type-mismatch.yaml", {":2: key 'controllers.smc.type': must be smc inside controllers.smc"}, ""},
      {"bad-switching.yaml", {":3: key 'controller.switching': expected one of sign, saturation (got 'bang')"}, ""},
      {"bad-integrator.yaml", {":2: key 'simulation.integrator': expected one of rk4, dopri5 (got 'euler')"}, ""},
      {"bad-reference-type.yaml",
       {":2: key 'reference.type': expected one of steps, sinusoid, ellipse, csv (got 'square-wave')"},
       ""},
      {"bad-parameter-set.yaml",
       {":3: key 'controller.parameter_set': expected one of tuned, paper-corrected, paper-literal, rig (got "
        "'paper-best')"},
       ""},
      // out-of-range values and cross-key constraints
      {"ws-out-of-range.yaml", {":3: key 'controller.W_s': expected a number in [0, 1] (got 2)"}, ""},
      {"mfs-even.yaml",
       {":3: key 'controller.mfs': expected an odd number of membership functions (3, 5, 7, ...)"},
       ""},
      {"mfs-too-large.yaml", {":3: key 'controller.mfs': expected an integer in [3, 15] (got 17)"}, ""},
      {"eta-max-below-min.yaml", {":4: key 'controller.eta_max': must be >= eta_min"}, ""},
      {"sigma-max-below-min.yaml", {":3: key 'controller.projection.sigma_max': must be greater than sigma_min"}, ""},
      {"triangular-two-params.yaml", {":4: key 'controller.mf_single[0].params': expected a list of 3 numbers"}, ""},
      {"metrics-to-before-from.yaml", {":3: key 'metrics.to': must be greater than 'from' (5.0"}, ""},
      {"metrics-to-equals-from.yaml", {":3: key 'metrics.to': must be greater than 'from' (4.0"}, ""},
      // limits before work: the log's memory, the adaptive integrator, a duration too short for the metrics
      {"log-too-large.yaml",
       {": keys 'simulation.duration', 'simulation.period', 'simulation.log_every': the log of this run would take "
        "17.1 GiB (100000001 rows x 23 signals x 8 bytes",
        "more than the limit of 2 GiB (simulation.max_log_mib: 2048); raise simulation.log_every to 9 or more"},
       ""},
      {"log-over-own-limit.yaml", {"3.51 MiB", "limit of 1 MiB (simulation.max_log_mib: 1)"}, ""},
      {"abs-tol-too-small.yaml", {":3: key 'simulation.abs_tol': expected a number >= 1e-14 (got 1e-300)"}, ""},
      {"rel-tol-too-small.yaml", {":3: key 'simulation.rel_tol': expected a number in [1e-12, 1] (got 1e-300)"}, ""},
      {"duration-before-metrics-from.yaml",
       {":3: key 'simulation.duration': the run (simulation.duration = 1 s) ends before the metrics window starts "
        "(metrics.from = 2 s); make simulation.duration longer than 2 s or metrics.from smaller than 1 s"},
       ""},
      {"metrics-from-after-default-duration.yaml",
       {":2: key 'metrics.from': the run (simulation.duration = 20 s, the default) ends before the metrics window "
        "starts (metrics.from = 30 s)"},
       ""},
      // unknown keys explained: look-alike characters, near misses, keys in the wrong section
      {"cyrillic-key.yaml",
       {":2: unknown key 'simul\u0430tion' (allowed here: ",
        "; the key contains non-ASCII character U+0430 (CYRILLIC SMALL LETTER A, looks like 'a') at position 5 "
        "(counting from 0); did you mean 'simulation'?"},
       ""},
      {"greek-key-nested.yaml",
       {":2: unknown key 'simulation.durati\u03bfn'",
        "U+03BF (GREEK SMALL LETTER OMICRON, looks like 'o') at position 6", "did you mean 'simulation.duration'?"},
       ""},
      {"cyrillic-choice-value.yaml",
       {":2: key 'controller.type': expected one of smc, ",
        "the value contains non-ASCII character U+0455 (CYRILLIC SMALL LETTER DZE, looks like 's')",
        "did you mean 'smc'?"},
       ""},
      {"misplaced-duration.yaml",
       {":2: unknown key 'duration' (allowed here: ",
        "did you mean 'simulation.duration' or 'plant.disturbances[].duration'?"},
       ""},
      {"misplaced-noise-std.yaml", {":2: unknown key 'simulation.noise_std'", "did you mean 'sensors.noise_std'?"}, ""},
      {"near-miss-key.yaml", {":2: unknown key 'simulation.duraton'", "did you mean 'simulation.duration'?"}, ""},
      {"name-dotdot.yaml", {":2: key 'name': '..' is not a folder name", "allowed: a plain folder name"}, ""},
      {"name-absolute.yaml", {":2: key 'name': '/tmp/pamctl-victim' contains '/'"}, ""},
      {"name-with-slash.yaml", {":2: key 'name': 'results/../../etc' contains '/'"}, ""},
      {"name-hidden.yaml", {":2: key 'name': '.cache' starts with '.'"}, ""},
      {"key-of-another-type.yaml",
       {":3: unknown key 'controller.chi_f'",
        "'controller.chi_f' is a key of this section only with another 'controller.type'"},
       ""},
      // csv references
      {"csv-without-file.yaml", {":2: key 'reference.file': required for type csv"}, ""},
      {"csv-missing-file.yaml", {"no-such-reference.csv: cannot open reference CSV file"}, "no-such-reference.csv"},
      {"csv-non-monotonic.yaml",
       {"non-monotonic.csv:4: time 0.1 is not greater than the previous row's; time must increase strictly"},
       "../csv/non-monotonic.csv"},
      {"csv-wrong-columns.yaml", {"row-wrong-cells.csv:3: has 2 cells, header has 3"}, "../csv/row-wrong-cells.csv"},
  };
  return cases;
}

class CorpusScenario : public ::testing::TestWithParam<Case> {};

TEST_P(CorpusScenario, IsRejectedWithItsSpecificError) {
  const Case& c = GetParam();
  const fs::path p = kCorpus / "scenarios" / c.file;
  ASSERT_TRUE(fs::exists(p)) << p;
  if (!c.bug.empty()) GTEST_SKIP() << "BUG: " << c.bug;
  // The message names the file it is about: the scenario, or the CSV it points to.
  const fs::path named = c.names.empty() ? p : p.parent_path() / c.names;
  expect_rejected(load_scenario_and_reference(p), named.string(), c.needles);
}

INSTANTIATE_TEST_SUITE_P(Corpus, CorpusScenario, ::testing::ValuesIn(scenario_cases()), case_name);

// ---- CSV corpus --------------------------------------------------------------------------------------

const std::vector<Case>& csv_cases() {
  static const std::vector<Case> cases{
      {"empty.csv", {": reference needs at least two data rows"}, ""},
      {"header-only.csv", {": reference needs at least two data rows"}, ""},
      {"one-row.csv", {": reference needs at least two data rows"}, ""},
      {"comments-only.csv", {": reference needs at least two data rows"}, ""},
      {"missing-header.csv", {":1: missing header line (e.g. 't,q1,q2')"}, ""},
      {"header-wrong-columns.csv",
       {":1: header has 4 columns; expected 3 (t, q), 5 (t, q, dq) or 7 (t, q, dq, ddq)"},
       ""},
      {"yaml-not-csv.csv", {":1: header has 1 columns; expected 3 (t, q)"}, ""},
      {"row-wrong-cells.csv", {":3: has 2 cells, header has 3"}, ""},
      {"truncated-last-row.csv", {":4: has 2 cells, header has 3"}, ""},
      {"nan-value.csv", {":3: column 2: value must be finite (got 'nan')"}, ""},
      {"inf-value.csv", {":3: column 3: value must be finite (got 'inf')"}, ""},
      {"overflow-value.csv", {":3: column 2: value must be finite (got '1e400')"}, ""},
      {"nan-time.csv", {":3: column 1: value must be finite (got 'nan')"}, ""},
      {"non-monotonic.csv", {":4: time 0.1 is not greater than the previous row's; time must increase strictly"}, ""},
      {"duplicate-time.csv", {":4: time 0.1 is not greater than the previous row's"}, ""},
      {"negative-start-time.csv", {":2: time must be >= 0"}, ""},
      {"not-a-number.csv", {":3: column 2: 'abc' is not a number"}, ""},
      {"empty-cell.csv", {":3: column 2: '' is not a number"}, ""},
      {"number-with-junk.csv", {":3: column 2: '0.1rad' is not a number"}, ""},
  };
  return cases;
}

class CorpusCsv : public ::testing::TestWithParam<Case> {};

TEST_P(CorpusCsv, IsRejectedWithItsSpecificError) {
  const Case& c = GetParam();
  const fs::path p = kCorpus / "csv" / c.file;
  ASSERT_TRUE(fs::exists(p)) << p;
  expect_rejected(load_csv(p), p.string(), c.needles);
}

INSTANTIATE_TEST_SUITE_P(Corpus, CorpusCsv, ::testing::ValuesIn(csv_cases()), case_name);

// Every corpus file has an expectation and every expectation has its file.
TEST(CorpusFiles, EveryFileHasAnExpectedError) {
  for (const auto& [dir, cases] :
       std::map<std::string, const std::vector<Case>*>{{"scenarios", &scenario_cases()}, {"csv", &csv_cases()}}) {
    std::set<std::string> listed, present;
    for (const auto& c : *cases) listed.insert(c.file);
    for (const auto& e : fs::directory_iterator(kCorpus / dir)) present.insert(e.path().filename().string());
    EXPECT_EQ(listed, present) << "tests/corpus/" << dir;
  }
  EXPECT_GE(scenario_cases().size() + csv_cases().size(), 30u);
}

// ---- inputs generated at test time (binary, huge) ---------------------------------------------------

class CorpusGenerated : public pamctl::test::InputFilesTest {
 protected:
  static std::string random_bytes(std::size_t n, unsigned seed, bool allow_nul) {
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (auto& c : s) {
      c = static_cast<char>(rng() & 0xff);
      if (!allow_nul && c == '\0') c = '\x01';
    }
    return s;
  }
};

TEST_F(CorpusGenerated, BinaryScenarioWithNulBytes) {
  const auto p = write("elf.yaml", std::string("\x7f"
                                               "ELF\x02\x01\x01\0\0\0",
                                               10) +
                                       random_bytes(4096, 1, true));
  expect_rejected(load_scenario_and_reference(p), p.string(), {": not a text file (contains NUL bytes)"});
}

TEST_F(CorpusGenerated, BinaryScenarioWithoutNulBytes) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    const auto p = write("garbage.yaml", random_bytes(2048, seed, false));
    expect_rejected(load_scenario_and_reference(p), p.string(), {});
  }
}

TEST_F(CorpusGenerated, TwentyMegabyteScenario) {
  const auto p = write("huge.yaml", "name: huge\ndescription: " + std::string(20u << 20, 'x') + "\n");
  expect_rejected(load_scenario_and_reference(p), p.string(), {": scenario file larger than 16 MiB"});
}

TEST_F(CorpusGenerated, DeeplyNestedScenario) {
  const auto p = write("deep.yaml", "plant: " + std::string(100000, '[') + "\n");
  expect_rejected(load_scenario_and_reference(p), p.string(), {"YAML syntax error"});
}

TEST_F(CorpusGenerated, NonexistentScenario) {
  const auto p = dir_ / "absent.yaml";
  expect_rejected(load_scenario_and_reference(p), p.string(), {": cannot open scenario file"});
}

TEST_F(CorpusGenerated, BinaryCsv) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    const auto p = write("garbage.csv", random_bytes(4096, seed, seed % 2 == 0));
    expect_rejected(load_csv(p), p.string(), {});
  }
}

TEST_F(CorpusGenerated, TwentyMegabyteCsvWithABadLastRow) {
  std::string text = "t,q1,q2\n";
  std::size_t rows = 0;
  while (text.size() < (20u << 20)) {
    text += std::to_string(rows) + ".5,0.25,-0.25\n";
    ++rows;
  }
  text += std::to_string(rows) + ".5,0.25\n";  // line rows + 2
  const auto p = write("huge.csv", text);
  expect_rejected(load_csv(p), p.string(), {":" + std::to_string(rows + 2) + ": has 2 cells, header has 3"});
}

// Not regular files: refused from their status, without opening (a FIFO would block).
TEST_F(CorpusGenerated, ScenarioThatIsAFifoADirectoryOrADevice) {
  const auto fifo = this->fifo("pipe.yaml");
  expect_rejected(load_scenario_and_reference(fifo), fifo.string(),
                  {": scenario file must be a regular file, but this is a FIFO (named pipe)"});
  const auto folder = dir_ / "folder.yaml";
  fs::create_directory(folder);
  expect_rejected(load_scenario_and_reference(folder), folder.string(),
                  {": scenario file must be a regular file, but this is a directory"});
  if (fs::exists("/dev/zero"))
    expect_rejected(load_scenario_and_reference("/dev/zero"), "/dev/zero", {": scenario file must be a regular file"});
}

TEST_F(CorpusGenerated, CsvReferenceThatIsAFifoADirectoryOrADevice) {
  const auto fifo = this->fifo("pipe.csv");
  expect_rejected(load_csv(fifo), fifo.string(),
                  {": reference CSV file must be a regular file, but this is a FIFO (named pipe)"});
  fs::create_directory(dir_ / "folder.csv");
  expect_rejected(load_csv(dir_ / "folder.csv"), (dir_ / "folder.csv").string(),
                  {": reference CSV file must be a regular file, but this is a directory"});
  const auto yaml = write("zero.yaml", "reference: {type: csv, file: /dev/zero}\n");
  if (fs::exists("/dev/zero"))
    expect_rejected(load_scenario_and_reference(yaml), "/dev/zero",
                    {": reference CSV file must be a regular file, but this is a character device"});
}

TEST_F(CorpusGenerated, CsvWithALineLongerThan64KiB) {
  const auto p = write("long-line.csv", "t,q1,q2\n0,0,0\n1," + std::string(1u << 20, '1') + ",0\n");
  expect_rejected(load_csv(p), p.string(), {":3: line longer than 65536 characters"});
}

TEST_F(CorpusGenerated, CsvLargerThan256MiB) {
  const auto p = write("big.csv", "t,q1,q2\n");
  fs::resize_file(p, (std::uintmax_t{256} << 20) + 1);  // sparse
  expect_rejected(load_csv(p), p.string(), {": reference CSV file larger than 256 MiB (268435457 bytes)"});
}

TEST_F(CorpusGenerated, NonexistentCsv) {
  const auto p = dir_ / "absent.csv";
  expect_rejected(load_csv(p), p.string(), {": cannot open reference CSV file"});
}

// ---- malformed inputs the fuzzer and this corpus found (fixed: non-scalar and duplicate keys, a second
// document, empty files, NUL bytes in CSV cells) --------------------------------------------------

TEST_F(CorpusGenerated, NonScalarKey) {
  for (const std::string text : {"? [1, 2]\n: 3\n", "plant:\n  {P1: 1}: 2\n"}) {
    SCOPED_TRACE(text);
    const auto p = write("complex-key.yaml", text);
    expect_rejected(load_scenario_and_reference(p), p.string(), {"key", "expected a text key"});
  }
}

TEST_F(CorpusGenerated, DuplicateKey) {
  const auto p = write("duplicate.yaml", "simulation:\n  period: 0.001\n  period: -1\n");
  expect_rejected(load_scenario_and_reference(p), p.string(), {":3:", "simulation.period", "duplicate"});
}

TEST_F(CorpusGenerated, SecondYamlDocument) {
  const auto p = write("two-docs.yaml", "name: a\n---\nsimulation: {period: -1}\n");
  expect_rejected(load_scenario_and_reference(p), p.string(), {":2:", "document"});
}

TEST_F(CorpusGenerated, EmptyScenarioFile) {
  const auto p = write("empty.yaml", "");
  expect_rejected(load_scenario_and_reference(p), p.string(), {"empty"});
}

TEST_F(CorpusGenerated, CsvCellWithEmbeddedNul) {
  static const char text[] = "t,q1,q2\n0,0,0\n0.1\0junk,0.1,0.2\n0.2,0.2,0.4\n";
  const auto p = write("nul.csv", std::string(text, sizeof text - 1));
  expect_rejected(load_csv(p), p.string(), {":3: column 1:"});
}

// ---- command line ------------------------------------------------------------------------------------

using pamctl::testing::Proc;

// out: stderr only.
Proc cli(const std::string& args) {
  return pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1 1>/dev/null");
}

fs::path fresh_out(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("pamctl_corpus_cli_" + name);
  fs::remove_all(d);
  return d;
}

std::string scenario(const std::string& f) { return (kCorpus / "scenarios" / f).string(); }

// No output folder and no staging folder beside it.
void expect_no_output(const fs::path& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find("." + out.filename().string() + ".tmp"), std::string::npos) << e.path();
}

TEST(CorpusCli, RunRejectsBadScenariosWithExitCode2AndNoOutput) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"unknown-key-depth3.yaml", {scenario("unknown-key-depth3.yaml") + ":5:", "controller.estimate.P3"}},
      {"nan-duration.yaml", {scenario("nan-duration.yaml") + ":2:", "simulation.duration", "NaN"}},
      {"truncated-mid-list.yaml", {scenario("truncated-mid-list.yaml") + ":4:", "YAML syntax error"}},
      {"bad-switching.yaml", {scenario("bad-switching.yaml") + ":3:", "controller.switching", "sign, saturation"}},
      {"ws-out-of-range.yaml", {scenario("ws-out-of-range.yaml") + ":3:", "controller.W_s", "[0, 1]"}},
      {"csv-non-monotonic.yaml", {"non-monotonic.csv:4:", "time must increase strictly"}},
      {"csv-missing-file.yaml", {"no-such-reference.csv", "cannot open reference CSV file"}},
      {"cyrillic-key.yaml", {scenario("cyrillic-key.yaml") + ":2:", "U+0430", "did you mean 'simulation'?"}},
      {"misplaced-duration.yaml", {"did you mean 'simulation.duration'"}},
      {"duration-before-metrics-from.yaml", {":3: key 'simulation.duration'", "metrics.from = 2 s"}},
      {"abs-tol-too-small.yaml", {":3: key 'simulation.abs_tol'"}},
      {"name-dotdot.yaml", {":2: key 'name'", "not a folder name"}},
      // refused before the run starts, naming the file (run_scenario checks the log budget first)
      {"log-too-large.yaml",
       {scenario("log-too-large.yaml") + ": keys 'simulation.duration'", "'simulation.log_every'", "17.1 GiB",
        "raise simulation.log_every to 9 or more"}},
  };
  for (const auto& [file, needles] : cases) {
    SCOPED_TRACE(file);
    const auto out = fresh_out("run");
    const Proc p = cli("run " + scenario(file) + " -o " + out.string());
    EXPECT_EQ(p.rc, 2) << p.out;
    for (const auto& n : needles) EXPECT_NE(p.out.find(n), std::string::npos) << n << " not in:\n" << p.out;
    expect_no_output(out);
  }
}

TEST(CorpusCli, RunRejectsBinaryScenario) {
  const auto dir = fresh_out("bin");
  fs::create_directories(dir);
  const auto yaml = dir / "elf.yaml";
  std::ofstream(yaml, std::ios::binary) << std::string(
      "\x7f"
      "ELF\0\0\x01",
      7);
  const auto out = dir / "out";
  const Proc p = cli("run " + yaml.string() + " -o " + out.string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find(yaml.string() + ": not a text file"), std::string::npos) << p.out;
  expect_no_output(out);
  fs::remove_all(dir);
}

TEST(CorpusCli, RunRejectsNonRegularScenarioAndReferenceFilesAtOnce) {
  const auto dir = fresh_out("nonregular");
  fs::create_directories(dir);
  const auto fifo = dir / "pipe.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "pipe.csv").c_str(), 0600), 0);
  fs::create_directory(dir / "folder.yaml");
  std::ofstream(dir / "ref.yaml") << "reference: {type: csv, file: pipe.csv}\n";
  const auto out = dir / "out";
  for (const auto& [arg, needle] : std::vector<std::pair<std::string, std::string>>{
           {fifo.string(), fifo.string() + ": scenario file must be a regular file, but this is a FIFO (named pipe)"},
           {(dir / "folder.yaml").string(),
            "folder.yaml: scenario file must be a regular file, but this is a directory"},
           {"/dev/zero", "/dev/zero: scenario file must be a regular file, but this is a character device"},
           {(dir / "ref.yaml").string(), "pipe.csv: reference CSV file must be a regular file, but this is a FIFO"}}) {
    SCOPED_TRACE(arg);
    if (arg == "/dev/zero" && !fs::exists(arg)) continue;
    const Proc p = cli("run " + arg + " -o " + out.string());
    EXPECT_EQ(p.rc, 2) << p.out;
    EXPECT_NE(p.out.find(needle), std::string::npos) << p.out;
    expect_no_output(out);
  }
  fs::remove_all(dir);
}

TEST(CorpusCli, CompareRejectsBadScenariosWithExitCode2AndNoOutput) {
  for (const auto& [file, needle] :
       std::vector<std::pair<std::string, std::string>>{{"three-gains-two-joints.yaml", "controller.K"},
                                                        {"unknown-key-top.yaml", "simulaton"},
                                                        {"csv-wrong-columns.yaml", "row-wrong-cells.csv:3:"},
                                                        {"log-too-large.yaml", "raise simulation.log_every to 9"}}) {
    SCOPED_TRACE(file);
    const auto out = fresh_out("compare");
    const Proc p = cli("compare " + scenario(file) + " --controllers smc --no-plots -o " + out.string());
    EXPECT_EQ(p.rc, 2) << p.out;
    EXPECT_NE(p.out.find(needle), std::string::npos) << p.out;
    expect_no_output(out);
  }
}

TEST(CorpusCli, BadControllerListNamesTheOptionAndWritesNothing) {
  const auto out = fresh_out("controllers");
  Proc p = cli("compare --controllers smc,nope -o " + out.string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("--controllers: unknown controller 'nope'"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("smc, eafsmc"), std::string::npos) << p.out;
  expect_no_output(out);
  p = cli("compare --controllers smc,smc -o " + out.string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("--controllers: 'smc' listed twice"), std::string::npos) << p.out;
  p = cli("compare --controllers , -o " + out.string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("--controllers: empty list"), std::string::npos) << p.out;
  expect_no_output(out);
}

TEST(CorpusCli, BadKTrialValuesNameTheOption) {
  for (const char* args : {"--k-trial 1 2 3", "--k-trial -5 3", "--k-trial 0 3", "--k-trial abc 3"}) {
    SCOPED_TRACE(args);
    const Proc p = cli(std::string("select-k ") + args);
    EXPECT_NE(p.rc, 0) << p.out;
    EXPECT_NE(p.out.find("--k-trial"), std::string::npos) << p.out;
  }
}

TEST(CorpusCli, SelectKRejectsBadScenarioWithExitCode2) {
  const Proc p = cli("select-k " + scenario("negative-period.yaml"));
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find(scenario("negative-period.yaml") + ":2: key 'simulation.period'"), std::string::npos) << p.out;
}

}  // namespace
