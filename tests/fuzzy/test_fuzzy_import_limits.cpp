// The warm-start reader (fuzzy::read_consequents, behind `controller.warm_start`) within limits
// (issue 31): a regular file of at most 16 MiB, lines of at most 4096 characters, never more
// inputs, terms or rules than the system has (refused from an outline of the text, before
// fuzzylite allocates them), consequents finite and within ±1e12, and messages naming the file and
// line with the file's text quoted printable (no raw ESC) and short. And the FSMC family's
// shoulders, written with finite vertices beyond the input's range, read back as shoulders.
#include <fl/Headers.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/fuzzy/import.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/files.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

// One folder per process: CTest runs each test of the suite in its own process, two at a time,
// and one's TearDown must not remove the other's files.
const fs::path kDir = fs::temp_directory_path() / ("pamctl-test-fuzzy-import-limits-" + std::to_string(::getpid()));

// The paper EAFSMC's F_1 (49 rules over s1, s2), its files as an export writes them.
class FuzzyImportLimits : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::remove_all(kDir);
    fs::create_directories(kDir / "ok");
    systems_ = controller_.fuzzy_systems();
    (void)fuzzy::write_fuzzy_systems(systems_, kDir / "ok");
  }
  void TearDown() override { fs::remove_all(kDir); }
  const fuzzy::FuzzySystem& f1() const { return systems_.front(); }
  std::string fll() const { return pamctl::test::slurp(kDir / "ok/F_1.fll"); }
  std::string fis() const { return pamctl::test::slurp(kDir / "ok/F_1.fis"); }
  // The message read_consequents refuses `text` with, as F_1<ext>.
  std::string error_of(const std::string& text, const std::string& ext = ".fll") const {
    const fs::path f = kDir / ("F_1" + ext);
    std::ofstream(f, std::ios::binary) << text;
    try {
      (void)fuzzy::read_consequents(f, f1());
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  Eafsmc controller_{EafsmcConfig{}};
  std::vector<fuzzy::FuzzySystem> systems_;
};

TEST_F(FuzzyImportLimits, TheExportReadsBack) {
  for (const char* ext : {".fll", ".fis"}) {
    const auto theta = fuzzy::read_consequents(kDir / "ok" / (std::string("F_1") + ext), f1());
    EXPECT_EQ(theta, f1().consequents) << ext;
  }
}

TEST_F(FuzzyImportLimits, OnlyRegularFilesWithinTheSizeCap) {
  // A FIFO is refused from its status, without opening it (which would block).
  const fs::path fifo = kDir / "F_1.fll";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string e;
  try {
    (void)fuzzy::read_consequents(fifo, f1());
  } catch (const InputError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("F_1.fll: the F_1 system's file must be a regular file, but this is a FIFO"), std::string::npos)
      << e;
  fs::remove(fifo);
  // 300 MB (a sparse file): refused from its size before it is read.
  { std::ofstream(fifo, std::ios::binary) << fll(); }
  fs::resize_file(fifo, 300'000'000);
  try {
    (void)fuzzy::read_consequents(fifo, f1());
    ADD_FAILURE() << "a 300 MB file was accepted";
  } catch (const InputError& x) {
    EXPECT_NE(std::string(x.what()).find("larger than 16 MiB (300000000 bytes)"), std::string::npos) << x.what();
  }
  // A line beyond 4096 characters, with its number.
  const std::string t = fll();
  const std::size_t second = t.find('\n') + 1;
  e = error_of(t.substr(0, second) + "  # " + std::string(5000, 'x') + "\n" + t.substr(second));
  EXPECT_NE(e.find("F_1.fll:2: line longer than 4096 characters"), std::string::npos) << e;
  EXPECT_LT(e.size(), 300u) << e;
}

// The case: 10^7 unused terms. Below the size cap, 300 000 of them (about 9 MB) are
// refused at the eighth term of s1 (the system has 7), before fuzzylite builds any.
TEST_F(FuzzyImportLimits, MoreTermsRulesOrInputsThanTheSystemAreRefusedFromTheOutline) {
  const std::string t = fll();
  const std::size_t range = t.find("  range:");  // s1's
  ASSERT_NE(range, std::string::npos);
  const std::size_t after = t.find('\n', range) + 1;
  std::string many;
  for (int i = 0; i < 300000; ++i) many += "  term: U" + std::to_string(i) + " Constant 0\n";
  const std::size_t line = static_cast<std::size_t>(std::count(t.begin(), t.begin() + after, '\n')) + 1;
  std::string e = error_of(t.substr(0, after) + many + t.substr(after));
  EXPECT_NE(e.find("F_1.fll:" + std::to_string(line + 7) + ": input 1 has more than 7 terms, the F_1 system 7"),
            std::string::npos)
      << e;
  // Rules: a 50th.
  const std::string rule = "  rule: if s1 is NB and s2 is NB then y is C0\n";
  e = error_of(t + rule);
  EXPECT_NE(e.find(": more than 49 rules, the F_1 system 49"), std::string::npos) << e;
  // Inputs: a third, and a second output.
  e = error_of("InputVariable: a\nInputVariable: b\nInputVariable: c\n");
  EXPECT_NE(e.find("F_1.fll:3: more than 2 inputs"), std::string::npos) << e;
  e = error_of(t + "OutputVariable: z\n");
  EXPECT_NE(e.find(": a second output"), std::string::npos) << e;
  // The same in FIS: an eighth MF of input 1.
  std::string f = fis();
  const std::size_t mf7 = f.find("MF7=");
  ASSERT_NE(mf7, std::string::npos);
  const std::size_t eol = f.find('\n', mf7) + 1;
  const std::size_t fis_line = static_cast<std::size_t>(std::count(f.begin(), f.begin() + eol, '\n')) + 1;
  e = error_of(f.substr(0, eol) + "MF8='X':'constant',[0]\n" + f.substr(eol), ".fis");
  EXPECT_NE(e.find("F_1.fis:" + std::to_string(fis_line) + ": input 1 has more than 7 terms"), std::string::npos) << e;
}

// A consequent of 1e308 was accepted and the run aborted at sample 1 without naming the file.
TEST_F(FuzzyImportLimits, ConsequentsAreFiniteAndBoundedNamingFileLineAndRule) {
  std::string t = fll();
  const std::size_t c5 = t.find("  term: C5 Constant ");
  ASSERT_NE(c5, std::string::npos);
  const std::size_t line = static_cast<std::size_t>(std::count(t.begin(), t.begin() + c5, '\n')) + 1;
  const std::size_t value = c5 + std::string("  term: C5 Constant ").size();
  for (const char* bad : {"1e308", "-2e12", "nan", "inf"}) {
    SCOPED_TRACE(bad);
    std::string u = t;
    u.replace(value, u.find('\n', value) - value, bad);
    const std::string e = error_of(u);
    EXPECT_NE(e.find("F_1.fll:" + std::to_string(line) + ": rule 6: consequent C5 = "), std::string::npos) << e;
    EXPECT_TRUE(e.find("beyond the largest magnitude accepted (1e12)") != std::string::npos ||
                e.find("is not finite") != std::string::npos)
        << e;
  }
  std::string u = t;
  u.replace(value, u.find('\n', value) - value, "1e12");  // at the bound: accepted
  EXPECT_EQ(error_of(u), "(accepted)");
}

// A garbage file echoed raw bytes (ESC) to the terminal; a truncated one cited fuzzylite's source.
TEST_F(FuzzyImportLimits, MessagesQuoteTheFilePrintableAndNameItsLine) {
  std::string e = error_of("Engine: F_1\n\x1b[31mred\x1b[0m\x07 no colon here " + std::string(500, 'z') + "\n");
  EXPECT_EQ(e.find('\x1b'), std::string::npos) << e;
  EXPECT_EQ(e.find('\x07'), std::string::npos) << e;
  EXPECT_NE(e.find("F_1.fll:2: expected 'key: value', found '\\x1B[31mred\\x1B[0m\\x07 no colon"), std::string::npos)
      << e;
  EXPECT_LT(e.size(), 300u) << e;
  // Garbage that fuzzylite itself refuses: its message, printable, without its source location.
  e = error_of("Engine: F_1\nInputVariable: s1\n  term: NB Gaussian\x1b 1\n");
  EXPECT_EQ(e.find('\x1b'), std::string::npos) << e;
  EXPECT_NE(e.find("F_1.fll:3: not a valid term"), std::string::npos) << e;
  EXPECT_EQ(e.find("{at"), std::string::npos) << e;
  EXPECT_EQ(e.find(".cpp"), std::string::npos) << e;
  // Truncated in the middle of a term line: that line.
  const std::string t = fll();
  const std::size_t cut = t.find("  term: C20 ") + std::string("  term: C20 Const").size();
  const std::size_t line = static_cast<std::size_t>(std::count(t.begin(), t.begin() + cut, '\n')) + 1;
  e = error_of(t.substr(0, cut));
  EXPECT_NE(e.find("F_1.fll:" + std::to_string(line) + ": not a valid term"), std::string::npos) << e;
  EXPECT_EQ(e.find(".cpp"), std::string::npos) << e;
  // Truncated in the rules: the count, and the file.
  e = error_of(t.substr(0, t.find("  rule: if s1 is PB")));
  EXPECT_NE(e.find("F_1.fll: has 42 rules, the F_1 system 49"), std::string::npos) << e;
  // FIS, truncated in an MF line of the output.
  const std::string f = fis();
  const std::size_t fcut = f.find("MF3='C2'") + 6;
  e = error_of(f.substr(0, fcut), ".fis");
  EXPECT_NE(e.find("F_1.fis:"), std::string::npos) << e;
  EXPECT_EQ(e.find(".cpp"), std::string::npos) << e;
}

// The FSMC family's NB and PB: finite outer vertices beyond the input's range in the files (what
// the fuzzy-logic-toolkit's trapmf needs), read back as shoulders (infinite vertices); a file
// whose shoulder falls to 0 inside the range is refused although it agrees over the partition.
TEST_F(FuzzyImportLimits, FsmcShouldersAreFiniteInTheFilesAndReadBackAsShoulders) {
  const auto fsmc = make_controller(with_controller(builtin_scenario("paper-steps"), "fsmc"));
  const auto systems = introspect(*fsmc).fuzzy_systems();
  const auto& u1 = systems.front();
  (void)fuzzy::write_fuzzy_systems(systems, kDir / "fsmc");
  const std::string fll = pamctl::test::slurp(kDir / "fsmc/U_1.fll"), fis = pamctl::test::slurp(kDir / "fsmc/U_1.fis");
  for (const std::string* text : {&fll, &fis}) {  // no infinite vertex in any term
    std::istringstream lines(*text);
    for (std::string line; std::getline(lines, line);) {
      if (line.find("Trapezoid") != std::string::npos || line.find("trapmf") != std::string::npos) {
        EXPECT_EQ(line.find("inf"), std::string::npos) << line;
      }
    }
  }
  EXPECT_NE(fll.find("term: NB Trapezoid -3.0000000000000000e+06 -2.0000000000000000e+06 "), std::string::npos);
  EXPECT_NE(fis.find("MF1='NB':'trapmf',[-3.0000000000000000e+06 -2.0000000000000000e+06 "), std::string::npos);
  EXPECT_NE(fll.find("# pamctl: shoulders (membership 1 on the whole outer side): s1 NB, PB; ds1 NB, PB."),
            std::string::npos);
  EXPECT_NE(fis.find("AggMethod='sum'"), std::string::npos);
  EXPECT_NE(fll.find("aggregation: UnboundedSum"), std::string::npos);
  for (const char* ext : {".fll", ".fis"}) {
    SCOPED_TRACE(ext);
    const fs::path f = kDir / "fsmc" / (std::string("U_1") + ext);
    EXPECT_EQ(fuzzy::read_consequents(f, u1).size(), u1.consequents.size());
    std::unique_ptr<fl::Engine> e(std::string(ext) == ".fll" ? fl::FllImporter().fromFile(f.string())
                                                             : fl::FisImporter().fromFile(f.string()));
    EXPECT_EQ(fuzzy::restore_shoulders(*e), 4u);  // NB and PB of s1 and ds1
    const auto* nb = dynamic_cast<const fl::Trapezoid*>(e->getInputVariable(0)->getTerm("NB"));
    const auto* pb = dynamic_cast<const fl::Trapezoid*>(e->getInputVariable(0)->getTerm("PB"));
    ASSERT_TRUE(nb && pb);
    EXPECT_EQ(nb->getVertexA(), -fl::inf);
    EXPECT_EQ(nb->getVertexB(), -fl::inf);
    EXPECT_EQ(pb->getVertexD(), fl::inf);
    EXPECT_EQ(nb->membership(-1e9), 1.0);  // a shoulder, also beyond the range
  }
  // NB's outer vertices moved inside the range (to −3, −2): the same membership over the
  // partition's span, but no shoulder.
  std::string moved = fll;
  const std::string from = "NB Trapezoid -3.0000000000000000e+06 -2.0000000000000000e+06";
  moved.replace(moved.find(from), from.size(), "NB Trapezoid -3.0000000000000000e+00 -2.0000000000000000e+00");
  std::ofstream(kDir / "fsmc/U_1.fll", std::ios::binary) << moved;
  try {
    (void)fuzzy::read_consequents(kDir / "fsmc/U_1.fll", u1);
    ADD_FAILURE() << "a shoulder that ends inside the range was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("U_1.fll:8: input 's1' term NB is not a shoulder"), std::string::npos)
        << e.what();
  }
}

}  // namespace
