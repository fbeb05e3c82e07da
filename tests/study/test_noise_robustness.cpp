// The noise-robustness study of `pamctl reproduce` (issue 16 item 4) on a reduced grid: its runs
// are plain scenario runs, the noise changes them, the result does not depend on the thread
// count, the CSV reads back, and the figure script and the report section name every controller.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/noise_robustness.hpp"
#include "pamctl/study/reproduction_report.hpp"
#include "pamctl/study/run.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

NoiseRobustnessOptions reduced(unsigned threads) {
  NoiseRobustnessOptions o;
  o.controllers = {"smc", "pid"};
  o.sigma_counts = {0, 2};
  o.steps_duration = 4;
  o.sinusoid_duration = 4;
  o.sinusoid_metrics_from = 1;
  o.threads = threads;
  return o;
}

const NoiseRobustnessResult& study() {
  static const NoiseRobustnessResult r = run_noise_robustness(reduced(2));
  return r;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out(1);
  for (const char ch : line) {
    if (ch == sep)
      out.emplace_back();
    else
      out.back() += ch;
  }
  return out;
}

}  // namespace

TEST(NoiseRobustness, GridIsEveryControllerReferenceAndSigma) {
  const auto& r = study();
  ASSERT_EQ(r.runs.size(), 2u * 2u * 2u);
  EXPECT_EQ(r.references, (std::vector<std::string>{"steps", "sinusoid"}));
  EXPECT_EQ(r.threads, 2u);
  // σ in rad from the rig's encoder: 14400 counts per revolution.
  EXPECT_DOUBLE_EQ(r.resolution, 2 * std::numbers::pi / 14400);
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t ri = 0; ri < 2; ++ri)
      for (std::size_t k = 0; k < 2; ++k) {
        const NoiseRun& run = r.at(c, ri, k);
        EXPECT_EQ(run.controller, r.controllers[c]);
        EXPECT_EQ(run.reference, r.references[ri]);
        EXPECT_EQ(run.sigma_counts, r.sigma_counts[k]);
        EXPECT_EQ(run.sigma_rad, r.sigma_counts[k] * r.resolution);
        EXPECT_EQ(run.status, "ok") << run.controller << " " << run.reference << " " << run.detail;
        EXPECT_EQ(run.rmse.size(), 2u);
      }
  // The defaults: the whole grid is every registered type.
  EXPECT_TRUE(NoiseRobustnessOptions{}.controllers.empty());
  EXPECT_EQ(NoiseRobustnessOptions{}.sigma_counts, (std::vector<double>{0, 0.5, 1, 2, 3}));
}

TEST(NoiseRobustness, ScenarioIsTheRigWithNoiseAndTheStudyWindows) {
  const auto opt = reduced(1);
  const double sigma = 2 * rig_encoder_resolution();
  const Scenario s = parse_scenario(noise_scenario_yaml("pid", "sinusoid", sigma, opt), "<test>");
  EXPECT_EQ(s.plant.type, "pam-rig");
  EXPECT_EQ(s.controller.type, "pid");
  EXPECT_EQ(s.simulation.sensors.noise_std, sigma);  // exactly: the YAML text reads back to σ
  EXPECT_EQ(s.simulation.sensors.noise_seed, 1u);
  EXPECT_EQ(s.simulation.sensors.encoder_counts, 14400);
  EXPECT_EQ(s.reference.type, "sinusoid");
  EXPECT_EQ(s.reference.sinusoid.amplitude, (std::vector<double>{0.6, 0.6}));
  EXPECT_EQ(s.reference.sinusoid.frequency, (std::vector<double>{0.1, 0.13}));
  EXPECT_EQ(s.metrics.t_from, 1.0);
  // The steps: the rig scenario's default reference and metrics window; the full study's default
  // duration is the scenario's.
  const Scenario rig = parse_scenario("plant: {type: pam-rig}\n", "<rig>");
  const Scenario st = parse_scenario(noise_scenario_yaml("smc", "steps", 0, NoiseRobustnessOptions{}), "<test>");
  EXPECT_EQ(st.reference.type, rig.reference.type);
  EXPECT_EQ(st.reference.steps.levels, rig.reference.steps.levels);
  EXPECT_EQ(st.simulation.duration, rig.simulation.duration);
  EXPECT_EQ(st.metrics.t_from, rig.metrics.t_from);
  EXPECT_EQ(st.simulation.sensors.velocity, rig.simulation.sensors.velocity);  // not set by the study
  EXPECT_THROW((void)noise_scenario_yaml("smc", "ellipse", 0, opt), std::invalid_argument);
}

