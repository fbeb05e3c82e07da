// Fault campaigns (docs/campaigns.md "Fault campaigns"): the faults: section as a run axis, the
// fault and diagnosis columns of runs.csv read back checked, a small fault campaign end to end
// (a stuck valve found and named, a healthy run's false alarm counted), and bad fault sections
// refused naming the file, line and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "pamctl/error.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/campaign_fdi.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using namespace pamctl;
using pamctl::test::slurp;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-fcamp-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A 3 s rig run: the faults start at 2 s (the envelope is measured over [0.5, 2) s).
const std::string kRig =
    "scenario: {plant: {type: pam-rig}, sensors: {noise_std: 2.0e-4, pressure_noise_std: 2000}, "
    "simulation: {duration: 3}, metrics: {from: 0.5}}\n"
    "set: {fdi.enabled: true}\n";

std::string expect_refused(const std::string& text) {
  try {
    (void)parse_campaign(text, "bad.yaml", ".");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

}  // namespace

TEST(CampaignFaults, TheFaultAxisIndexesRunsAsDocumented) {
  const std::string head = "name: axis\n" + kRig + "controllers: [smc, sta]\nsamples: 3\nseed: 5\n" +
                           "parameters:\n  - {path: sensors.noise_std, uniform: [1.0e-4, 3.0e-4]}\n"
                           "  - {path: plant.payload, grid: [0, 0.2]}\n";
  const Campaign c = parse_campaign(head +
                                        "faults:\n  - {type: none}\n"
                                        "  - {type: valve-stuck, joint: 1, values: [6, 7], onset: {uniform: [1, 2]}}\n"
                                        "  - {type: encoder-slip, joint: 2, values: [0.01], onset: 1.5}\n",
                                    "axis.yaml", ".");
  ASSERT_EQ(c.fault_points(), 4u);
  ASSERT_EQ(c.run_count(), 2u * 4u * 3u * 2u);  // grid × fault points × samples × controllers
  EXPECT_TRUE(c.fdi);
  const Campaign plain = parse_campaign(head, "plain.yaml", ".");
  std::set<std::string> onsets;
  for (std::size_t i = 0; i < c.run_count(); ++i) {
    const CampaignRunId id = campaign_run_id(c, i);
    EXPECT_EQ(id.controller, i % 2);
    EXPECT_EQ(id.sample, (i / 2) % 3);
    EXPECT_EQ(id.fault, (i / 6) % 4);
    EXPECT_EQ(id.grid, i / 24);
    // The draws of sample k are the campaign's without faults (the onsets have streams of their own).
    const std::size_t same = (id.grid * 3 + id.sample) * 2 + id.controller;
    EXPECT_EQ(campaign_settings(c, i), campaign_settings(plain, same));
    const CampaignFaultPoint p = campaign_fault_point(c, i);
    const Scenario sc = campaign_scenario(c, i);
    if (id.fault == 0) {
      EXPECT_EQ(p.type, "none");
      EXPECT_TRUE(sc.simulation.faults.empty());
      continue;
    }
    ASSERT_EQ(sc.simulation.faults.size(), 1u);
    const Fault& f = sc.simulation.faults[0];
    EXPECT_DOUBLE_EQ(f.start, p.onset_s);
    EXPECT_EQ(p.type, id.fault < 3 ? "valve-stuck" : "encoder-slip");
    EXPECT_EQ(p.magnitude, id.fault == 1 ? "6" : id.fault == 2 ? "7" : "0.01");
    EXPECT_DOUBLE_EQ(f.value, std::stod(p.magnitude));
    EXPECT_EQ(f.joint + 1, id.fault < 3 ? 1u : 2u);
    EXPECT_EQ(p.expected, id.fault < 3 ? "valve" : "encoder");
    if (id.fault == 3) {
      EXPECT_EQ(p.onset, "1.5");
      continue;
    }
    EXPECT_GE(p.onset_s, 1.0);
    EXPECT_LE(p.onset_s, 2.0);
    onsets.insert(p.onset);
    // The onset is the sample's: the same for both magnitudes, both controllers and both grid points.
    const std::size_t other = ((1 - id.grid) * 4 + (id.fault == 1 ? 2 : 1)) * 6 + id.sample * 2 + (1 - id.controller);
    EXPECT_EQ(campaign_fault_point(c, other).onset, p.onset);
  }
  EXPECT_EQ(onsets.size(), 3u) << "one onset per sample";
  // Without a faults: section the axis is one point: the order is the old one.
  EXPECT_EQ(plain.fault_points(), 1u);
  EXPECT_EQ(plain.run_count(), 12u);
  EXPECT_EQ(campaign_run_id(plain, 7).grid, 1u);
  EXPECT_EQ(campaign_run_id(plain, 7).fault, 0u);
}

TEST(CampaignFaults, RowsWithDiagnosisColumnsReadBackChecked) {
  const Campaign c = parse_campaign("name: rows\n" + kRig +
                                        "controllers: [sta]\nsamples: 2\nfaults:\n  - {type: none}\n"
                                        "  - {type: valve-stuck, joint: 1, values: [7], onset: {uniform: [1, 2]}}\n",
                                    "rows.yaml", ".");
  const std::string header = campaign_csv_header(c);
  EXPECT_NE(header.find(",sensors.noise_seed,fault,fault_joint,fault_muscle,magnitude,onset,status,"),
            std::string::npos);
  EXPECT_NE(header.find(",saturated_share,fdi_detected,fdi_detection_s,"), std::string::npos) << header;
  const CampaignFaultPoint p = campaign_fault_point(c, 2);  // valve-stuck, sample 0
  ASSERT_EQ(p.type, "valve-stuck");
  CampaignRow r;
  r.index = 2;
  r.controller = "sta";
  for (const auto& kv : campaign_settings(c, 2)) r.values.push_back(kv.second);
  r.fault = p.type;
  r.fault_joint = p.joint;
  r.magnitude = p.magnitude;
  r.onset = p.onset;
  r.status = "safe state";
  r.reason = "fault diagnosis: valve 1";
  r.rmse = r.max_abs_e = r.total_variation = r.energy = {0.1, 0.2};
  r.fdi.detected = true;
  r.fdi.detection_s = p.onset_s + 0.004;
  r.fdi.isolation_s = p.onset_s + 0.007;
  r.fdi.component = "valve";
  r.fdi.joint = 1;
  r.fdi.safe_state_s = r.fdi.isolation_s;
  r.fdi.healthy_s = p.onset_s;
  r.fdi.excursion_rad = 0.0123;
  r.fdi.peak_encoder = 1.5;
  r.fdi.peak_chamber = 31.25;
  r.fdi.peak_torque = 2.0 / 3.0;
  campaign_fdi_derive(p, r.fdi);
  EXPECT_EQ(r.fdi.isolation_correct, 1);
  EXPECT_EQ(r.fdi.false_alarm, 0);
  const std::string line = campaign_csv_row(c, r);
  const CampaignRow back = parse_campaign_row(c, line, "here");
  EXPECT_EQ(campaign_csv_row(c, back), line);
  EXPECT_EQ(back.fdi.peak_torque, r.fdi.peak_torque);  // bit for bit
  EXPECT_EQ(back.fdi.component, "valve");
  EXPECT_TRUE(std::isnan(back.fdi.doubling_s));
  // A detection before the onset is a false alarm, not a detection.
  CampaignFdiResult early = r.fdi;
  early.detection_s = p.onset_s - 0.1;
  campaign_fdi_derive(p, early);
  EXPECT_EQ(early.false_alarm, 1);
  EXPECT_EQ(early.isolation_correct, -1);

  const auto refused = [&](std::string row, const std::string& says) {
    try {
      (void)parse_campaign_row(c, row, "runs.csv:3");
      ADD_FAILURE() << "accepted: " << row;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << says << " in " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("runs.csv:3: ", 0), 0u) << e.what();
    }
  };
  const auto with = [&](const CampaignRow& x) { return campaign_csv_row(c, x); };
  CampaignRow w = r;
  w.magnitude = "8";
  refused(with(w), "(magnitude): run 2 has '7'");
  w = r;
  w.fdi.component = "pump";
  refused(with(w), "fdi_component");
  w = r;
  w.fdi.isolation_correct = 0;  // does not follow from the component named
  refused(with(w), "isolation_correct");
  w = r;
  w.fdi.detected = false;  // a time without a detection
  refused(with(w), "(fdi_detection_s): empty when nothing was detected");
  w = r;
  w.fdi.peak_chamber = -1;
  refused(with(w), "fdi_peak_chamber");
  w = r;
  w.status = "ok";  // a safe-state time without the safe state
  refused(with(w), "safe_state_s");
  w = r;
  w.fdi.joint = 3;
  refused(with(w), "1 to 2");
  w = r;
  w.fdi.doubling_s = p.onset_s - 0.5;
  refused(with(w), "at or after the onset");
  // A healthy run has no excursion; an aborted run no diagnosis.
  CampaignRow h = parse_campaign_row(c, with(r), "x");
  h.index = 0;
  const CampaignFaultPoint hp = campaign_fault_point(c, 0);
  h.values.clear();
  for (const auto& kv : campaign_settings(c, 0)) h.values.push_back(kv.second);
  h.fault = "none";
  h.fault_joint = h.magnitude = h.onset = "";
  h.status = "ok";
  h.fdi = CampaignFdiResult{};
  h.fdi.healthy_s = 3;
  campaign_fdi_derive(hp, h.fdi);
  EXPECT_EQ(campaign_csv_row(c, parse_campaign_row(c, with(h), "x")), with(h));
  h.fdi.excursion_rad = 0.1;
  refused(with(h), "excursion_rad");
  CampaignRow a = r;
  a.status = "aborted";
  a.rmse.clear();
  a.max_abs_e.clear();
  a.total_variation.clear();
  a.energy.clear();
  const std::string aborted = with(a);
  EXPECT_EQ(with(parse_campaign_row(c, aborted, "x")), aborted);
  std::string bad_aborted = aborted;
  bad_aborted += "7";  // the last diagnosis column, filled
  refused(bad_aborted, "has no diagnosis");
}

