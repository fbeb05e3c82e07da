// The live scope's residual panel, server side (issue 34 item 7): /meta carries the fault
// diagnosis' CUSUM thresholds per fdi.g_* column and the component names in fdi::Component's
// order, from the run's FdiConfig (live) or metrics.json's (timing.json's for `pamctl rt`) "fdi"
// block (offline); without the diagnosis, or without fdi.g_* columns, /meta has no "fdi".
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/fdi/isolation.hpp"
#include "pamctl/live/fdi_meta.hpp"
#include "pamctl/live/run_files.hpp"
#include "pamctl/live/scope.hpp"

// After Eigen (through the fdi headers): httplib pulls in <resolv.h>, whose `_res` macro breaks
// Eigen's product kernels when it comes first.
#include <httplib.h>

using namespace pamctl;
using namespace pamctl::live;
using nlohmann::json;

namespace {

Scope::Meta rig_meta(bool pressures) {
  Scope::Meta m;
  m.scenario = "fdi-scope";
  m.controller = "eafsmc";
  m.dof = 2;
  m.period = 0.001;
  m.signals = {"t", "q1", "q2", "u1", "u2"};
  for (const std::string& c : fdi::FaultDiagnoser::signal_names(2, pressures)) m.signals.push_back(c);
  return m;
}

Scope::Options any_port() {
  Scope::Options o;
  o.port = 0;
  return o;
}

json meta_of(const Scope& scope) {
  httplib::Client cli("127.0.0.1", scope.port());
  auto res = cli.Get("/meta");
  EXPECT_TRUE(res);
  return res ? json::parse(res->body) : json();
}

}  // namespace

TEST(LiveFdi, ColumnThresholdsFollowTheResidualKinds) {
  const ScopeFdi f{true, 8.0, 12.0, 40.0};
  const auto with = fdi_column_thresholds(f, rig_meta(true).signals);
  EXPECT_EQ(with.size(), 8u);  // g_q, g_ag, g_an, g_tau per joint; not the residuals, alarm, joint
  EXPECT_DOUBLE_EQ(with.at("fdi.g_q1"), 8.0);
  EXPECT_DOUBLE_EQ(with.at("fdi.g_ag2"), 12.0);
  EXPECT_DOUBLE_EQ(with.at("fdi.g_an1"), 12.0);
  EXPECT_DOUBLE_EQ(with.at("fdi.g_tau2"), 40.0);
  EXPECT_EQ(with.count("fdi.nu_ag1"), 0u);
  EXPECT_EQ(with.count("fdi.alarm"), 0u);
  const auto without = fdi_column_thresholds(f, rig_meta(false).signals);  // no pressures sensed
  EXPECT_EQ(without.size(), 4u);
  EXPECT_EQ(without.count("fdi.g_ag1"), 0u);
  EXPECT_TRUE(fdi_column_thresholds(ScopeFdi{false, 8.0, 12.0, 40.0}, rig_meta(true).signals).empty());
  EXPECT_TRUE(fdi_column_thresholds(f, {"t", "q1", "fdi.g_qx", "fdi.g_tau"}).empty());  // not indexed
}

TEST(LiveFdi, MetaCarriesTheRunsThresholdsAndTheComponentNames) {
  fdi::FdiConfig c;
  c.enabled = true;
  c.encoder.threshold = 9.5;
  c.chamber.threshold = 14.0;
  c.torque.threshold = 33.0;
  Scope::Meta m = rig_meta(true);
  m.fdi = scope_fdi(c);
  Scope scope(m, any_port());
  const json j = meta_of(scope);
  ASSERT_TRUE(j.contains("fdi"));
  EXPECT_EQ(j["fdi"]["threshold"]["encoder"], 9.5);
  EXPECT_EQ(j["fdi"]["threshold"]["chamber"], 14.0);
  EXPECT_EQ(j["fdi"]["threshold"]["torque"], 33.0);
  EXPECT_EQ(j["fdi"]["columns"]["fdi.g_q2"], 9.5);
  EXPECT_EQ(j["fdi"]["columns"]["fdi.g_an2"], 14.0);
  EXPECT_EQ(j["fdi"]["columns"]["fdi.g_tau1"], 33.0);
  const auto names = j["fdi"]["components"].get<std::vector<std::string>>();
  ASSERT_EQ(names.size(), 7u);
  for (int k = 0; k < 7; ++k) EXPECT_EQ(names[k], fdi::to_string(static_cast<fdi::Component>(k)));
  EXPECT_EQ(names[static_cast<int>(fdi::Component::Valve)], "valve");
}

TEST(LiveFdi, NoDiagnosisNoFdiInMeta) {
  Scope::Meta off = rig_meta(true);
  off.fdi = scope_fdi(fdi::FdiConfig{});  // the default: disabled
  Scope a(off, any_port());
  EXPECT_FALSE(meta_of(a).contains("fdi"));
  Scope::Meta no_columns = rig_meta(true);
  no_columns.signals = {"t", "q1", "u1"};
  no_columns.fdi = {true, 8.0, 12.0, 40.0};
  Scope b(no_columns, any_port());
  EXPECT_FALSE(meta_of(b).contains("fdi"));
}

TEST(LiveFdi, OfflineTakesTheThresholdsFromMetricsJson) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-test-live-fdi";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto csv = dir / "log.csv";
  {
    std::ofstream out(csv);
    out << "t,q1,fdi.r_tau1,fdi.nu_q1,fdi.g_q1,fdi.g_tau1,fdi.alarm,fdi.joint\n0,0,0,0,0,0,0,0\n";
  }
  std::ofstream(dir / "metrics.json")
      << R"({"fdi":{"detected":false,"threshold":{"encoder":8,"chamber":12,"torque":40}}})";
  ScopeMeta m = read_run_meta(csv, {});
  EXPECT_TRUE(m.fdi.enabled);
  EXPECT_DOUBLE_EQ(m.fdi.chamber_threshold, 12.0);
  {
    Scope scope(csv, m, any_port());
    const json j = meta_of(scope);
    EXPECT_EQ(j["fdi"]["columns"]["fdi.g_q1"], 8.0);
    EXPECT_EQ(j["fdi"]["columns"]["fdi.g_tau1"], 40.0);
  }
  // a threshold missing, not a number or not positive: no panel (never an error)
  for (const char* bad : {R"({"fdi":{"threshold":{"encoder":8,"chamber":12}}})",
                          R"({"fdi":{"threshold":{"encoder":8,"chamber":"12","torque":40}}})",
                          R"({"fdi":{"threshold":{"encoder":0,"chamber":12,"torque":40}}})", R"({"fdi":[]})"}) {
    std::ofstream(dir / "metrics.json") << bad;
    EXPECT_FALSE(read_run_meta(csv, {}).fdi.enabled) << bad;
  }
  // `pamctl rt` writes the diagnosis into timing.json, not metrics.json
  std::ofstream(dir / "metrics.json") << R"({"scenario":"rt-run"})";
  std::ofstream(dir / "timing.json") << R"({"fdi":{"threshold":{"encoder":7,"chamber":11,"torque":30}}})";
  const ScopeMeta rt = read_run_meta(csv, {});
  EXPECT_TRUE(rt.fdi.enabled);
  EXPECT_DOUBLE_EQ(rt.fdi.encoder_threshold, 7.0);
  EXPECT_DOUBLE_EQ(rt.fdi.torque_threshold, 30.0);
  std::filesystem::remove_all(dir);
}
