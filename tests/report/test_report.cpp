// The report writer (issue 14, item 6): literal markdown cells, numbers for people, and the
// HTML from md4c with images embedded.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pamctl/io/scenario.hpp"
#include "pamctl/report/html.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/study/reproduction_report.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

TEST(Report, NumbersForPeople) {
  EXPECT_EQ(format_number(1000), "1000");
  EXPECT_EQ(format_number(999.7), "1000");
  EXPECT_EQ(format_number(142.37), "142");
  EXPECT_EQ(format_number(14234), "14200");
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(0.00123456), "0.00123");
  EXPECT_EQ(format_number(-0.0345), "-0.0345");
  EXPECT_EQ(format_number(2.0), "2");
  EXPECT_EQ(format_number(1.5e-7), "1.5e-7");
  EXPECT_EQ(format_number(2.34e8), "2.34e8");
  EXPECT_EQ(format_number(0.0), "0");
  EXPECT_EQ(format_number(123.456, 4), "123.5");
  EXPECT_EQ(format_share(1e-12), "< 1e-6");
  EXPECT_EQ(format_share(0.0), "< 1e-6");
  EXPECT_EQ(format_share(0.0123), "0.0123");
  EXPECT_EQ(format_share(2e-6), "2e-6");
}

TEST(Report, MarkdownCellsAreLiteral) {
  EXPECT_EQ(markdown_text("max |e| for t ≥ 5 s"), "max \\|e\\| for t ≥ 5 s");
  EXPECT_EQ(markdown_text("**aborted** a_b <b> [x](y) `c` & \\"),
            "\\*\\*aborted\\*\\* a\\_b \\<b> [x\\](y) \\`c\\` & \\\\");
  EXPECT_EQ(markdown_text("[N m] &amp; [a][b]"), "[N m] \\&amp; [a\\][b]");
  EXPECT_EQ(markdown_text("two\nlines"), "two lines");
  EXPECT_EQ(markdown_row({"a|b", "c"}), "| a\\|b | c |\n");
  EXPECT_EQ(markdown_header({"x", "y"}), "| x | y |\n|---|---|\n");
}

TEST(Report, HtmlRendersTablesAndEmbedsImages) {
  const auto dir = fs::temp_directory_path() / "pamctl_report_html";
  fs::remove_all(dir);
  fs::create_directories(dir / "figures");
  {
    std::ofstream png(dir / "figures/a b.png", std::ios::binary);
    png << "\x89PNG\r\n\x1a\n-fake-";
  }
  const std::string md = "# Title\n\n" + markdown_header({"claim", "max |e|", "verdict"}) +
                         markdown_row({"|e| ≤ 0.005 rad", "0.002 / 0.003", "confirmed"}) +
                         markdown_row({"**aborted**: <NaN>", "–", "not confirmed"}) +
                         "\n![Figure 1](figures/a%20b.png)\n\n*Figure 1: a caption*\n\n```yaml\nname: {x: 1}\n```\n";
  const std::string html = markdown_to_html(md, dir, "t <1>");
  EXPECT_NE(html.find("<title>t &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<h1>Title</h1>"), std::string::npos) << html;
  // Both rows have three cells; the escaped pipes are plain text in their cell.
  EXPECT_NE(html.find("<td>|e| ≤ 0.005 rad</td>"), std::string::npos) << html;
  EXPECT_NE(html.find("<th>max |e|</th>"), std::string::npos) << html;
  EXPECT_NE(html.find("<td>**aborted**: &lt;NaN&gt;</td>"), std::string::npos) << html;
  EXPECT_EQ(html.find("\\|"), std::string::npos);
  std::size_t cells = 0;
  for (auto p = html.find("<td"); p != std::string::npos; p = html.find("<td", p + 1)) ++cells;
  EXPECT_EQ(cells, 6u);
  // The image is embedded (base64 of the 14 bytes) and nothing points at the file any more.
  EXPECT_NE(html.find("<img src=\"data:image/png;base64,iVBORw0KGgotZmFrZS0=\" alt=\"Figure 1\""), std::string::npos)
      << html;
  EXPECT_EQ(html.find("figures/"), std::string::npos);
  EXPECT_NE(html.find("<em>Figure 1: a caption</em>"), std::string::npos);
  EXPECT_NE(html.find("<pre><code class=\"language-yaml\">name: {x: 1}\n</code></pre>"), std::string::npos) << html;
  EXPECT_THROW((void)markdown_to_html("![x](missing.png)\n", dir, "t"), std::runtime_error);
}

// The reproduction's report writer (study/reproduction_report.hpp), from values alone: the Setup line
// states the initial angles as q(0) from the scenario (it once read "gnuplot_quote(0) = 0.5 rad",
// a find-and-replace accident), and a caption must match a drawn figure.
TEST(Report, ReproductionReportSetupLineSaysQ0) {
  ReproduceResult res;
  res.compute_s = 1.25;
  const Scenario steps = builtin_scenario("paper-steps");
  RunOutcome literal;
  literal.sim.aborted = true;
  literal.sim.abort_reason = "|e| > 2 rad";
  ReproductionReport rep;
  rep.result = &res;
  rep.setup = &steps;
  rep.literal = &literal;
  rep.configs.push_back({"paper-steps (SMC)", "name: x\n"});
  const std::string md = reproduction_report_markdown(rep);
  const auto at = md.find("\nSetup: ");
  ASSERT_NE(at, std::string::npos) << md;
  const std::string setup = md.substr(at + 1, md.find('\n', at + 1) - at - 1);
  EXPECT_NE(setup.find("q(0) = (0.5, 0.5) rad"), std::string::npos) << setup;
  EXPECT_EQ(setup.find("gnuplot_quote"), std::string::npos) << setup;
  EXPECT_NE(setup.find("Ts = 1 ms"), std::string::npos) << setup;
  EXPECT_NE(md.find("**aborted**: \\|e\\| > 2 rad"), std::string::npos) << md;
  EXPECT_NE(md.find("### paper-steps (SMC)\n\n```yaml\nname: x\n```\n"), std::string::npos) << md;
  EXPECT_NE(md.find("Simulations, metrics and data files: 1.25 s"), std::string::npos) << md;
  EXPECT_EQ(md.find("## Figures"), std::string::npos);
  // With figures: a caption for a figure that was not drawn, or a drawn figure without a
  // caption, is a logic error.
  rep.figures = true;
  rep.figures_dir = "figs";
  rep.captions.push_back({"fig04", "Figure 4", "SMC, joint 1."});
  EXPECT_THROW((void)reproduction_report_markdown(rep), std::logic_error);
  rep.drawn = {fs::path("figs") / "fig04.png"};
  EXPECT_NE(reproduction_report_markdown(rep).find("![Figure 4](figures/fig04.png)\n\n*Figure 4: SMC, joint 1.*"),
            std::string::npos);
  rep.drawn.push_back(fs::path("figs") / "fig05.png");
  EXPECT_THROW((void)reproduction_report_markdown(rep), std::logic_error);
}