TEST(CampaignFaults, ExcursionIsBeyondTheEnvelopeThenFromTheSafeState) {
  SignalLog log({"t", "q1", "e1"});
  // |e| ≤ 0.01 before the onset at 2 s; 0.05 at 2.5 s; safe state at 3 s with q = 1, then q drifts to 1.2.
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k;
    const double e = t < 2 ? 0.01 * std::sin(7 * t) : t < 3 ? 0.05 * std::sin(M_PI * (t - 2)) : 0.0;
    const double q = t < 3 ? 1.0 : 1.0 + 0.2 * (t - 3);
    const std::array<double, 3> row{t, q, e};
    log.append(row);
  }
  const FaultExcursion x = fault_excursion(log, 1, 2.0, 3.0);
  EXPECT_NEAR(x.excursion, 0.2, 1e-9);  // after the safe state: 1.2 − 1.0
  const FaultExcursion before = fault_excursion(log, 1, 2.0, 1e300);
  EXPECT_NEAR(before.excursion, 0.04, 1e-3);  // no safe state: 0.05 − E, the envelope E ≈ 0.01
  EXPECT_GT(before.doubling_s, 2.0);
  EXPECT_LT(before.doubling_s, 2.2);  // 0.05 sin(π (t − 2)) > 0.02 from t ≈ 2.13 s
}

