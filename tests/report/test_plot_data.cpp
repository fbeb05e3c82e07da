// Figures from data blocks (issue 35, item 2): a line thinned to its figure's pixel columns keeps
// each column's first, last, lowest and highest point; a path clipped to a zoom keeps what the
// zoom draws; a data block reads back to the same doubles, in gnuplot too; and gnuplot draws the
// thinned line with the same extent as the whole one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pamctl/report/plot.hpp"
#include "pamctl/report/plot_data.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

/// A noisy, step-like signal sampled at 1 ms for 20 s (20001 points), like a log's error column.
struct Signal {
  std::vector<double> t, y;
};
Signal signal(std::size_t n = 20001) {
  Signal s;
  unsigned long long state = 12345;
  for (std::size_t i = 0; i < n; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double noise = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    const double t = 1e-3 * static_cast<double>(i);
    s.t.push_back(t);
    s.y.push_back((t < 5 ? 0.5 * std::exp(-t) : 0.01 * std::sin(3 * t)) + 2e-3 * noise + (i == 7777 ? 0.2 : 0.0));
  }
  return s;
}

std::vector<std::size_t> all_rows(std::size_t n) { return every_nth_row(n, 1); }

/// The column of x over [x0, x1] split into `columns`, as decimate_line computes it (columns per
/// unit of x, then the offset times that: the same rounding at a column's edge).
std::size_t column_of(double x, double x0, double x1, std::size_t columns) {
  const double per = static_cast<double>(columns) / (x1 - x0);
  return std::min(columns - 1, static_cast<std::size_t>((x - x0) * per));
}

}  // namespace

