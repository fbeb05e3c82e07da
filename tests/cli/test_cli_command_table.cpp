// The recipe "how to add a subcommand" (apps/pamctl/commands/command.hpp), done for a toy verb:
// the add function its file commands/<verb>.cpp would define, and one row appended to the tool's
// table, are all it takes for the verb to be declared, listed, parsed, checked and run.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "commands/command.hpp"
#include "commands/common.hpp"

namespace {
using namespace pamctl::cli;

struct ToyArgs {
  std::string name;
  int times = 1;
  bool loud = false;
};
int g_toy_runs = 0;
ToyArgs g_toy_seen;

// What commands/toy.cpp would hold: the subcommand, its options bound to its arguments, its run.
Command add_toy(CLI::App& app) {
  auto a = std::make_shared<ToyArgs>();
  auto* sub = app.add_subcommand("toy", "a toy verb (tests/cli/test_cli_command_table.cpp)");
  sub->footer(exit_footer(kKeepsNothing));
  sub->add_option("name", a->name, "who to greet")->required();
  sub->add_option("--times", a->times, "how often (default 1)")->check(CLI::Range(1, 10));
  sub->add_flag("--loud", a->loud, "shout");
  return {sub, [a] {
            ++g_toy_runs;
            g_toy_seen = *a;
            return a->loud ? kExitAborted : kExitOk;
          }};
}

// The tool's table with the toy's row appended (the one line commands/table.cpp would get).
std::vector<AddCommand> table_with_toy() {
  std::vector<AddCommand> t(command_table().begin(), command_table().end());
  t.push_back(add_toy);
  return t;
}

struct Tool {
  CLI::App app{"pamctl"};
  std::vector<Command> commands;
  Tool() {
    app.require_subcommand(1);
    commands = add_commands(app, table_with_toy());
  }
};

std::vector<std::string> names(const CLI::App& app) {
  std::vector<std::string> out;
  for (const auto* s : app.get_subcommands([](const CLI::App*) { return true; })) out.push_back(s->get_name());
  return out;
}
}  // namespace

TEST(CliCommandTable, TheToolsVerbsInHelpsOrder) {
  CLI::App app{"pamctl"};
  const auto commands = add_commands(app, command_table());
  EXPECT_EQ(commands.size(), command_table().size());
  EXPECT_EQ(names(app),
            (std::vector<std::string>{"run", "select-k", "compare", "soak", "controllers", "reproduce", "rt", "scope",
                                      "plant-server", "identify", "campaign", "tune", "fdi"}));
}

TEST(CliCommandTable, ToyVerbIsListedAfterTheToolsVerbs) {
  Tool t;
  const auto n = names(t.app);
  ASSERT_EQ(n.size(), command_table().size() + 1);
  EXPECT_EQ(n.back(), "toy");
  const std::string help = t.app.help();
  EXPECT_NE(help.find("a toy verb (tests/cli/test_cli_command_table.cpp)"), std::string::npos) << help;
  const std::string toy_help = t.commands.back().app->help();
  EXPECT_NE(toy_help.find("--times INT:INT in [1 - 10]"), std::string::npos) << toy_help;
  EXPECT_NE(toy_help.find("130 interrupted (SIGINT/SIGTERM): nothing is written"), std::string::npos) << toy_help;
}

TEST(CliCommandTable, ToyVerbParsesAndRuns) {
  Tool t;
  g_toy_runs = 0;
  t.app.parse("toy world --times 3 --loud", false);
  EXPECT_EQ(run_parsed(t.commands), kExitAborted);
  EXPECT_EQ(g_toy_runs, 1);
  EXPECT_EQ(g_toy_seen.name, "world");
  EXPECT_EQ(g_toy_seen.times, 3);
  EXPECT_TRUE(g_toy_seen.loud);

  Tool quiet;  // defaults where an option is not given
  quiet.app.parse("toy you", false);
  EXPECT_EQ(run_parsed(quiet.commands), kExitOk);
  EXPECT_EQ(g_toy_runs, 2);
  EXPECT_EQ(g_toy_seen.times, 1);
  EXPECT_FALSE(g_toy_seen.loud);
}

TEST(CliCommandTable, ToyVerbsOptionsAreChecked) {
  Tool t;
  g_toy_runs = 0;
  try {
    t.app.parse("toy world --times 11", false);
    ADD_FAILURE() << "--times 11 was accepted";
  } catch (const CLI::ParseError& e) {
    EXPECT_EQ(parse_error_text(t.app, e, "toy"), "--times: Value 11 not in range 1 to 10");
  }
  Tool missing;
  EXPECT_THROW(missing.app.parse("toy", false), CLI::RequiredError);
  Tool unknown;
  try {
    unknown.app.parse("tyo world", false);
    ADD_FAILURE() << "tyo was accepted";
  } catch (const CLI::ParseError& e) {
    const std::string what = parse_error_text(unknown.app, e, "tyo");
    EXPECT_EQ(what.rfind("unknown subcommand 'tyo' (allowed: run select-k", 0), 0u) << what;
    EXPECT_NE(what.find(" tune fdi toy)"), std::string::npos) << what;
  }
  EXPECT_EQ(g_toy_runs, 0);
}

TEST(CliCommandTable, TheToolsVerbsStillRunBesideTheToy) {
  Tool t;
  g_toy_runs = 0;
  t.app.parse("controllers --markdown", false);
  testing::internal::CaptureStdout();
  const int status = run_parsed(t.commands);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(status, kExitOk);
  EXPECT_NE(out.find("| `eafsmc` |"), std::string::npos) << out;
  EXPECT_EQ(g_toy_runs, 0);
}