TEST(NoiseRobustness, ZeroNoiseEqualsAPlainRunOfTheSameScenario) {
  const auto& r = study();
  for (std::size_t c = 0; c < r.controllers.size(); ++c)
    for (std::size_t ri = 0; ri < r.references.size(); ++ri) {
      const std::string& ctrl = r.controllers[c];
      const std::string& ref = r.references[ri];
      // The same scenario text, run as `pamctl run` does (with the Lyapunov check).
      const RunOutcome plain = simulate_scenario(parse_scenario(noise_scenario_yaml(ctrl, ref, 0, reduced(1)), "<p>"));
      ASSERT_FALSE(plain.sim.aborted);
      for (std::size_t j = 0; j < 2; ++j) EXPECT_EQ(r.at(c, ri, 0).rmse[j], plain.metrics.joints[j].rmse) << ctrl;
      if (ref != "steps") continue;
      // And the rig scenario without any sensors section: σ = 0 is the rig's default sensing.
      const RunOutcome bare = simulate_scenario(parse_scenario(
          "plant: {type: pam-rig}\ncontroller: {type: " + ctrl + "}\nsimulation: {duration: 4}\n", "<bare>"));
      for (std::size_t j = 0; j < 2; ++j) EXPECT_EQ(r.at(c, ri, 0).rmse[j], bare.metrics.joints[j].rmse) << ctrl;
    }
}

TEST(NoiseRobustness, NoiseChangesTheRmse) {
  const auto& r = study();
  for (std::size_t c = 0; c < r.controllers.size(); ++c)
    for (std::size_t ri = 0; ri < r.references.size(); ++ri)
      for (std::size_t j = 0; j < 2; ++j) {
        const double quiet = r.at(c, ri, 0).rmse[j], noisy = r.at(c, ri, 1).rmse[j];
        EXPECT_NE(quiet, noisy) << r.controllers[c] << " " << r.references[ri] << " joint " << j + 1;
        EXPECT_GT(quiet, 0.0);
        EXPECT_TRUE(std::isfinite(noisy));
      }
}

TEST(NoiseRobustness, ResultsDoNotDependOnTheThreadCount) {
  const NoiseRobustnessResult one = run_noise_robustness(reduced(1));
  const auto& two = study();
  EXPECT_EQ(one.threads, 1u);
  ASSERT_EQ(one.runs.size(), two.runs.size());
  for (std::size_t i = 0; i < one.runs.size(); ++i) {
    EXPECT_EQ(one.runs[i].controller, two.runs[i].controller);
    EXPECT_EQ(one.runs[i].reference, two.runs[i].reference);
    EXPECT_EQ(one.runs[i].status, two.runs[i].status);
    EXPECT_EQ(one.runs[i].rmse, two.runs[i].rmse) << i;  // bit for bit
  }
  EXPECT_EQ(noise_robustness_csv(one), noise_robustness_csv(two));
  EXPECT_EQ(noise_robustness_markdown(one), noise_robustness_markdown(two));
}

TEST(NoiseRobustness, CsvParsesBackWithTheExpectedRows) {
  const auto& r = study();
  std::istringstream in(noise_robustness_csv(r));
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "controller,reference,sigma_counts,sigma_rad,rmse_j1,rmse_j2,status");
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    const auto f = split(line, ',');
    ASSERT_EQ(f.size(), 7u) << line;
    ASSERT_LT(rows, r.runs.size());
    const NoiseRun& run = r.runs[rows];
    EXPECT_EQ(f[0], run.controller);
    EXPECT_EQ(f[1], run.reference);
    EXPECT_EQ(std::stod(f[2]), run.sigma_counts);
    EXPECT_EQ(std::stod(f[3]), run.sigma_rad);
    EXPECT_EQ(std::stod(f[4]), run.rmse[0]);  // exact: 17 significant digits
    EXPECT_EQ(std::stod(f[5]), run.rmse[1]);
    EXPECT_EQ(f[6], "ok");
    ++rows;
  }
  EXPECT_EQ(rows, r.runs.size());
}