TEST(PlotData, EveryNthRowIsWhatGnuplotsEveryTakesBelowALogHeader) {
  // gnuplot counts a log.csv's header as line 0: `every 5` takes data rows 4, 9, 14, ...
  EXPECT_EQ(every_nth_row(12, 5), (std::vector<std::size_t>{4, 9}));
  EXPECT_EQ(every_nth_row(4, 1), (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(every_nth_row(3, 0), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(every_nth_row(3, 5).empty());
}

TEST(PlotData, DecimationKeepsEveryColumnsFirstLastLowestAndHighestPoint) {
  const Signal s = signal();
  for (const std::size_t columns : {std::size_t{100}, std::size_t{1800}}) {
    const auto rows = all_rows(s.t.size());
    const auto kept = decimate_line(s.t, s.y, rows, columns);
    ASSERT_LE(kept.size(), 4 * columns);
    ASSERT_LT(kept.size(), rows.size() / 2);
    for (std::size_t k = 1; k < kept.size(); ++k) ASSERT_LT(kept[k - 1], kept[k]) << "in order, each once";
    // Per column: the same first, last, least and greatest y as all the points of that column.
    const double x0 = s.t.front(), x1 = s.t.back();
    std::vector<double> lo(columns, INFINITY), hi(columns, -INFINITY), klo(columns, INFINITY), khi(columns, -INFINITY);
    std::vector<std::size_t> first(columns, SIZE_MAX), last(columns, 0), kfirst(columns, SIZE_MAX), klast(columns, 0);
    for (const std::size_t r : rows) {
      const std::size_t c = column_of(s.t[r], x0, x1, columns);
      lo[c] = std::min(lo[c], s.y[r]);
      hi[c] = std::max(hi[c], s.y[r]);
      first[c] = std::min(first[c], r);
      last[c] = std::max(last[c], r);
    }
    for (const std::size_t r : kept) {
      const std::size_t c = column_of(s.t[r], x0, x1, columns);
      klo[c] = std::min(klo[c], s.y[r]);
      khi[c] = std::max(khi[c], s.y[r]);
      kfirst[c] = std::min(kfirst[c], r);
      klast[c] = std::max(klast[c], r);
    }
    for (std::size_t c = 0; c < columns; ++c) {
      EXPECT_EQ(klo[c], lo[c]) << "column " << c;
      EXPECT_EQ(khi[c], hi[c]) << "column " << c;
      EXPECT_EQ(kfirst[c], first[c]) << "column " << c;
      EXPECT_EQ(klast[c], last[c]) << "column " << c;
    }
    EXPECT_EQ(kept.front(), 0u);
    EXPECT_EQ(kept.back(), s.t.size() - 1);
    EXPECT_NE(std::find(kept.begin(), kept.end(), std::size_t{7777}), kept.end()) << "the one-sample spike";
  }
}

TEST(PlotData, DecimationOfASubsetKeepsItsRowsAndKeepsShortLinesWhole) {
  const Signal s = signal();
  const auto every5 = every_nth_row(s.t.size(), 5);
  for (const std::size_t r : decimate_line(s.t, s.y, every5, 200)) EXPECT_EQ((r + 1) % 5, 0u) << r;
  const std::vector<std::size_t> few{0, 10, 20, 30};
  EXPECT_EQ(decimate_line(s.t, s.y, few, 1), few);
  EXPECT_EQ(decimate_line(s.t, s.y, every5, 0), every5) << "0 columns: every row";
  EXPECT_THROW((void)decimate_line(s.t, s.y, {0, s.t.size()}, 10), std::invalid_argument);
}

TEST(PlotData, DecimationKeepsEveryPointOfAColumnWithAnUndefinedValue) {
  Signal s = signal(2001);
  s.y[1000] = std::numeric_limits<double>::quiet_NaN();
  const auto kept = decimate_line(s.t, s.y, all_rows(s.t.size()), 20);  // 100 points per column
  const std::size_t c = column_of(s.t[1000], s.t.front(), s.t.back(), 20);
  std::size_t in_column = 0, total = 0;
  for (std::size_t r = 0; r < s.t.size(); ++r)
    if (column_of(s.t[r], s.t.front(), s.t.back(), 20) == c) ++total;
  for (const std::size_t r : kept)
    if (column_of(s.t[r], s.t.front(), s.t.back(), 20) == c) ++in_column;
  EXPECT_EQ(in_column, total);
  EXPECT_LT(kept.size(), total + 4 * 20);
}

TEST(PlotData, ClipKeepsTheSegmentsThatMeetTheBoxWithBreaksBetweenRuns) {
  // A circle twice round: the box on its right meets it in two runs of segments.
  std::vector<double> x, y;
  for (int i = 0; i <= 2000; ++i) {
    x.push_back(std::cos(2 * M_PI * i / 1000.0));
    y.push_back(std::sin(2 * M_PI * i / 1000.0));
  }
  const double x0 = 0.9, x1 = 1.1, y0 = -0.1, y1 = 0.1;
  const auto kept = clip_path(x, y, all_rows(x.size()), x0, x1, y0, y1);
  std::size_t breaks = 0, segments = 0;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    if (kept[k] == kDataBreak) {
      ++breaks;
      continue;
    }
    if (k + 1 < kept.size() && kept[k + 1] != kDataBreak) {
      ASSERT_EQ(kept[k + 1], kept[k] + 1) << "a run is consecutive points";
      ++segments;
    }
  }
  std::size_t meeting = 0;
  for (std::size_t i = 0; i + 1 < x.size(); ++i)
    if (std::max(x[i], x[i + 1]) >= x0 && std::min(x[i], x[i + 1]) <= x1 && std::max(y[i], y[i + 1]) >= y0 &&
        std::min(y[i], y[i + 1]) <= y1)
      ++meeting;
  EXPECT_EQ(segments, meeting);
  EXPECT_EQ(breaks, 2u) << "start, the second time round, the end of the first lap";
  EXPECT_LT(kept.size(), x.size() / 10);
}

TEST(PlotData, DataBlockReadsBackToTheSameDoubles) {
  const std::vector<double> a{0.1, -1.0 / 3.0, 1e-300, 12345.678901234567, std::numeric_limits<double>::quiet_NaN()};
  const std::vector<double> b{1, 2, 3, 4, 5};
  const std::string text = gnuplot_datablock("d_1", {&a, &b}, {0, 1, kDataBreak, 2, 3, 4});
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "$d_1 << EOD");
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[2], "") << "the break";
  EXPECT_EQ(lines[5], "NaN 5");
  EXPECT_EQ(lines[6], "EOD");
  const std::size_t rows[] = {0, 1, 3, 4};
  for (std::size_t k = 0; k < 4; ++k) {
    if (k == 2) continue;
    const std::size_t r = rows[k] < 2 ? rows[k] : rows[k] - 1;
    char* end = nullptr;
    const double va = std::strtod(lines[rows[k]].c_str(), &end);
    EXPECT_EQ(va, a[r]) << lines[rows[k]];
    EXPECT_EQ(std::strtod(end, nullptr), b[r]);
  }
  EXPECT_THROW((void)gnuplot_datablock("1d", {&a}, {0}), std::invalid_argument);
  EXPECT_THROW((void)gnuplot_datablock("d-x", {&a}, {0}), std::invalid_argument);
  EXPECT_THROW((void)gnuplot_datablock("d", {&a, &b}, {5}), std::invalid_argument);
}