TEST(CampaignFaults, ASmallFaultCampaignFindsTheStuckValveAndCountsFalseAlarms) {
  const std::string text = "name: small-faults\n" + kRig +
                           "controllers: [sta]\nsamples: 1\nseed: 3\nfaults:\n  - {type: none}\n"
                           "  - {type: valve-stuck, joint: 1, values: [7], onset: 2}\n";
  const Campaign c = parse_campaign(text, "small.yaml", ".");
  ASSERT_EQ(c.run_count(), 2u);
  const CampaignRow healthy = run_campaign_index(c, 0), stuck = run_campaign_index(c, 1);
  ASSERT_EQ(healthy.status, "ok") << healthy.reason;
  EXPECT_EQ(healthy.fault, "none");
  EXPECT_FALSE(healthy.fdi.detected);
  EXPECT_EQ(healthy.fdi.false_alarm, 0);
  EXPECT_DOUBLE_EQ(healthy.fdi.healthy_s, 3.0);
  EXPECT_GT(healthy.fdi.peak_encoder + healthy.fdi.peak_chamber + healthy.fdi.peak_torque, 0.0);
  ASSERT_EQ(stuck.status, "safe state") << stuck.reason;
  ASSERT_TRUE(stuck.fdi.detected);
  EXPECT_GE(stuck.fdi.detection_s, 2.0);
  EXPECT_LT(stuck.fdi.detection_s, 2.02) << "an abrupt valve fault within 20 ms";
  EXPECT_EQ(stuck.fdi.component, "valve");
  EXPECT_EQ(stuck.fdi.joint, 1u);
  EXPECT_EQ(stuck.fdi.isolation_correct, 1);
  EXPECT_EQ(stuck.fdi.false_alarm, 0);
  EXPECT_GE(stuck.fdi.safe_state_s, stuck.fdi.isolation_s);
  EXPECT_DOUBLE_EQ(stuck.fdi.healthy_s, 2.0);
  EXPECT_GE(stuck.fdi.excursion_rad, 0.0);
  EXPECT_LT(stuck.fdi.excursion_rad, 2.0);

  // Tiny thresholds: the healthy run's first alarm is a false alarm.
  std::string t2 = text;
  t2.replace(t2.find("set: {fdi.enabled: true}"), 24,
             "set: {fdi.enabled: true, fdi.act: false, fdi.encoder_threshold: 0.5, fdi.chamber_threshold: 0.5, "
             "fdi.torque_threshold: 0.5}");
  const Campaign ct = parse_campaign(t2, "tiny.yaml", ".");
  const CampaignRow fa = run_campaign_index(ct, 0);
  ASSERT_EQ(fa.status, "ok") << fa.reason;
  EXPECT_TRUE(fa.fdi.detected);
  EXPECT_EQ(fa.fdi.false_alarm, 1);

  // The whole campaign into a result: the rows read back, the summary's table counts them.
  const fs::path d = scratch("small");
  std::ofstream(d / "small.yaml") << text;
  CampaignOptions o;
  o.out = d / "out";
  o.plots = false;
  o.worst_runs = false;
  const CampaignReport rep = run_campaign(load_campaign(d / "small.yaml"), o, thread_executor(1));
  ASSERT_TRUE(rep.complete);
  const std::string runs = slurp(d / "out/runs.csv");
  EXPECT_NE(runs.find(campaign_csv_row(c, stuck)), std::string::npos) << runs;
  const std::string md = slurp(d / "out/summary.md");
  EXPECT_NE(md.find("## Fault diagnosis"), std::string::npos);
  EXPECT_NE(md.find("| valve-stuck j1 | 7 | 1 | 1 | 0 | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| all | 1 | 0 |"), std::string::npos) << md;  // one healthy run, no false alarm
  EXPECT_NE(rep.table.find("| valve-stuck j1 | 7 |"), std::string::npos) << rep.table;
  const std::string faults_csv = slurp(d / "out/summary_faults.csv");
  EXPECT_NE(faults_csv.find("\nvalve-stuck,1,,7,all,1,0,1,0,0,"), std::string::npos) << faults_csv;
  EXPECT_NE(faults_csv.find("\nvalve-stuck,1,,7,sta,1,0,1,0,0,"), std::string::npos) << faults_csv;
  EXPECT_NE(slurp(d / "out/summary_false_alarms.csv").find("\nall,1,0,1,0,3,2,0\n"), std::string::npos)
      << slurp(d / "out/summary_false_alarms.csv");
  // As shards merged: the same bytes (the onsets are the run's, not the thread's).
  for (std::size_t k = 0; k < 2; ++k) {
    CampaignOptions so = o;
    so.out = d / ("shard" + std::to_string(k));
    so.shard = k;
    so.shards = 2;
    ASSERT_TRUE(run_campaign(load_campaign(d / "small.yaml"), so, thread_executor(1)).complete);
  }
  CampaignOptions mo = o;
  mo.out = d / "merged";
  (void)merge_campaign({d / "shard0", d / "shard1"}, mo);
  for (const char* f : {"runs.csv", "summary.md", "summary_faults.csv", "summary_false_alarms.csv"})
    EXPECT_EQ(slurp(d / "merged" / f), slurp(d / "out" / f)) << f;
  fs::remove_all(d);
}

