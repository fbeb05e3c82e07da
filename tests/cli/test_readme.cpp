// The README and the docs are tested. The README: it starts with what pamctl is and its two
// commands (the second is what .ci/run runs), and every line of its quick tour runs here, in a
// temporary folder, with the exit status the README says. The docs: the example scenario of
// docs/scenarios.md runs, every line of docs/cli.md's tour names a binary, a subcommand, options
// and files that exist, the controller table of docs/controllers.md is the registry's, every page
// is in the index docs/README.md, and every relative link of the README and the pages resolves.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using pamctl::test::slurp;

namespace {

const fs::path kSource = PAMCTL_SOURCE_DIR;

/// The lines of the first ```LANG block after the heading `heading` (the whole text when the
/// heading is empty).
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

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// A shell line without its comment and trailing blanks.
std::string command_of(const std::string& line) {
  std::string cmd = line.substr(0, line.find('#'));
  cmd.erase(cmd.find_last_not_of(' ') + 1);
  return cmd;
}

std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

using pamctl::testing::Proc;
Proc sh(const std::string& cmd) { return pamctl::testing::shell(cmd + " 2>&1"); }

/// A fresh temporary folder with the repository's scenarios/ linked in; removed on destruction.
struct TourFolder {
  fs::path dir;
  explicit TourFolder(const std::string& tag)
      : dir(fs::temp_directory_path() / ("pamctl_" + tag + "_" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::create_directory_symlink(kSource / "scenarios", dir / "scenarios");
  }
  ~TourFolder() { fs::remove_all(dir); }
  TourFolder(const TourFolder&) = delete;
  TourFolder& operator=(const TourFolder&) = delete;
};

/// Every result folder under `dir` is a marked pamctl result, and nothing is left staged.
void expect_clean_results(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".tmp-"), std::string::npos) << e.path();
    EXPECT_EQ(n.find(".lock"), std::string::npos) << e.path();
  }
}

/// Whether a --help text lists the option `opt` (whole: "--control" is not "--controllers").
bool lists_option(const std::string& help, const std::string& opt) {
  for (auto at = help.find(opt); at != std::string::npos; at = help.find(opt, at + 1)) {
    const auto next = at + opt.size();
    if (next == help.size()) return true;
    const char c = help[next];
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') return true;
  }
  return false;
}

std::vector<fs::path> docs_pages() {
  std::vector<fs::path> pages;
  for (const auto& e : fs::directory_iterator(kSource / "docs"))
    if (e.is_regular_file() && e.path().extension() == ".md") pages.push_back(e.path());
  std::sort(pages.begin(), pages.end());
  return pages;
}

TEST(Readme, StartsWithWhatPamctlIsAndTheTwoCommands) {
  const std::string readme = slurp(kSource / "README.md");
  const auto lines = lines_of(readme);
  EXPECT_LE(lines.size(), 120u) << "README.md is for a first read: move the details into docs/";
  bool what = false;
  for (std::size_t i = 0; i < std::min<std::size_t>(5, lines.size()); ++i)
    what = what || lines[i].find("pamctl is ") != std::string::npos;
  EXPECT_TRUE(what) << "the first 5 lines of README.md say what pamctl is";
  // The first code block holds the two commands, nothing else.
  const auto cmds = block_after(readme, "# pamctl", "sh");
  ASSERT_EQ(cmds.size(), 2u) << "README.md's first block: the main job and the test job";
  EXPECT_EQ(command_of(cmds[0]), "bash scripts/main.sh");
  EXPECT_EQ(command_of(cmds[1]), "bash scripts/test.sh");
  EXPECT_LT(readme.find("```sh"), readme.find("## ")) << "the two commands come before the first section";
  // CI runs the README's test command, nothing different.
  const std::string ci = slurp(kSource / ".ci" / "run");
  EXPECT_NE(ci.find("\nexec " + command_of(cmds[1]) + "\n"), std::string::npos) << ci;
}