namespace {

/// The extent (least and greatest x and y) of the points of the blue curve in a gnuplot SVG.
struct Extent {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  std::size_t points = 0;
};
Extent curve_extent(const fs::path& svg) {
  std::ifstream f(svg);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  // gnuplot writes a curve as <path stroke='rgb(  0,   0, 255)'  d='M x,y L x,y ...'/> elements.
  const std::string key = "<path stroke='rgb(  0,   0, 255)'";
  Extent e;
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    const auto d = text.find("d='", at);
    const auto end = text.find('\'', d + 3);
    std::istringstream p(text.substr(d + 3, end - d - 3));
    std::string tok;
    while (p >> tok) {
      if (tok[0] == 'M' || tok[0] == 'L') tok = tok.substr(1);
      const auto comma = tok.find(',');
      if (comma == std::string::npos) continue;
      const double x = std::strtod(tok.c_str(), nullptr), y = std::strtod(tok.c_str() + comma + 1, nullptr);
      e.x0 = std::min(e.x0, x);
      e.x1 = std::max(e.x1, x);
      e.y0 = std::min(e.y0, y);
      e.y1 = std::max(e.y1, y);
      ++e.points;
    }
  }
  return e;
}

}  // namespace

TEST(PlotData, GnuplotReadsTheBlockBackAndDrawsTheThinnedLineAsWide) {
  if (!gnuplot_available()) GTEST_SKIP() << "gnuplot not on PATH";
  const fs::path dir = fs::temp_directory_path() / "pamctl_test_plot_data";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Signal s = signal();
  const auto rows = all_rows(s.t.size());
  const auto kept = decimate_line(s.t, s.y, rows, 1800);  // 2 columns per pixel of a 900 px figure
  std::ostringstream g;
  g << gnuplot_datablock("all", {&s.t, &s.y}, rows) << gnuplot_datablock("thin", {&s.t, &s.y}, kept) << "set print "
    << gnuplot_quote(dir / "stats.txt") << "\n";
  for (const char* b : {"all", "thin"})
    g << "stats $" << b << " using 1:2 nooutput\nprint sprintf('%d %.17g %.17g %.17g %.17g', STATS_records, "
      << "STATS_min_x, STATS_max_x, STATS_min_y, STATS_max_y)\n";
  g << "unset print\n";
  for (const char* b : {"all", "thin"})
    g << "set terminal svg size 900,420\nset output " << gnuplot_quote(dir / (std::string(b) + ".svg")) << "\nplot $"
      << b << " using 1:2 with lines lc rgb '#0000ff' notitle\nunset output\n";
  run_gnuplot(g.str(), dir);
  std::ifstream st(dir / "stats.txt");
  std::size_t n_all = 0, n_thin = 0;
  double all[4], thin[4];
  st >> n_all >> all[0] >> all[1] >> all[2] >> all[3] >> n_thin >> thin[0] >> thin[1] >> thin[2] >> thin[3];
  ASSERT_TRUE(st) << "gnuplot's stats of the two blocks";
  EXPECT_EQ(n_all, s.t.size());
  EXPECT_EQ(n_thin, kept.size());
  for (int k = 0; k < 4; ++k) EXPECT_EQ(thin[k], all[k]) << "extent " << k;
  EXPECT_EQ(all[3], *std::max_element(s.y.begin(), s.y.end())) << "read back exactly";
  const Extent ea = curve_extent(dir / "all.svg"), et = curve_extent(dir / "thin.svg");
  ASSERT_GT(ea.points, 0u);
  ASSERT_GT(et.points, 0u);
  EXPECT_LT(et.points, ea.points / 2);
  EXPECT_EQ(et.x0, ea.x0);
  EXPECT_EQ(et.x1, ea.x1);
  EXPECT_EQ(et.y0, ea.y0);
  EXPECT_EQ(et.y1, ea.y1);
  fs::remove_all(dir);
}