TEST(NoiseRobustness, RunsThatDidNotCompleteAreWordsNotNumbers) {
  NoiseRobustnessResult r = study();
  NoiseRun& ab = r.runs[1];  // smc, steps, σ = 2
  ab.status = "aborted";
  ab.detail = "q1 diverged";
  ab.rmse.clear();
  for (std::size_t k = 0; k < 2; ++k) {  // pid on the sinusoid (runs 6, 7): no run completed
    r.runs[6 + k].status = "safe state";
    r.runs[6 + k].rmse.clear();
  }
  const auto lines = split(noise_robustness_csv(r), '\n');
  EXPECT_EQ(lines[2].rfind("smc,steps,2,", 0), 0u) << lines[2];
  EXPECT_TRUE(lines[2].ends_with(",,,aborted")) << lines[2];
  EXPECT_TRUE(lines[7].ends_with(",,,safe state")) << lines[7];
  const std::string md = noise_robustness_markdown(r);
  const std::string smc_steps0 = format_number(r.at(0, 0, 0).rmse[0]) + " / " + format_number(r.at(0, 0, 0).rmse[1]);
  EXPECT_NE(md.find("| smc | steps | " + smc_steps0 + " | aborted |"), std::string::npos) << md;
  EXPECT_NE(md.find("| pid | sinusoid | safe state | safe state |"), std::string::npos) << md;
  const std::string sec = noise_robustness_section(r, nullptr);
  EXPECT_NE(sec.find("- smc on steps, σ = 2 counts: aborted (q1 diverged)"), std::string::npos) << sec;
  EXPECT_EQ(sec.find("!["), std::string::npos);  // no figure given, none shown
  // The figure leaves them out; a controller without any completed run is still in the key.
  const std::string g = noise_robustness_plot_script(r, "/tmp").text;
  EXPECT_NE(g.find("keyentry with linespoints"), std::string::npos);
  EXPECT_NE(g.find("'pid (no run completed)'"), std::string::npos);
  EXPECT_EQ(g.find("$d1_1 "), std::string::npos);
}

TEST(NoiseRobustness, FigureAndReportSectionNameEveryController) {
  const auto& r = study();
  const fs::path dir = fs::temp_directory_path() / "pamctl_noise_figure";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const PlotScript ps = noise_robustness_plot_script(r, dir);
  ASSERT_EQ(ps.outputs.size(), 2u);
  EXPECT_EQ(ps.outputs[0], dir / "noise_robustness.png");
  EXPECT_EQ(ps.outputs[1], dir / "noise_robustness.svg");
  for (const auto& c : r.controllers) EXPECT_NE(ps.text.find("title '" + c + "'"), std::string::npos) << c;
  EXPECT_NE(ps.text.find("set logscale y"), std::string::npos);
  EXPECT_NE(ps.text.find("'(a) steps'"), std::string::npos);
  EXPECT_NE(ps.text.find("'(b) sinusoid'"), std::string::npos);
  if (gnuplot_available()) {
    run_gnuplot(ps.text, dir);
    for (const auto& f : ps.outputs) EXPECT_GT(fs::file_size(f), 1000u) << f;
  }
  const FigureCaption cap = noise_robustness_caption(r);
  EXPECT_EQ(cap.stem, "noise_robustness");
  EXPECT_NE(cap.text.find("t ∈ [1, 4] s"), std::string::npos) << cap.text;  // the sinusoid's window
  const std::string sec = noise_robustness_section(r, &cap);
  EXPECT_EQ(sec.rfind("## Noise robustness on the PAM rig\n", 0), 0u);
  EXPECT_NE(sec.find("![Noise robustness](figures/noise_robustness.png)"), std::string::npos);
  EXPECT_NE(sec.find(markdown_text(cap.name + ": " + cap.text)), std::string::npos);
  EXPECT_NE(sec.find("14400-count encoder"), std::string::npos);
  EXPECT_NE(sec.find(noise_robustness_markdown(r)), std::string::npos);
  for (std::size_t c = 0; c < r.controllers.size(); ++c)
    for (std::size_t ri = 0; ri < r.references.size(); ++ri) {
      std::string row = "| " + r.controllers[c] + " | " + r.references[ri] + " |";
      for (std::size_t k = 0; k < r.sigma_counts.size(); ++k)
        row += " " + format_number(r.at(c, ri, k).rmse[0]) + " / " + format_number(r.at(c, ri, k).rmse[1]) + " |";
      EXPECT_NE(sec.find(row), std::string::npos) << row << "\n" << sec;
    }
  EXPECT_NE(sec.find("σ = 2 counts (" + format_number(2 * r.resolution) + " rad)"), std::string::npos);
  fs::remove_all(dir);
}

TEST(NoiseRobustness, UnknownControllerIsAnInputError) {
  NoiseRobustnessOptions o = reduced(1);
  o.controllers = {"smc", "no-such-law"};
  EXPECT_THROW((void)run_noise_robustness(o), InputError);
}
