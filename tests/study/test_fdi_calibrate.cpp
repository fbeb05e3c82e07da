// `pamctl fdi calibrate` (docs/fault-diagnosis.md "Calibration"): thresholds from a campaign
// result's healthy runs. On synthetic peaks drawn from an exponential tail with a known rate the
// threshold lands where the tail puts the target probability, and never below the margin over
// the largest peak; the YAML it writes is a scenario's fdi: block; bad input is named, exit 2,
// nothing written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/fdi_calibrate.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-fcal-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A campaign result folder as pamctl campaign writes one, with the rows given (not run).
void write_result(const fs::path& dir, const std::string& text, const std::vector<CampaignRow>& rows) {
  const Campaign c = parse_campaign(text, (dir / "campaign.yaml").string(), dir);
  std::ofstream(dir / "campaign.yaml") << text;
  std::ofstream(dir / "base.yaml") << c.base_yaml;
  nlohmann::ordered_json st{
      {"campaign", c.name}, {"fingerprint", c.fingerprint()}, {"complete", true},         {"shard", 0},
      {"shards", 1},        {"runs_total", c.run_count()},    {"runs_here", rows.size()}, {"base_dir", dir.string()}};
  std::ofstream(dir / "campaign.json") << st.dump(2) << "\n";
  std::ofstream out(dir / "runs.csv");
  out << campaign_csv_header(c) << "\n";
  for (const auto& r : rows) out << campaign_csv_row(c, r) << "\n";
}

// Healthy rows whose peaks are offset + Exp(rate) (per kind), 20 s each.
std::vector<CampaignRow> healthy_rows(const Campaign& c, std::size_t n, const std::array<double, 3>& offset,
                                      const std::array<double, 3>& rate) {
  std::mt19937_64 gen(34);
  std::vector<CampaignRow> rows;
  for (std::size_t i = 0; i < n; ++i) {
    CampaignRow r;
    r.index = i;
    r.sample = i;
    r.controller = c.controllers[0];
    for (const auto& kv : campaign_settings(c, i)) r.values.push_back(kv.second);
    r.fault = "none";
    r.status = "ok";
    r.rmse = r.max_abs_e = r.total_variation = r.energy = {0.01, 0.02};
    r.fdi.healthy_s = 20;
    double* peaks[] = {&r.fdi.peak_encoder, &r.fdi.peak_chamber, &r.fdi.peak_torque};
    for (std::size_t k = 0; k < 3; ++k)
      *peaks[k] = rate[k] > 0 ? offset[k] + std::exponential_distribution<double>(rate[k])(gen) : 0.0;
    r.fdi.false_alarm = 0;
    rows.push_back(r);
  }
  return rows;
}

const std::string kHealthy =
    "name: healthy\nscenario: {plant: {type: pam-rig}, simulation: {duration: 20}}\ncontrollers: [sta]\n"
    "samples: 2000\nset: {fdi.enabled: true, fdi.act: false}\n";

}  // namespace