TEST(CampaignFaults, OldCampaignsKeepTheirColumns) {
  const Campaign c = parse_campaign(
      "name: old\nscenario: {plant: {type: pam-rig}, simulation: {duration: 3}}\n"
      "controllers: [sta]\n",
      "old.yaml", ".");
  EXPECT_FALSE(c.fdi);
  EXPECT_EQ(campaign_csv_header(c).find("fault"), std::string::npos);
  // The diagnosis on in the base alone gives the columns (every run healthy: fault none).
  const Campaign on = parse_campaign(
      "name: on\nscenario: {plant: {type: pam-rig}, simulation: {duration: 3}, "
      "fdi: {enabled: true}}\ncontrollers: [sta]\n",
      "on.yaml", ".");
  EXPECT_TRUE(on.fdi);
  EXPECT_EQ(campaign_fault_point(on, 0).type, "none");
  // ... and a base with faults of its own is "base", not healthy.
  const Campaign own = parse_campaign(
      "name: own\nscenario: {plant: {type: pam-rig}, simulation: {duration: 3}, "
      "fdi: {enabled: true}, faults: [{type: supply-loss, start: 1}]}\ncontrollers: [sta]\n",
      "own.yaml", ".");
  EXPECT_EQ(campaign_fault_point(own, 0).type, "base");
}