// Every line of the README's quick tour runs as written (a soak would be shortened to 60 s, the
// benchmarks filtered), in a temporary folder, with the exit status its comment gives.
TEST(Readme, QuickTourRuns) {
  const std::string readme = slurp(kSource / "README.md");
  const auto tour = block_after(readme, "## Quick tour", "sh");
  ASSERT_FALSE(tour.empty()) << "no quick tour found in README.md";
  EXPECT_LE(tour.size(), 10u) << "the quick tour is a short one: the rest belongs in docs/cli.md";
  const TourFolder folder("readme");
  const fs::path& dir = folder.dir;
  std::size_t ran = 0;
  for (const std::string& line : tour) {
    const std::string comment = line.find('#') != std::string::npos ? line.substr(line.find('#')) : "";
    const std::string cmd0 = command_of(line);
    if (cmd0.empty()) continue;
    SCOPED_TRACE(cmd0);
    std::string cmd = cmd0;
    const int expected = comment.find("exit 3") != std::string::npos ? 3 : 0;
    if (cmd.rfind("./build/bench/pamctl_bench", 0) == 0) {
#ifdef PAMCTL_BENCH
      cmd = shell_quote(PAMCTL_BENCH) + cmd.substr(26) + " --benchmark_filter=BM_SmcStep --benchmark_min_time=0.01";
#else
      ADD_FAILURE() << "the benchmarks are not built (PAMCTL_BUILD_BENCHMARKS=OFF): the tour's line cannot run";
      continue;
#endif
    } else {
      ASSERT_EQ(cmd.rfind("./build/pamctl ", 0), 0u) << "a tour line that is not pamctl";
      cmd = shell_quote(PAMCTL_CLI) + cmd.substr(14);
      if (cmd.find(" soak") != std::string::npos) cmd += " --duration 60";
    }
    const Proc p = sh("cd " + shell_quote(dir.string()) + " && " + cmd + " </dev/null");
    EXPECT_EQ(p.rc, expected) << p.out;
    const auto w = words(cmd0);
    const std::set<std::string> writing{"run", "compare", "soak", "campaign", "tune", "rt"};
    if (p.rc == 0 && w.size() > 1 && writing.count(w[1]) != 0) {
      EXPECT_NE(p.out.find("results in "), std::string::npos) << p.out;
    }
    ++ran;
  }
  EXPECT_EQ(ran, 8u) << "the tour changed: update this count after checking the new lines run";
  expect_clean_results(dir);
  // Every folder the tour wrote is a marked pamctl result.
  ASSERT_TRUE(fs::is_directory(dir / "results"));
  std::size_t results = 0;
  for (const auto& e : fs::directory_iterator(dir / "results")) {
    EXPECT_TRUE(fs::exists(e.path() / ".pamctl-result.json")) << e.path();
    ++results;
  }
  EXPECT_EQ(results, 6u) << "run ×2, compare, campaign, tune, rt";
  EXPECT_TRUE(fs::exists(dir / "results" / "paper-steps" / "metrics.json"));
  EXPECT_TRUE(fs::exists(dir / "results" / "tune-smoke" / "tuned.yaml"));
}

// docs/scenarios.md's example is a scenario that runs (as my.yaml, the name docs/cli.md uses),
// and again with --force over its own result.
TEST(Docs, ScenarioExampleRuns) {
  const auto example = block_after(slurp(kSource / "docs" / "scenarios.md"), "## An example", "yaml");
  ASSERT_FALSE(example.empty()) << "no example scenario in docs/scenarios.md";
  const TourFolder folder("scenario_example");
  const fs::path& dir = folder.dir;
  {
    std::ofstream my(dir / "my.yaml");
    for (const auto& l : example) my << l << "\n";
  }
  const std::string cd = "cd " + shell_quote(dir.string()) + " && " + shell_quote(PAMCTL_CLI);
  const Proc a = sh(cd + " run my.yaml -o my-out/ --svg </dev/null");
  ASSERT_EQ(a.rc, 0) << a.out;
  EXPECT_NE(a.out.find("results in "), std::string::npos) << a.out;
  const Proc b = sh(cd + " run my.yaml -o my-out/ --force </dev/null");
  EXPECT_EQ(b.rc, 0) << b.out;
  EXPECT_TRUE(fs::exists(dir / "my-out" / ".pamctl-result.json"));
  EXPECT_NE(slurp(dir / "my-out" / "config.yaml").find("name: my-run"), std::string::npos);
  expect_clean_results(dir);
}