TEST(FdiCalibrate, TheThresholdIsWhereAnExponentialTailPutsTheTargetRate) {
  const fs::path d = scratch("exp");
  const Campaign c = parse_campaign(kHealthy, "healthy.yaml", d);
  ASSERT_TRUE(c.fdi);
  // Encoder peaks 1 + Exp(1), chamber 4 + Exp(0.5), torque: not computed (0).
  write_result(d, kHealthy, healthy_rows(c, 2000, {1.0, 4.0, 0.0}, {1.0, 0.5, 0.0}));
  FdiCalibrationOptions o;  // 0.01 per hour, margin 1.2
  const FdiCalibration cal = calibrate_fdi(d, o);
  EXPECT_EQ(cal.healthy_runs, 2000u);
  EXPECT_NEAR(cal.hours, 2000 * 20 / 3600.0, 1e-9);
  EXPECT_FALSE(cal.act);
  const double p = 0.01 / 3 * 20 / 3600.0;  // per run and residual kind
  EXPECT_NEAR(cal.per_run_p, p, 1e-15);
  // P(peak > h) = exp(−rate (h − offset)) = p  ⇒  h = offset + ln(1/p) / rate.
  const double want_enc = 1.0 + std::log(1.0 / p), want_ch = 4.0 + std::log(1.0 / p) / 0.5;
  const TailFit& enc = cal.fit[0];
  const TailFit& ch = cal.fit[1];
  EXPECT_EQ(enc.exceedances, 200u);
  EXPECT_NEAR(enc.beta, 1.0, 0.15);  // the mean excess: 1 / rate
  EXPECT_NEAR(ch.beta, 2.0, 0.3);
  EXPECT_NEAR(enc.h, want_enc, 0.15 * want_enc) << "largest " << enc.largest;
  EXPECT_NEAR(ch.h, want_ch, 0.15 * want_ch) << "largest " << ch.largest;
  EXPECT_GT(enc.h, enc.largest);
  EXPECT_GE(enc.h, 1.2 * enc.largest);
  EXPECT_GE(ch.h, 1.2 * ch.largest);
  EXPECT_EQ(cal.fit[2].largest, 0.0);  // no torque statistic: the threshold as run is kept
  // A lower rate puts the threshold further out, by ln(10) × β.
  FdiCalibrationOptions rare = o;
  rare.rate_per_hour = 0.001;
  const FdiCalibration cal2 = calibrate_fdi(d, rare);
  EXPECT_NEAR(cal2.fit[0].h_fit - enc.h_fit, std::log(10.0) * enc.beta, 1e-9);
  // The YAML block is a scenario's fdi: section with these thresholds and the drifts as run.
  const std::string yaml = fdi_calibration_yaml(cal, o);
  EXPECT_NE(yaml.find("# 2000 healthy runs (fault none), 11.11 h simulated (20 s each)"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("NOTE: the runs had fdi.act: true"), std::string::npos) << yaml;
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n" + yaml, "calibrated.yaml", ".");
  EXPECT_TRUE(s.simulation.fdi.enabled);
  EXPECT_DOUBLE_EQ(s.simulation.fdi.encoder.threshold, enc.h);
  EXPECT_DOUBLE_EQ(s.simulation.fdi.chamber.threshold, ch.h);
  EXPECT_DOUBLE_EQ(s.simulation.fdi.torque.threshold, cal.threshold_before[2]);
  EXPECT_DOUBLE_EQ(s.simulation.fdi.encoder.drift, cal.drift[0]);
  fs::remove_all(d);
}

TEST(FdiCalibrate, FewRunsGiveTheMarginOverTheLargestPeak) {
  FdiCalibrationOptions o;
  const TailFit f = fit_threshold({3.0, 5.0, 4.0}, 1e-5, o);
  EXPECT_EQ(f.exceedances, 0u);
  EXPECT_DOUBLE_EQ(f.largest, 5.0);
  EXPECT_DOUBLE_EQ(f.h, 6.0);  // 1.2 × 5
  // A tail so light that the fit falls below the largest peak: the margin decides.
  std::vector<double> peaks(100, 1.0);
  peaks.back() = 50.0;
  const TailFit g = fit_threshold(peaks, 0.05, o);
  EXPECT_DOUBLE_EQ(g.h, 60.0);
}

TEST(FdiCalibrate, BadInputIsNamedWithExit2AndNothingWritten) {
  const fs::path d = scratch("bad");
  FdiCalibrationOptions o;
  const auto refused = [&](const fs::path& dir, const std::string& says) {
    try {
      (void)calibrate_fdi(dir, o);
      ADD_FAILURE() << "accepted " << dir;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << says << " in " << e.what();
    }
  };
  refused(d / "nothing", "not a campaign result (no such folder)");
  fs::create_directories(d / "empty");
  refused(d / "empty", "not a campaign result (no campaign.json)");
  // A campaign without the diagnosis's columns.
  fs::create_directories(d / "plain");
  write_result(d / "plain",
               "name: plain\nscenario: {plant: {type: pam-rig}, simulation: {duration: 3}, metrics: {from: "
               "0.5}}\ncontrollers: [sta]\n",
               {});
  refused(d / "plain", "has no fault-diagnosis columns");
  // Fault runs only, the diagnosis off: its statistics are zero.
  const std::string faulty =
      "name: faulty\nscenario: {plant: {type: pam-rig}, sensors: {noise_std: 2.0e-4, pressure_noise_std: 2000}, "
      "simulation: {duration: 3}, metrics: {from: 0.5}}\n"
      "controllers: [sta]\nfaults: [{type: valve-stuck, values: [7], onset: 1}]\n";
  fs::create_directories(d / "off");
  write_result(d / "off", faulty, {});
  refused(d / "off", "the fault diagnosis was off");
  // With the diagnosis on: no healthy runs.
  fs::create_directories(d / "faulty");
  write_result(d / "faulty", faulty + "set: {fdi.enabled: true}\n", {});
  refused(d / "faulty", "no healthy runs");
  // runs.csv gone: an interrupted campaign.
  fs::create_directories(d / "cut");
  write_result(d / "cut", kHealthy, {});
  fs::remove(d / "cut/runs.csv");
  refused(d / "cut", "an interrupted campaign");
  // From the tool: exit 2, the message, no -o file.
  const auto r = pamctl::testing::shell(std::string(PAMCTL_CLI) + " fdi calibrate " + (d / "faulty").string() + " -o " +
                                        (d / "fdi.yaml").string() + " 2>&1");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("no healthy runs"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "fdi.yaml"));
  const auto rate =
      pamctl::testing::shell(std::string(PAMCTL_CLI) + " fdi calibrate " + (d / "faulty").string() + " --rate -1 2>&1");
  EXPECT_EQ(rate.rc, 2) << rate.out;
  EXPECT_NE(rate.out.find("--rate"), std::string::npos) << rate.out;
  fs::remove_all(d);
}

