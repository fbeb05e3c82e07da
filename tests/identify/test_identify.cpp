// pamctl identify (identify/identify.hpp, docs/identification.md): recovery of known parameters
// from synthetic logs of the rig model (excited by the excitation source, with the rig's encoder
// quantisation and angle noise, and 2 kPa noise on the logged pressures), the report of a parameter
// the data cannot identify, held-out prediction against the default model, rejected bad logs, and
// the command's output folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/identify/identify.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/process.hpp"

using namespace pamctl;
using namespace pamctl::identify;
namespace fs = std::filesystem;

namespace {

// The "true" rig differs from the default in force_scale (0.8 vs 1), viscous friction (0.25 vs 0.1)
// and valve conductance (2.0e-8 vs 2.75e-8).
const std::string kTrueRig =
    "plant: {type: pam-rig, initial_q: [0, 0], muscle: {force_scale: 0.8}, friction: {viscous: 0.25}, "
    "valve: {sonic_conductance: 2.0e-8}}\n";

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("pamctl_identify_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

/// Simulates the true rig under an excitation for `duration` s, writes its log.csv and returns the path.
fs::path synthetic_log(const std::string& name, const std::string& excitation, double duration, int seed) {
  const std::string yaml = "name: " + name + "\n" + kTrueRig +
                           "reference: {type: sinusoid, offset: [0, 0], amplitude: [0, 0]}\n"
                           "sensors: {pressure: false, noise_std: 5.0e-4, noise_seed: " +
                           std::to_string(seed) + "}\ncontroller: {type: excitation, drive: volts, " + excitation +
                           "}\nsimulation: {duration: " + std::to_string(duration) + "}\n";
  const Scenario s = parse_scenario(yaml, name + ".yaml");
  auto p = make_plant(s);
  auto r = make_reference(s);
  auto c = make_controller(s);
  const SimulationResult res = simulate(*p, *r, *c, s.simulation);
  EXPECT_FALSE(res.aborted) << res.abort_reason;
  const fs::path f = temp_dir() / (name + ".csv");
  res.log.write_csv(f);
  return f;
}

/// The encoder reading (meas.q, quantised and noisy) as the angle, the true pressures plus 2 kPa noise.
RunLog read_noisy(const fs::path& f, bool pressures, int seed) {
  ColumnMap m;
  m.q = {"meas.q{j}"};
  m.use_pressures = pressures;
  RunLog l = read_run_log(f.string(), m);
  std::mt19937_64 g(static_cast<std::uint64_t>(seed));
  std::normal_distribution<double> n(0.0, 2000.0);
  for (auto* v : {&l.pag, &l.pan})
    for (auto& col : *v)
      for (auto& x : col) x += n(g);
  return l;
}

const fs::path& train_log() {
  static const fs::path f =
      synthetic_log("train", "signal: multisine, amplitude: [0.3, 0.3], f_min: 0.5, f_max: 4", 10.0, 3);
  return f;
}
const fs::path& test_log() {
  static const fs::path f =
      synthetic_log("test", "signal: chirp, amplitude: [0.3, 0.3], f_min: 0.5, f_max: 3, sweep: 8", 8.0, 5);
  return f;
}

const ParameterResult& param(const IdentifyResult& r, const std::string& name) {
  for (const auto& p : r.parameters)
    if (p.spec.name == name) return p;
  throw std::runtime_error("no parameter " + name);
}

std::string message_of(const std::string& csv, const ColumnMap& m = {}) {
  try {
    (void)parse_run_log(csv, m, "bad.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

// Stated tolerances: force_scale and the valve conductance within 5 %, the viscous coefficient
// within 20 % (its effect on the angles is the smallest); each with a finite, positive standard
// error (which is far smaller than the error: see docs/identification.md, "What the standard
// errors mean").
TEST(Identify, RecoversKnownParametersFromNoisySyntheticLogs) {
  const IdentifyConfig cfg = parse_identify_config(
      "segment: 2\nparameters:\n"
      "  muscle.force_scale: {min: 0.5, max: 1.5}\n"
      "  friction.viscous: {min: 0.0, max: 1.0}\n"
      "  valve.sonic_conductance: {min: 1.0e-8, max: 6.0e-8}\n",
      "p.yaml");
  const RunLog train = read_noisy(train_log(), true, 11), test = read_noisy(test_log(), true, 12);
  const IdentifyResult r = identify::identify({train}, cfg, {test});
  EXPECT_TRUE(r.usable) << r.termination;
  EXPECT_EQ(r.covariance, "ok");
  const struct {
    const char* name;
    double truth, tol;
  } expected[] = {
      {"muscle.force_scale", 0.8, 0.05}, {"friction.viscous", 0.25, 0.20}, {"valve.sonic_conductance", 2.0e-8, 0.05}};
  for (const auto& e : expected) {
    const auto& p = param(r, e.name);
    std::printf("[ measured ] %s: estimate %.6g (truth %.6g, initial %.6g), std error %.3g, %s\n", e.name, p.estimate,
                e.truth, p.spec.initial, p.std_error, p.note.c_str());
    EXPECT_TRUE(p.identifiable) << e.name << ": " << p.note;
    EXPECT_NEAR(p.estimate, e.truth, e.tol * e.truth) << e.name;
    EXPECT_TRUE(std::isfinite(p.std_error) && p.std_error > 0.0) << e.name;
  }
  // Held-out prediction: the identified model beats the default one on every joint.
  ASSERT_EQ(r.held_out.size(), 1u);
  for (std::size_t j = 0; j < 2; ++j) {
    std::printf("[ measured ] held-out RMSE q%zu: default %.4g rad, identified %.4g rad\n", j + 1,
                r.held_out[0].rmse_initial[j], r.held_out[0].rmse_identified[j]);
    EXPECT_LT(r.held_out[0].rmse_identified[j], 0.5 * r.held_out[0].rmse_initial[j]) << "joint " << j + 1;
  }
  std::printf("[ measured ] %d iterations, %.2f s\n", r.iterations, r.seconds);
}

// Hysteresis switched off in the model: its width has no effect on anything, and identify says so.
TEST(Identify, ReportsAParameterWithoutEffectAsNotIdentifiable) {
  const fs::path base = temp_dir() / "nohyst.yaml";
  std::ofstream(base) << "plant: {type: pam-rig, hysteresis: {enabled: false}}\n";
  const IdentifyConfig cfg = parse_identify_config("base: " + base.string() +
                                                       "\nsegment: 2\nparameters:\n"
                                                       "  muscle.force_scale: {min: 0.5, max: 1.5}\n"
                                                       "  hysteresis.width: {min: 0, max: 60}\n",
                                                   "p.yaml");
  const IdentifyResult r = identify::identify({read_noisy(test_log(), true, 13)}, cfg);
  const auto& w = param(r, "hysteresis.width");
  EXPECT_FALSE(w.identifiable);
  EXPECT_NE(w.note.find("NOT identifiable"), std::string::npos) << w.note;
  EXPECT_NE(identification_markdown(r, cfg).find("**hysteresis.width**: NOT identifiable"), std::string::npos);
  EXPECT_TRUE(param(r, "muscle.force_scale").identifiable) << param(r, "muscle.force_scale").note;
}

// A log that never moves: with both its pressures and angles constant nothing about the friction
// shows, and the relative standard error says so.
TEST(Identify, ReportsAParameterTheDataCannotPinDownAsNotIdentifiable) {
  std::ostringstream csv;
  csv << "t,u1,u2,q1,q2\n";
  for (int k = 0; k < 1500; ++k) csv << k * 1e-3 << ",5,5,0,0\n";
  const IdentifyConfig cfg = parse_identify_config(
      "segment: 1.5\ninitial_pressures: fitted\nparameters:\n  friction.viscous: {min: 0, max: 1}\n", "p.yaml");
  const RunLog l = parse_run_log(csv.str(), ColumnMap{}, "still.csv");
  const IdentifyResult r = identify::identify({l}, cfg);
  const auto& v = param(r, "friction.viscous");
  EXPECT_FALSE(v.identifiable) << v.note;
  EXPECT_NE(v.note.find("NOT identifiable"), std::string::npos) << v.note;
}

TEST(Identify, BadLogsAreRejectedNamingFileLineAndColumn) {
  const std::string ok = "t,u1,u2,q1,q2\n0,5,5,0,0\n0.001,5,5,0,0\n";
  EXPECT_EQ(message_of(ok), "(accepted)");
  EXPECT_NE(message_of("t,u1,u2,q1\n0,5,5,0\n0.001,5,5,0\n").find("bad.csv:1: no column 'q2' (joint angle q2)"),
            std::string::npos)
      << message_of("t,u1,u2,q1\n0,5,5,0\n");
  EXPECT_NE(message_of("time,u1,q1\n0,5,0\n1,5,0\n").find("no column 't' (time)"), std::string::npos);
  const std::string nonmono = message_of("t,u1,u2,q1,q2\n0,5,5,0,0\n0.002,5,5,0,0\n0.001,5,5,0,0\n");
  EXPECT_NE(nonmono.find("bad.csv:4: column 't' (column 1): time 0.001 does not increase"), std::string::npos)
      << nonmono;
  const std::string same = message_of("t,u1,u2,q1,q2\n0,5,5,0,0\n0,5,5,0,0\n");
  EXPECT_NE(same.find("bad.csv:3: column 't'"), std::string::npos) << same;
  const std::string nan = message_of("t,u1,u2,q1,q2\n0,5,5,0,0\n0.001,5,5,nan,0\n");
  EXPECT_NE(nan.find("bad.csv:3: column 'q1' (column 4): nan (not a finite number)"), std::string::npos) << nan;
  const std::string text = message_of("t,u1,u2,q1,q2\n0,5,5,0,0\n0.001,5,abc,0,0\n");
  EXPECT_NE(text.find("bad.csv:3: column 'u2' (column 3): 'abc' is not a number"), std::string::npos) << text;
  const std::string fields = message_of("t,u1,u2,q1,q2\n0,5,5,0,0\n0.001,5,5,0\n");
  EXPECT_NE(fields.find("bad.csv:3: expected 5 fields"), std::string::npos) << fields;
  // An unmapped column may hold anything (meas.* NaN is a valid record).
  EXPECT_EQ(message_of("t,u1,u2,q1,q2,meas.q1\n0,5,5,0,0,nan\n0.001,5,5,0,0,x\n"), "(accepted)");
  // A map that names pressures requires them.
  ColumnMap m = parse_column_map("p_ag: pag{j}\np_an: pan{j}\npressure_unit: bar\n", "map.yaml");
  EXPECT_NE(message_of(ok, m).find("no column 'pag1'"), std::string::npos) << message_of(ok, m);
  const RunLog l = parse_run_log("t,u1,q1,pag1,pan1\n0,5,0,2,2\n1,5,0,2,2\n", m, "bar.csv");
  EXPECT_DOUBLE_EQ(l.pag[0][0], 2e5);
  // Limits, checked before what they bound is stored: the line length, the field count, numbers
  // that leave the range of a double in a unit conversion.
  EXPECT_EQ(message_of("t,u1,q1\n" + std::string(kMaxLogLineChars + 1, '1')),
            "bad.csv:2: line longer than 1 MiB (a log line holds at most 4096 fields of a number each): not a CSV log");
  std::string wide = "t,u1,q1";
  for (std::size_t c = 3; c < kMaxLogColumns + 1; ++c) wide += ",c" + std::to_string(c);
  EXPECT_EQ(message_of(wide + "\n"), "bad.csv:1: the header has 4097 fields, more than the 4096 a log may have");
  EXPECT_EQ(message_of("t,u1,q1\n0,5,0\n" + std::string(100000, ',') + "\n"),
            "bad.csv:3: expected 3 fields like the header (line 1), found 100001");
  EXPECT_EQ(message_of(std::string("t,u1,q1\n0,5,\0\n", 15)), "bad.csv:2: not a text file (contains NUL bytes)");
  EXPECT_EQ(message_of("t,u1,q1\n0,5,0\n1,5,-1e309\n"),
            "bad.csv:3: column 'q1' (column 3): '-1e309' is out of the range of a double");
  EXPECT_EQ(message_of("t,u1,q1,pag1,pan1\n0,5,0,2,2\n1,5,0,1e304,2\n", m),
            "bad.csv:3: column 'pag1' (column 4): 1e304 is out of range after the unit conversion");
  // Column-map errors name the file and key.
  try {
    (void)parse_column_map("time: t\nangles: q{j}\n", "map.yaml");
    ADD_FAILURE() << "accepted an unknown key";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map.yaml:2"), std::string::npos) << e.what();
  }
}

// The command: a bad log writes nothing and exits 2; a good run writes rig.yaml (a plant section
// a scenario reads back with the identified value), identification.json and .md.
TEST(Identify, CommandWritesAResultOrNothing) {
  const fs::path d = temp_dir();
  std::ofstream(d / "p.yaml") << "segment: 2\nparameters:\n  muscle.force_scale: {min: 0.5, max: 1.5}\n";
  std::ofstream(d / "bad.csv") << "t,u1,u2,q1,q2\n0,5,5,0,0\n0.001,5,5,NaN,0\n";
  const std::string cli = std::string(PAMCTL_CLI) + " identify ";
  fs::remove_all(d / "out-bad");
  const auto bad = pamctl::testing::shell(cli + (d / "bad.csv").string() + " --params " + (d / "p.yaml").string() +
                                          " -o " + (d / "out-bad").string() + " 2>&1");
  EXPECT_EQ(bad.rc, 2) << bad.out;
  EXPECT_NE(bad.out.find("pamctl: error: " + (d / "bad.csv").string() + ":3: column 'q1'"), std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(d / "out-bad"));
  fs::remove_all(d / "out");
  const auto good = pamctl::testing::shell(cli + test_log().string() + " --split 0.25 --no-plots --params " +
                                           (d / "p.yaml").string() + " -o " + (d / "out").string() + " 2>&1");
  ASSERT_EQ(good.rc, 0) << good.out;
  for (const char* f : {"rig.yaml", "identification.json", "identification.md", "fit_train1.csv"})
    EXPECT_TRUE(fs::exists(d / "out" / f)) << f;
  // --no-plots: identification.md links only what is in the folder (no figure was drawn).
  {
    std::ifstream md_in(d / "out" / "identification.md");
    std::stringstream md;
    md << md_in.rdbuf();
    EXPECT_EQ(md.str().find(".png"), std::string::npos) << md.str();
    EXPECT_NE(md.str().find("Not drawn (--no-plots); the curves (logged, default and identified angles per joint) are "
                            "in [fit_train1.csv](fit_train1.csv), [fit_heldout1.csv](fit_heldout1.csv)."),
              std::string::npos)
        << md.str();
    for (const auto& e : fs::directory_iterator(d / "out")) EXPECT_NE(e.path().extension(), ".png") << e.path();
  }
  std::ifstream in(d / "out" / "rig.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const Scenario s = parse_scenario(ss.str(), "rig.yaml");
  EXPECT_EQ(s.plant.type, "pam-rig");
  // rig.yaml carries the estimate of identification.json exactly (only force_scale is declared
  // here, so it also absorbs the other two differences of the true rig: no check against 0.8).
  std::ifstream js(d / "out" / "identification.json");
  const auto j = nlohmann::json::parse(js);
  ASSERT_EQ(j.at("parameters").size(), 1u);
  EXPECT_EQ(j["parameters"][0]["name"], "muscle.force_scale");
  EXPECT_DOUBLE_EQ(s.plant.rig.joints[0].muscle.force_scale, j["parameters"][0]["estimate"].get<double>());
  EXPECT_NE(s.plant.rig.joints[0].muscle.force_scale, 1.0);
  EXPECT_EQ(j.at("held_out").size(), 1u);
  // A second run into the same folder needs --force.
  const auto again = pamctl::testing::shell(cli + test_log().string() + " --no-plots --params " +
                                            (d / "p.yaml").string() + " -o " + (d / "out").string() + " 2>&1");
  EXPECT_EQ(again.rc, 2) << again.out;
}