// docs/cli.md's tour of every subcommand, checked without running it (the README's tour runs;
// each subcommand has its own tests): each line starts with a binary the build makes, names a
// subcommand `pamctl --help` lists, options its --help lists, and scenario files that exist.
TEST(Docs, CliPageCommandsAreValid) {
  const auto tour = block_after(slurp(kSource / "docs" / "cli.md"), "## Every subcommand", "sh");
  ASSERT_GE(tour.size(), 20u) << "no tour of the subcommands in docs/cli.md";
  const Proc top = sh(shell_quote(PAMCTL_CLI) + " --help");
  ASSERT_EQ(top.rc, 0) << top.out;
  std::map<std::string, std::string> help;  // subcommand -> its --help
  std::size_t checked = 0;
  for (const std::string& line : tour) {
    const std::string cmd = command_of(line);
    if (cmd.empty()) continue;
    SCOPED_TRACE(cmd);
    const auto w = words(cmd);
    std::string text;  // the help the options must be in
    if (w[0] == "./build/bench/pamctl_bench") {
      EXPECT_TRUE(fs::exists(kSource / "bench" / "CMakeLists.txt"));
#ifdef PAMCTL_BENCH
      const Proc p = sh(shell_quote(PAMCTL_BENCH) + " --help");
      text = p.out;
#else
      ++checked;
      continue;
#endif
    } else {
      ASSERT_EQ(w[0], "./build/pamctl") << "a line that is neither pamctl nor pamctl_bench";
      if (w.size() == 1 || w[1][0] == '-') {
        text = top.out;
      } else {
        EXPECT_NE(top.out.find("\n  " + w[1] + " "), std::string::npos) << "`pamctl --help` lists no " << w[1];
        if (help.count(w[1]) == 0) help[w[1]] = sh(shell_quote(PAMCTL_CLI) + " " + w[1] + " --help").out;
        text = help[w[1]];
      }
    }
    for (std::size_t i = 1; i < w.size(); ++i) {
      if (w[i].rfind("--", 0) == 0) {
        const std::string opt = w[i].substr(0, w[i].find('='));
        EXPECT_TRUE(lists_option(text, opt)) << opt << " is not in the --help of: " << cmd;
      } else if (w[i].rfind("scenarios/", 0) == 0) {
        EXPECT_TRUE(fs::exists(kSource / w[i])) << w[i];
      } else if (w[i] == "my.yaml") {
        EXPECT_NE(slurp(kSource / "docs" / "scenarios.md").find("## An example"), std::string::npos)
            << "my.yaml is docs/scenarios.md's example";
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 20u);
}

// The controller table of docs/controllers.md is the registry's (pamctl controllers --markdown),
// not a copy that goes stale.
TEST(Docs, ControllerTableIsTheRegistrys) {
  const std::string page = slurp(kSource / "docs" / "controllers.md");
  const std::string open = "<!-- controllers:", close = "<!-- /controllers -->";
  const auto a = page.find(open), b = page.find(close);
  ASSERT_NE(a, std::string::npos) << "docs/controllers.md: no '" << open << "' block";
  ASSERT_NE(b, std::string::npos);
  const auto from = page.find('\n', a) + 1;
  const Proc p = pamctl::testing::shell(std::string(PAMCTL_CLI) + " controllers --markdown");
  ASSERT_EQ(p.rc, 0) << p.out;
  EXPECT_EQ(page.substr(from, b - from), p.out)
      << "docs/controllers.md's controller table differs from `pamctl controllers --markdown`: paste its output";
}

// docs/README.md is the index: it links every page of docs/.
TEST(Docs, EveryPageIsInTheIndex) {
  const std::string index = slurp(kSource / "docs" / "README.md");
  std::size_t pages = 0;
  for (const auto& page : docs_pages()) {
    const std::string name = page.filename().string();
    if (name == "README.md") continue;
    EXPECT_NE(index.find("](" + name + ")"), std::string::npos) << "docs/README.md does not link " << name;
    ++pages;
  }
  EXPECT_GE(pages, 20u);
}

// Every relative link (and image) of README.md and docs/*.md points to a file or folder that
// exists (the part after '#' aside); links inside code blocks and to web addresses are not links.
TEST(Docs, RelativeLinksResolve) {
  std::vector<fs::path> files{kSource / "README.md"};
  for (const auto& p : docs_pages()) files.push_back(p);
  std::size_t links = 0;
  for (const auto& file : files) {
    bool fence = false;
    std::size_t n = 0;
    for (const std::string& line : lines_of(slurp(file))) {
      ++n;
      if (line.rfind("```", 0) == 0) fence = !fence;
      if (fence) continue;
      for (auto at = line.find("]("); at != std::string::npos; at = line.find("](", at + 2)) {
        const auto end = line.find(')', at + 2);
        if (end == std::string::npos) break;
        std::string target = line.substr(at + 2, end - at - 2);
        if (target.empty() || target[0] == '#' || target.find("://") != std::string::npos ||
            target.rfind("mailto:", 0) == 0)
          continue;
        target = target.substr(0, target.find('#'));
        target = target.substr(0, target.find(' '));  // [text](path "title")
        EXPECT_TRUE(fs::exists(file.parent_path() / target))
            << fs::relative(file, kSource).string() << ":" << n << ": " << target << " does not exist";
        ++links;
      }
    }
  }
  EXPECT_GE(links, 100u);
}

}  // namespace