TEST(FdiCalibrate, TheToolWritesTheBlockFromARealCampaign) {
  // Two healthy rig runs with the diagnosis watching (act: false), run by the tool.
  const fs::path d = scratch("tool");
  std::ofstream(d / "h.yaml")
      << "name: h\nscenario: {plant: {type: pam-rig}, sensors: {noise_std: 2.0e-4, pressure_noise_std: 2000}, "
         "simulation: {duration: 3}, metrics: {from: 0.5}}\n"
         "controllers: [sta]\nsamples: 2\nset: {fdi.enabled: true, fdi.act: false}\n"
         "faults: [{type: none}]\n";
  const std::string cli = PAMCTL_CLI;
  const auto run = pamctl::testing::shell(cli + " campaign " + (d / "h.yaml").string() +
                                          " --no-plots --no-worst -q -o " + (d / "out").string() + " 2>&1");
  ASSERT_EQ(run.rc, 0) << run.out;
  const auto cal = pamctl::testing::shell(cli + " fdi calibrate " + (d / "out").string() + " -o " +
                                          (d / "fdi.yaml").string() + " 2>&1");
  ASSERT_EQ(cal.rc, 0) << cal.out;
  EXPECT_NE(cal.out.find("2 healthy runs"), std::string::npos) << cal.out;
  const std::string yaml = pamctl::test::slurp(d / "fdi.yaml");
  EXPECT_NE(yaml.find("too few runs to fit a tail"), std::string::npos) << yaml;
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n" + yaml, "fdi.yaml", ".");
  EXPECT_TRUE(s.simulation.fdi.enabled);
  // Again without --force: the file is kept.
  const auto again = pamctl::testing::shell(cli + " fdi calibrate " + (d / "out").string() + " -o " +
                                            (d / "fdi.yaml").string() + " 2>&1");
  EXPECT_EQ(again.rc, 2) << again.out;
  EXPECT_NE(again.out.find("--force"), std::string::npos) << again.out;
  fs::remove_all(d);
}