TEST(CampaignFaults, BadFaultSectionsAreRefusedNamingTheKey) {
  const std::string head = "name: bad\n" + kRig + "controllers: [sta]\nfaults:\n";
  struct Case {
    std::string body;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases{
      {"  - {type: valve-jam, values: [7], onset: 1}\n", {"bad.yaml:6:", "faults[0].type", "valve-stuck", "none"}},
      {"  - {type: valve-stuck, joint: 3, values: [7], onset: 1}\n", {"bad.yaml:6:", "faults[0].joint"}},
      {"  - {type: valve-stuck, muscle: agonist, values: [7], onset: 1}\n", {"faults[0].muscle", "muscle-leak"}},
      {"  - {type: muscle-burst, ramp: 1, onset: 1}\n", {"faults[0].ramp", "muscle-leak"}},
      {"  - {type: muscle-leak, muscle: middle, values: [1.0e-9], onset: 1}\n", {"faults[0].muscle", "antagonist"}},
      {"  - {type: valve-stuck, values: [seven], onset: 1}\n", {"faults[0].values", "numbers"}},
      {"  - {type: valve-stuck, values: 7, onset: 1}\n", {"faults[0].values", "a list"}},
      {"  - {type: valve-stuck, values: [7]}\n", {"faults[0].onset", "required", "uniform"}},
      {"  - {type: valve-stuck, values: [7], onset: {grid: [1, 2]}}\n", {"faults[0].onset", "not swept"}},
      {"  - {type: valve-stuck, values: [7], onset: {uniform: [0.2, 1]}}\n", {"faults[0].onset", "at least 0.5 s"}},
      {"  - {type: valve-stuck, values: [7], onset: {uniform: [1, 4]}}\n",
       {"faults[0].onset", "before the end of the run", "simulation.duration = 3"}},
      {"  - {type: valve-stuck, values: [7], onset: {normal: {mean: 2, std: 0.1}}}\n", {"faults[0].onset", "give min"}},
      {"  - {type: valve-stuck, onset: 1}\n",
       {"bad.yaml:6:", "faults[0]", "valve-stuck", "default magnitude", "refused by the scenario", "value"}},
      {"  - {type: valve-blockage, values: [1.5], onset: 1}\n", {"faults[0]", "the magnitude 1.5", "valve-blockage"}},
      {"  - {type: none, joint: 1}\n", {"unknown key 'faults[0].joint'", "allowed here: type"}},
      {"  - 3\n", {"bad.yaml:6:", "faults[0]", "mapping"}},
      {"  []\n", {"faults", "non-empty list"}},
  };
  for (const auto& k : cases) {
    const std::string msg = expect_refused(head + k.body);
    for (const auto& s : k.says) EXPECT_NE(msg.find(s), std::string::npos) << s << " in " << msg;
  }
  // A base with faults of its own: a healthy case could not remove them.
  const std::string own = expect_refused(
      "name: bad\nscenario: {plant: {type: pam-rig}, simulation: {duration: 3}, faults: [{type: supply-loss, start: "
      "1}]}\ncontrollers: [sta]\nfaults: [{type: none}]\n");
  EXPECT_NE(own.find("faults of its own"), std::string::npos) << own;
  // A rig-only fault on the two-link arm: the scenario reader names it.
  const std::string arm =
      expect_refused("name: bad\nbase: paper-steps\ncontrollers: [smc]\nfaults:\n  - {type: muscle-burst, onset: 1}\n");
  EXPECT_NE(arm.find("needs plant type pam-rig"), std::string::npos) << arm;
}

TEST(CampaignFaults, TheShippedFaultCampaignsRead) {
  const fs::path dir = fs::path(PAMCTL_SOURCE_DIR) / "scenarios/campaigns";
  const Campaign small = load_campaign(dir / "faults-small.yaml");
  EXPECT_EQ(small.fault_points(), 12u);
  EXPECT_EQ(small.run_count(), 12u * 3u * 8u);
  const Campaign big = load_campaign(dir / "faults.yaml");
  EXPECT_EQ(big.fault_points(), 1u + 2u + 9u * 3u);
  std::set<std::string> kinds;
  for (const auto& f : big.faults) kinds.insert(f.type);
  EXPECT_EQ(kinds.size(), 12u);  // 11 rig fault kinds and none
  // The healthy campaign for the calibration: rig-robustness's runs and draws, the diagnosis watching.
  const Campaign rig = load_campaign(dir / "rig-robustness.yaml"), fdi = load_campaign(dir / "rig-robustness-fdi.yaml");
  ASSERT_EQ(fdi.run_count(), rig.run_count());
  EXPECT_TRUE(fdi.fdi);
  EXPECT_FALSE(rig.fdi);
  for (std::size_t i = 0; i < rig.run_count(); i += 97) EXPECT_EQ(campaign_settings(fdi, i), campaign_settings(rig, i));
  const Scenario s = campaign_scenario(fdi, 0);
  EXPECT_TRUE(s.simulation.fdi.enabled);
  EXPECT_FALSE(s.simulation.fdi.act);
}
