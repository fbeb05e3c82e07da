// Figures (issue 14, item 7): the scripts behind `run` and `compare` plots label the plant's
// input in its units, overlays tell up to 12 controllers apart, compare draws every joint, and
// fault runs mark the safe-state time.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "pamctl/io/scenario.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/sim/simulator.hpp"
#include "pamctl/study/compare.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {
const fs::path kScenarios = PAMCTL_SOURCE_DIR "/scenarios";

fs::path fresh(const std::string& name) {
  const auto d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  return d;
}

RunOptions no_plots() {
  RunOptions o;
  o.plots = false;
  return o;
}

/// A short run written to `dir` (log.csv and metrics.json), without figures.
RunOutcome short_run(Scenario s, double duration, const fs::path& dir) {
  s.simulation.duration = duration;
  s.metrics.t_from = 0.0;
  s.metrics.t_to = duration;
  return run_scenario(s, dir, no_plots());
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST(Plot, NumericLogColumnsRewritesOnlyStandardSignalReferences) {
  const std::string in =
      "plot 'log.csv' using 't':'qd1' with lines title 'q1', '' using 't':'tau2' title 'tau2', "
      "'log.csv' using (column('q1')+column('q2')):'ctrl.V1', 'surfaces.csv' using 'x':'F1'\n";
  const std::string out = numeric_log_columns(in, 2);
  EXPECT_EQ(out,
            "plot 'log.csv' using 1:6 with lines title 'q1', '' using 1:17 title 'tau2', "
            "'log.csv' using (column(2)+column(3)):'ctrl.V1', 'surfaces.csv' using 'x':'F1'\n");
  EXPECT_EQ(standard_column("e2", 2), 13u);
  EXPECT_EQ(standard_column("u1", 2, "u"), 16u);
  EXPECT_THROW(standard_column("ctrl.V1", 2), std::out_of_range);
}

TEST(Plot, RunPlotsLabelThePlantsInputInItsUnits) {
  const auto dir = fresh("pamctl_plot_units");
  const RunOutcome rig = short_run(parse_scenario("plant: {type: pam-rig}\n", "<rig>"), 0.5, dir / "rig");
  ASSERT_FALSE(rig.sim.aborted) << rig.sim.abort_reason;
  RunPlotSpec spec;
  spec.csv = dir / "rig/log.csv";
  spec.out_dir = dir / "rig";
  spec.title = "rig";
  const PlotScript volts = run_plot_script(spec);
  EXPECT_NE(volts.text.find("set ylabel 'valve voltage u_1 [V]'"), std::string::npos) << volts.text;
  EXPECT_NE(volts.text.find("set ylabel 'valve voltage u_2 [V]'"), std::string::npos);
  EXPECT_EQ(volts.text.find("N m"), std::string::npos) << volts.text;
  EXPECT_EQ(volts.text.find("Symbol t"), std::string::npos);
  EXPECT_EQ(volts.text.find("safe state"), std::string::npos);  // a nominal run: no marker
  EXPECT_EQ(volts.outputs.size(), 2u * 4u);

  const RunOutcome arm = short_run(builtin_scenario("paper-steps"), 0.5, dir / "arm");
  spec.csv = dir / "arm/log.csv";
  const PlotScript torque = run_plot_script(spec);
  EXPECT_NE(torque.text.find("set ylabel 'torque {/Symbol t}_1 [N m]'"), std::string::npos) << torque.text;
  EXPECT_EQ(torque.text.find("[V]"), std::string::npos);
  // The control plot reads the input's own column (16 on a 2-joint log, u1 or tau1).
  EXPECT_NE(torque.text.find("using 1:16 with lines lw 1 lc rgb '#2ca02c'"), std::string::npos);
}

TEST(Plot, TwelveOverlayCurvesHaveTwelveDistinctColoursAndDashes) {
  std::set<std::string> styles, colours, dashes;
  std::vector<OverlaySeries> series;
  for (std::size_t i = 0; i < overlay_styles; ++i) {
    const std::string st = overlay_style(i);
    styles.insert(st);
    const auto c = st.find("lc rgb '"), d = st.find(" dt "), w = st.find(" lw ");
    ASSERT_NE(c, std::string::npos) << st;
    ASSERT_NE(d, std::string::npos) << st;
    colours.insert(st.substr(c + 8, 7));
    dashes.insert(st.substr(d + 4, w - d - 4));
    series.push_back({"c" + std::to_string(i) + ".csv", "controller " + std::to_string(i), std::nullopt});
  }
  EXPECT_EQ(styles.size(), 12u);
  EXPECT_EQ(colours.size(), 12u);  // pairwise distinct in colour and in dash pattern
  EXPECT_EQ(dashes.size(), 12u);
  EXPECT_EQ(overlay_style(12), overlay_style(0));
  const std::string plot = overlay_plot(series, "e1");
  for (std::size_t i = 0; i < overlay_styles; ++i) {
    EXPECT_EQ(count(plot, overlay_style(i)), 1u) << i;
    EXPECT_NE(plot.find("'c" + std::to_string(i) + ".csv' using 't':'e1' with lines " + overlay_style(i) +
                        " title 'controller " + std::to_string(i) + "'"),
              std::string::npos)
        << plot;
  }
}

TEST(Plot, CompareDrawsEveryJointOfAThreeJointArm) {
  const auto dir = fresh("pamctl_plot_arm3");
  Scenario s = load_scenario(kScenarios / "arm3-eafsmc.yaml");
  s.simulation.duration = 1.0;
  s.metrics.t_from = 0.0;
  s.metrics.t_to = 1.0;
  const CompareResult r = run_compare(s, {"eafsmc", "pid"}, dir, RunOptions{});
  ASSERT_FALSE(r.any_aborted());
  for (const char* f : {"tracking_3.png", "error_3.png", "control_3.png", "control_1.png"})
    EXPECT_GT(fs::file_size(dir / "plots" / f), 1000u) << f;
  const PlotScript p = overlay_plot_script(r, s, dir, false);
  EXPECT_EQ(p.outputs.size(), 3u * 3u);
  EXPECT_NE(p.text.find("tracking error, joint 3 (all controllers)"), std::string::npos);
  EXPECT_NE(p.text.find("torque {/Symbol t}_3 [N m]"), std::string::npos);
  EXPECT_EQ(p.text.find("joint 4"), std::string::npos);
}

TEST(Plot, FaultRunsMarkTheSafeStateTime) {
  const auto dir = fresh("pamctl_plot_fault");
  Scenario s = load_scenario(kScenarios / "faults/encoder-dropout.yaml");
  const RunOutcome r = short_run(s, 7.0, dir / "run");
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  ASSERT_TRUE(r.sim.safe_state);
  // plot_run finds the time in the log's loop.safe column, as `pamctl run` calls it.
  RunPlotSpec spec;
  spec.csv = dir / "run/log.csv";
  spec.out_dir = dir / "run";
  spec.title = "fault";
  const PlotScript p = run_plot_script(spec);
  std::ostringstream t;
  t.precision(10);
  t << r.sim.safe_state_time;
  EXPECT_NE(p.text.find("set arrow from " + t.str() + ", graph 0 to " + t.str() + ", graph 1 nohead"),
            std::string::npos)
      << t.str() << "\n"
      << p.text.substr(0, 600);
  EXPECT_NE(p.text.find("set label 'safe state' at " + t.str()), std::string::npos);
  EXPECT_NE(p.text.find("valve voltage u_1 [V]"), std::string::npos);
  if (gnuplot_available()) {
    const auto written = plot_run(spec);
    for (const auto& f : written) EXPECT_GT(fs::file_size(f), 1000u) << f;
  }
  // compare: one marker per controller that entered the safe state, in its curve's colour.
  const CompareResult c = compare_controllers(
      [&] {
        Scenario cs = s;
        cs.simulation.duration = 7.0;
        cs.metrics.t_from = 0.0;
        cs.metrics.t_to = 7.0;
        return cs;
      }(),
      {"eafsmc", "pid"});
  const PlotScript cp = overlay_plot_script(c, s, dir / "cmp", false);
  EXPECT_NE(cp.text.find("valve voltage u_2 [V]"), std::string::npos);
  EXPECT_EQ(cp.text.find("N m"), std::string::npos);
  ASSERT_TRUE(c.entries[0].outcome.sim.safe_state);
  ASSERT_TRUE(c.entries[1].outcome.sim.safe_state);  // the dropout is seen by any law at the same sample
  EXPECT_EQ(c.entries[0].outcome.sim.safe_state_time, c.entries[1].outcome.sim.safe_state_time);
  EXPECT_EQ(count(cp.text, "set label 'safe state (eafsmc, pid)' at " + t.str()), 3u * 2u);  // one per figure
  EXPECT_EQ(count(cp.text, "set arrow from"), 3u * 2u);
  // Different times: one marker each, in the curve's colour, the labels at different heights.
  const std::string two = overlay_plot({{"a.csv", "a", 2.0}, {"b.csv", "b", 3.0}, {"c.csv", "c", std::nullopt}}, "e1");
  EXPECT_NE(two.find("set label 'safe state (a)' at 2, graph 0.04 offset -0.6,0 right front tc rgb '" +
                     overlay_style(0).substr(8, 7) + "'"),
            std::string::npos)
      << two;
  EXPECT_NE(two.find("set label 'safe state (b)' at 3, graph 0.1 "), std::string::npos) << two;
  EXPECT_EQ(count(two, "set arrow from"), 2u);
  EXPECT_NE(two.find("unset arrow\nunset label\n"), std::string::npos);
}
