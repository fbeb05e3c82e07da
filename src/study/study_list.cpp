/// @file study_list.cpp
/// Which runs make up the reproduction: the study controllers (one Table 2 row each, run on
/// every study reference), the paper-literal run and the configurations the report lists.
/// Adding a controller to Table 2 is one entry in study_controllers(): it runs on both
/// references, gets its rows in both tables and table2.csv, and its curve in the overlays.

#include <yaml-cpp/yaml.h>

#include "pamctl/study/reproduce.hpp"
#include "reproduce_parts.hpp"

namespace pamctl {

namespace {
/// A built-in reference whose description names the run's controller (the built-in paper-steps
/// says "SMC on ...", which every study run's config.yaml repeated); the rest as built in.
Scenario described(const std::string& reference, const std::string& who) {
  const Scenario s = builtin_scenario(reference);
  YAML::Node root = YAML::Load(s.effective_yaml);
  const std::string what = reference == "paper-steps"
                               ? "the paper's filtered step sequence (Table 2, Figures 4-12)"
                               : "end-effector ellipse of Figure 13, two laps, starting on the path";
  root["description"] = who + " on " + what;
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  return parse_scenario(e.c_str(), s.source, s.base_dir, s.name);
}
}  // namespace

std::vector<StudyController> study_controllers() {
  return {
      {"smc", "{type: smc}", "paper eq 19 (Φ = 0.05)"},
      {"eafsmc", "{type: eafsmc}", "paper eq 26-31, errata E3/E4, G1, tuned"},
      {"eafsmc-printed-gains", "{type: eafsmc, parameter_set: paper-corrected}",
       "paper eq 26-31 with printed gains, errata E3/E4, G1"},
      {"fsmc", "{type: fsmc}", "reconstruction (static FSMC, s-ṡ inputs)"},
      {"sofsmc", "{type: sofsmc}", "reconstruction (self-organising FSMC)"},
      {"asofsmc", "{type: asofsmc}", "reconstruction of Chang [27] (s-ṡ inputs)"},
      {"asofsmc-all", "{type: asofsmc, input_set: e-de-all}",
       "reconstruction of Chang [27] (e, ė of all joints: Table 2's m k²ᵐ)"},
      {"fcmac-smc", "{type: fcmac-smc}", "reconstruction of Shi & Shen [28] (fuzzy CMAC + SMC)"},
      {"pid", "{type: pid}", "baseline"},
      {"ctc", "{type: ctc}", "baseline (computed torque, p̂1 = 1.5, p̂2 = 3)"},
      {"sta", "{type: sta}", "not in the paper: Levant's super-twisting SMC (gains from a sweep on paper-steps)"},
  };
}

Scenario study_scenario(const std::string& reference, const StudyController& sc) {
  return with_controller_section(described(reference, sc.label + " (" + sc.source + ")"), sc.controller);
}

namespace reproduce_detail {

std::vector<std::string> study_references() { return {"paper-steps", "paper-ellipse"}; }

Scenario literal_scenario() {
  Scenario lit = described(
      "paper-steps",
      "the paper-literal EAFSMC (printed eq 31 and gains)");  // the printed law, expected to diverge (one more run)
  lit.name = "paper-eafsmc-literal";
  return with_controller_section(lit, "{type: eafsmc, parameter_set: paper-literal}");
}

std::string literal_run_label() { return "eafsmc-paper-literal"; }

std::vector<ShownConfig> report_configs() {
  return {{"paper-steps (SMC)", "paper-steps", "smc"},
          {"paper-steps (EAFSMC)", "paper-steps", "eafsmc"},
          {"paper-ellipse (ASOFSMC)", "paper-ellipse", "asofsmc"}};
}

}  // namespace reproduce_detail
}  // namespace pamctl
