// The README is tested: every line of its quick tour runs here, in a temporary folder (the soak
// shortened, the benchmarks filtered), with the exit status the README says; the tour's my.yaml
// is the README's own example scenario.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using pamctl::test::slurp;

namespace {

/// The lines of the first ```LANG block after the heading `heading`.
std::vector<std::string> block_after(const std::string& text, const std::string& heading, const std::string& lang) {
  std::vector<std::string> out;
  const auto h = text.find(heading);
  if (h == std::string::npos) return out;
  const auto a = text.find("```" + lang + "\n", h);
  if (a == std::string::npos) return out;
  const auto b = text.find("\n```", a + 4 + lang.size());
  std::istringstream in(text.substr(a + 4 + lang.size(), b - a - 4 - lang.size()));
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

using pamctl::testing::Proc;
Proc sh(const std::string& cmd) { return pamctl::testing::shell(cmd + " 2>&1"); }

// The README's controller table is the registry's (pamctl controllers --markdown), not a copy
// that goes stale.
TEST(Readme, ControllerTableIsTheRegistrys) {
  const std::string readme = slurp(fs::path(PAMCTL_SOURCE_DIR) / "README.md");
  const std::string open = "<!-- controllers:", close = "<!-- /controllers -->";
  const auto a = readme.find(open), b = readme.find(close);
  ASSERT_NE(a, std::string::npos) << "README.md: no '" << open << "' block";
  ASSERT_NE(b, std::string::npos);
  const auto from = readme.find('\n', a) + 1;
  const Proc p = pamctl::testing::shell(std::string(PAMCTL_CLI) + " controllers --markdown");
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_EQ(readme.substr(from, b - from), p.out)
      << "README.md's controller table differs from `pamctl controllers --markdown`: paste its output";
}

TEST(Readme, QuickTourRuns) {
  const std::string readme = slurp(fs::path(PAMCTL_SOURCE_DIR) / "README.md");
  const auto tour = block_after(readme, "## Quick tour", "sh");
  ASSERT_GE(tour.size(), 10u) << "no quick tour found in README.md";
  const auto example = block_after(readme, "### Scenario files", "yaml");
  ASSERT_FALSE(example.empty()) << "no example scenario in README.md";
  const fs::path dir = fs::temp_directory_path() / ("pamctl_readme_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::create_directory_symlink(fs::path(PAMCTL_SOURCE_DIR) / "scenarios", dir / "scenarios");
  {
    std::ofstream my(dir / "my.yaml");
    for (const auto& l : example) my << l << "\n";
  }
  std::size_t ran = 0;
  for (std::string line : tour) {
    const std::string comment = line.find('#') != std::string::npos ? line.substr(line.find('#')) : "";
    line = line.substr(0, line.find('#'));
    line.erase(line.find_last_not_of(' ') + 1);
    if (line.empty()) continue;
    SCOPED_TRACE(line);
    std::string cmd = line;
    const int expected = comment.find("exit 3") != std::string::npos ? 3 : 0;
    if (cmd.rfind("./build/bench/pamctl_bench", 0) == 0) {
#ifdef PAMCTL_BENCH
      cmd = shell_quote(PAMCTL_BENCH) + cmd.substr(26) + " --benchmark_filter=BM_SmcStep --benchmark_min_time=0.01";
#else
      ADD_FAILURE() << "the benchmarks are not built (PAMCTL_BUILD_BENCHMARKS=OFF): the tour's line cannot run";
      continue;
#endif
    } else {
      ASSERT_EQ(cmd.rfind("./build/pamctl", 0), 0u) << "a tour line that is not pamctl";
      cmd = shell_quote(PAMCTL_CLI) + cmd.substr(14);
      if (cmd.find(" soak") != std::string::npos) cmd += " --duration 60";
    }
    const Proc p = sh("cd " + shell_quote(dir.string()) + " && " + cmd + " </dev/null");
    EXPECT_EQ(p.rc, expected) << p.out;
    if (p.rc == 0 && (line.find(" run") != std::string::npos || line.find(" compare") != std::string::npos ||
                      line.find(" soak") != std::string::npos || line.find(" campaign") != std::string::npos ||
                      line.find(" tune") != std::string::npos)) {
      EXPECT_NE(p.out.find("results in "), std::string::npos) << p.out;
    }
    ++ran;
  }
  EXPECT_EQ(ran, 27u) << "the tour changed: update this count after checking the new lines run";
  // Every result the tour wrote is a marked pamctl result; nothing is left staged.
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".tmp-"), std::string::npos) << n;
    EXPECT_EQ(n.find(".lock"), std::string::npos) << n;
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "report.html"));
  EXPECT_TRUE(fs::exists(dir / "my-out" / ".pamctl-result.json"));
  EXPECT_NE(slurp(dir / "my-out" / "config.yaml").find("name: my-run"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
