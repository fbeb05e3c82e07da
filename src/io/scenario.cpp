#include "pamctl/io/scenario.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/io/result_name.hpp"
#include "sections.hpp"
#include "yaml_file.hpp"

namespace pamctl {

namespace {

// Every key a scenario can hold, for "did you mean" on a key in the wrong section: recorded from
// probe documents that together reach every reader (each plant, reference and controller type).
const KeyCatalogue& scenario_keys() {
  static const KeyCatalogue keys([] {
    std::string each_type;
    for (const auto& t : controller_types()) each_type += (each_type.empty() ? "" : ", ") + t + ": {}";
    std::vector<std::string> docs{
        "plant: {disturbances: [{torque: 1}]}\nfaults: [{type: actuator-stuck, value: 0}]\ncontrollers: {" + each_type +
            "}\nsimulation: {max_log_mib: 2048}\n",
        "plant: {type: pam-rig, supply_schedule: {t: [0], p: [4.0e5]}}\nreference: {type: sinusoid}\n",
        "plant: {type: serial, links: [{length: 1}, {length: 1}]}\ncontroller: {type: pid}\n",
        "reference: {type: ellipse}\n",
        "sensors: {velocity: levant}\n",
        "hardware: {udp: {faults: {loss: 0}}, comedi: {}}\n",
        "sensors: {velocity: kalman}\n",
        "reference: {type: csv, file: probe.csv}\n",
        "controller: {type: eafsmc, mf_grid: [{params: [-1, 1]}, {params: [1, 1]}], mf_single: [{params: [0, 1]}]}\n"};
    for (const auto& t : controller_types()) docs.push_back("controller: {type: " + t + "}\n");
    for (const auto& d : docs) (void)parse_scenario(d, "<key catalogue probe>");
  });
  return keys;
}

// Where each YAML document of the text starts, read with yaml-cpp's event parser rather than
// YAML::LoadAll(): yaml-cpp 0.7 (Debian 12) never returns from LoadAll() on a token no node can
// start with (a ',' outside a flow collection; jbeder/yaml-cpp#1040, found by fuzz/fuzz_scenario):
// every pass yields an empty document at the same place and memory grows without bound. Reads at
// most three documents; one that starts where the previous one did is that stuck token.
std::vector<YAML::Mark> document_starts(const std::string& text, const std::string& source) {
  struct Starts final : YAML::EventHandler {
    std::vector<YAML::Mark> marks;
    void OnDocumentStart(const YAML::Mark& m) override { marks.push_back(m); }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
  } h;
  std::istringstream in(text);
  YAML::Parser parser(in);
  while (h.marks.size() < 3 && parser.HandleNextDocument(h)) {
    const std::size_t k = h.marks.size();
    if (k >= 2 && h.marks[k - 1].pos == h.marks[k - 2].pos) {
      const YAML::Mark& m = h.marks[k - 1];
      const auto at = static_cast<std::size_t>(m.pos);
      throw InputError(source + ":" + std::to_string(m.line + 1) + ": YAML syntax error: unexpected '" +
                       (at < text.size() ? text.substr(at, 1) : std::string("?")) + "'");
    }
  }
  return h.marks;
}

}  // namespace

namespace {

/// The scenario's one YAML document (null for an empty text); a second document is an error at
/// the line of the separator that opens it.
YAML::Node load_one_document(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    const std::vector<YAML::Mark> docs = document_starts(yaml_text, source);
    if (docs.size() > 1) {
      // Line of the separator that opens the second document: the first "---" at a line start,
      // or the second one when the text itself opens with "---".
      std::vector<std::size_t> marks;
      for (std::size_t p = yaml_text.find("---"); p != std::string::npos; p = yaml_text.find("---", p + 3))
        if (p == 0 || yaml_text[p - 1] == '\n') marks.push_back(p);
      const std::size_t at = !marks.empty() && marks[0] == 0 && marks.size() > 1 ? marks[1]
                             : !marks.empty() && marks[0] != 0                   ? marks[0]
                                                                                 : std::string::npos;
      const std::size_t line = at == std::string::npos
                                   ? static_cast<std::size_t>(docs[1].line + 1)
                                   : static_cast<std::size_t>(std::count(
                                         yaml_text.begin(), yaml_text.begin() + static_cast<long>(at), '\n')) +
                                         1;
      throw InputError(source + ":" + std::to_string(line) +
                       ": a second YAML document ('---') is not allowed: a scenario is one document");
    }
    if (!docs.empty()) root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    io::throw_yaml_syntax(source, ex);
  }
  return root;
}

/// `plugins: [FILE, ...]`: plug-in laws (control/plugin_loader.hpp), relative to the scenario's
/// folder, loaded before the controller sections are read (their types are then known); the
/// effective configuration keeps them absolute, so config.yaml runs again from anywhere. Only a
/// scenario that has the key allows it (the others' messages are unchanged).
void read_plugins(ConfigSection& top, const YAML::Node& root, YAML::Node& eff, const std::filesystem::path& base_dir) {
  if (!top.has("plugins")) return;
  top.allow("plugins");
  const YAML::Node list = root["plugins"];
  const std::string expected =
      "a list of plug-in files (shared libraries built with PAMCTL_PLUGIN, e.g. [build/libmylaw.so]), relative to "
      "the scenario's folder";
  if (!list.IsSequence() || list.size() == 0) top.fail("plugins", expected);
  YAML::Node out(YAML::NodeType::Sequence);
  for (const auto& item : list) {
    if (!item.IsScalar() || item.Scalar().empty()) top.fail("plugins", expected);
    std::filesystem::path file = item.Scalar();
    if (file.is_relative()) file = base_dir / file;
    file = std::filesystem::absolute(file).lexically_normal();
    try {
      out.push_back(load_plugin(file, "").file.string());  // canonical: one name per library
    } catch (const InputError& e) {
      top.fail("plugins", e.what());
    }
  }
  eff["plugins"] = out;
}

/// The plug-ins whose types the scenario uses (controller.type, controllers:) but that came from
/// the command line (--plugin) join `plugins:` in the effective configuration: config.yaml
/// says where each law came from and runs again without the flag. Nothing for built-in types.
void record_plugins(const Scenario& s, YAML::Node& eff) {
  std::vector<std::string> files;
  const YAML::Node& given_list = eff;  // const: a lookup adds no key
  if (given_list["plugins"])
    for (const auto& f : given_list["plugins"]) files.push_back(f.Scalar());
  const std::size_t given = files.size();
  const auto add = [&](const std::string& type) {
    const std::filesystem::path f = plugin_of(type);
    if (!f.empty() && std::find(files.begin(), files.end(), f.string()) == files.end()) files.push_back(f.string());
  };
  add(s.controller.type);
  for (const auto& [type, c] : s.controllers) add(type);
  if (files.size() == given) return;
  YAML::Node out(YAML::NodeType::Sequence);
  for (const auto& f : files) out.push_back(f);
  eff["plugins"] = out;
}

/// The rig's sensing and actuation (SPEC §1): 14400-count encoders, 12-bit D/A.
void rig_loop_defaults(SimulationConfig& sim) {
  sim.sensors.encoder_counts = 14400;
  sim.sensors.velocity = VelocitySource::Difference;
  sim.sensors.velocity_cutoff_hz = 20.0;
  sim.sensors.pressure = true;
  sim.supervisor.tracking_limit = 0.75;  // deviation watchdog [rad] (1 s)
  sim.actuator.dac_bits = 12;
  // RK4 h = 1 ms, retaken in up to 10 steps where the stages find a period stiff: within the
  // bound of 200 substeps (docs/pam-accuracy.md "Simulation speed").
  sim.substeps = 1;
  sim.max_substeps = 10;
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& source, const std::filesystem::path& base_dir,
                        const std::string& default_name) {
  YAML::Node root = load_one_document(yaml_text, source);
  Scenario s;
  s.source = source;
  s.base_dir = base_dir;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff, &scenario_keys());
  s.name = top.text("name", default_name);
  if (const std::string bad = result_name_problem(s.name); !bad.empty())
    top.fail("name", bad + " (allowed: " + kResultNameRule + "; the default output folder is results/<name>/)");
  s.description = top.text("description", s.description);
  read_plugins(top, root, eff, base_dir);
  if (top.has("provenance")) {  // where the scenario's values came from (`pamctl tune` writes one): kept as given
    top.allow("provenance");
    if (!root["provenance"].IsMap())
      top.fail("provenance", "a mapping of notes (tool, file, algorithm, seed, …) that the run keeps in config.yaml");
    eff["provenance"] = YAML::Clone(root["provenance"]);
  }
  io::read_plant(top.section("plant"), s.plant);
  const std::size_t n = s.plant.dof();
  const bool rig = s.plant.type == "pam-rig";
  if (n != 2) s.reference.steps.initial.clear();
  for (const auto& t : controller_types()) s.controller_defaults[t] = default_controller_config(t, s.plant.type, n);
  s.controller = s.controller_defaults.at("smc");
  if (rig) rig_loop_defaults(s.simulation);
  io::read_reference(top.section("reference"), s.reference, n, base_dir);
  io::read_controller(top.section("controller"), s.controller, n, s.controller_defaults, s.plant.type, base_dir);
  if (n != 2 && s.reference.type == "ellipse")
    throw InputError(s.source + ": key 'reference.type': ellipse needs the two-link plant");
  top.allow("controllers");
  if (top.has("controllers")) {
    auto cs = top.section("controllers");
    for (const auto& t : controller_types()) {
      cs.allow(t);
      if (cs.has(t))
        io::read_controller(cs.section(t), s.controllers[t], n, s.controller_defaults, s.plant.type, base_dir, t);
    }
    cs.finish();
  }
  const ConfigSection sim = top.section("simulation");
  io::read_simulation(sim, s.simulation);
  io::read_sensors(top.section("sensors"), s.simulation.sensors, rig);
  io::read_actuator(top.section("actuator"), s.simulation.actuator, rig);
  io::read_supervisor(top.section("supervisor"), s.simulation.supervisor, s.simulation.safe_action, rig);
  io::read_fdi(top, s.simulation.fdi, s.simulation.safe_action, rig);
  io::read_faults(top, s.simulation.faults, n, rig, s.simulation.duration);
  io::read_hardware(top, s.hardware);
  io::read_metrics(top.section("metrics"), s.metrics, sim, s.simulation.duration, s.simulation.surface_lambda, n);
  top.finish();
  record_plugins(s, eff);
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << eff;
  s.effective_yaml = std::string(out.c_str()) + "\n";
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  const io::YamlFile yf = io::read_yaml_file(file, "scenario file", kMaxBytes);
  const std::string& text = yf.text;
  if (text.size() > kMaxBytes) throw InputError(file.string() + ": scenario file larger than 16 MiB");
  bool content = false;  // anything but blank lines and comments?
  for (std::size_t p = 0; p < text.size() && !content;) {
    const std::size_t e = std::min(text.find('\n', p), text.size());
    const std::size_t f = text.find_first_not_of(" \t\r", p);
    content = f < e && text[f] != '#';
    p = e + 1;
  }
  if (!content)
    throw InputError(file.string() +
                     ": empty scenario file (only blank lines or comments; run pamctl without a file "
                     "for the built-in default)");
  std::string stem = file.stem().string();
  if (!result_name_problem(stem).empty()) stem = "scenario";
  return parse_scenario(text, yf.source, yf.base_dir, stem);
}

std::vector<std::string> builtin_scenario_names() { return {"paper-steps", "paper-ellipse"}; }

Scenario builtin_scenario(const std::string& name) {
  if (name == "paper-steps")
    return parse_scenario("name: paper-steps\ndescription: SMC on the paper's filtered step sequence (Figures 4-7)\n",
                          "<built-in paper-steps>");
  if (name == "paper-ellipse")
    return parse_scenario(
        "name: paper-ellipse\n"
        "description: end-effector ellipse of Figure 13, two laps, starting on the path\n"
        "plant: {start_on_reference: true}\n"
        "reference: {type: ellipse, link_length: 1, centre: [1, 1], semi_axes: [0.4, 0.2], period: 10, "
        "elbow: down}\n",
        "<built-in paper-ellipse>");
  std::string list;
  for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in scenario '" + name + "' (available: " + list + ")");
}

std::unique_ptr<RigidArm> make_arm(const TwoLinkParams& p) { return std::make_unique<TwoLinkArm>(p); }

namespace {

// The rig's hardware fault for a scenario fault (muscle-leak, muscle-burst, valve-blockage,
// coupling-backlash), or none.
std::optional<PamPlantFault> plant_fault(const Fault& f) {
  using Kind = PamPlantFault::Kind;
  Kind kind = Kind::Leak;
  if (f.type == FaultType::ValveBlockage)
    kind = Kind::Blockage;
  else if (f.type == FaultType::CouplingBacklash)
    kind = Kind::Backlash;
  else if (f.type != FaultType::MuscleLeak && f.type != FaultType::MuscleBurst)
    return std::nullopt;
  return PamPlantFault{
      kind, f.joint, f.antagonist, f.start, f.end, f.value, f.type == FaultType::MuscleLeak ? f.ramp : 0.0};
}

}  // namespace

std::unique_ptr<Plant> make_plant(const Scenario& s) {
  // Initial joint state: plant.initial_q/dq, or the reference at t = 0 (start_on_reference).
  Eigen::VectorXd q0 = io::to_eigen(s.plant.q0), dq0 = io::to_eigen(s.plant.dq0);
  if (s.plant.start_on_reference) {
    const auto ref = make_reference(s);
    ReferenceSample r(ref->dof());
    ref->sample(0.0, r);
    q0 = r.q;
    dq0 = r.dq;
  }
  if (s.plant.type == "pam-rig") {
    PamRigConfig cfg = s.plant.rig;
    cfg.q0 = io::to_std(q0);
    cfg.dq0 = io::to_std(dq0);
    std::vector<Fault> loss;
    for (const auto& f : s.simulation.faults) {
      if (f.type == FaultType::SupplyLoss) loss.push_back(f);
      if (const auto pf = plant_fault(f)) cfg.faults.push_back(*pf);
    }
    if (!loss.empty()) {  // supply-loss faults override the supply (schedule) while active
      const PamRigConfig base = cfg;
      cfg.supply_hook = [base, loss](double t) {
        for (const auto& f : loss)
          if (f.active(t)) return f.value;
        return base.supply_at(t);
      };
    }
    try {
      return std::make_unique<PamArmPlant>(std::move(cfg));
    } catch (const std::invalid_argument& e) {
      throw InputError(s.source + ": key 'plant': invalid PAM rig: " + e.what());
    }
  }
  auto arm = [&]() -> std::unique_ptr<RigidArm> {
    if (s.plant.type == "serial") return std::make_unique<SerialArm>(s.plant.serial);
    return make_arm(s.plant.arm);
  };
  return std::make_unique<RigidArmPlant>(arm(), q0, dq0, s.plant.disturbances);
}

std::unique_ptr<Reference> make_reference(const Scenario& s) {
  const auto& r = s.reference;
  if (r.type == "steps") return std::make_unique<StepSequenceReference>(r.steps);
  if (r.type == "sinusoid") return std::make_unique<SinusoidReference>(r.sinusoid);
  if (r.type == "ellipse") return std::make_unique<EllipseReference>(r.ellipse);
  return std::make_unique<CsvReference>(r.csv_file, s.plant.dof());
}

std::unique_ptr<Controller> make_controller(const Scenario& s) {
  if (s.plant.type != "pam-rig") return make_controller(s.controller);
  if ((s.controller.drive == "auto" || s.controller.drive == "inverse") && !s.simulation.sensors.pressure &&
      controller_type(s.controller.type).tracks)  // an open-loop source drives volts
    throw InputError(s.source + ": key 'sensors.pressure': controller " + s.controller.type +
                     " drives the rig through the actuator inverse, which needs the chamber pressures (set "
                     "sensors.pressure: true, or controller.drive: observer or volts)");
  return make_rig_controller(s.controller, s.plant.rig);
}

void check_log_budget(const Scenario& s) {
  Scenario probe = s;
  probe.plant.start_on_reference = false;  // the initial state changes no column; no reference is read
  const auto plant = make_plant(probe);
  const auto ctrl = make_controller(probe);
  try {
    check_log_budget(*plant, *ctrl, s.simulation);
  } catch (const InputError& e) {
    throw InputError(s.source + ": " + e.what());
  }
}

Scenario with_controller(const Scenario& s, const std::string& type) {
  (void)controller_type(type);  // unknown: an InputError naming the registered types
  if (s.controller.type == type) return s;
  // The controllers.<type> entry as it was resolved (effective), else the type's defaults.
  const YAML::Node eff = YAML::Load(s.effective_yaml);
  YAML::Node section(YAML::NodeType::Map);
  section["type"] = type;
  if (const YAML::Node entry = eff["controllers"] ? eff["controllers"][type] : YAML::Node(); entry && entry.IsMap())
    for (const auto& kv : entry)
      if (kv.first.as<std::string>() != "type") section[kv.first.as<std::string>()] = kv.second;
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Flow << section;
  return with_controller_section(s, e.c_str());
}

Scenario with_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                       const std::string& origin) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  for (const auto& [key, value] : settings) {
    try {
      set_key_path(root, key, value);
    } catch (const YAML::Exception& ex) {
      throw InputError(origin + ": not a YAML value ('" + value + "'): " + ex.msg);
    }
  }
  YAML::Emitter e;
  e << root;
  return parse_scenario(e.c_str(), s.source + " (effective configuration, with " + origin + ")", s.base_dir, s.name);
}

Scenario with_controller_section(const Scenario& s, const std::string& controller_yaml) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  try {
    root["controller"] = YAML::Load(controller_yaml);
  } catch (const YAML::Exception& ex) {
    throw InputError("controller section '" + controller_yaml + "': YAML syntax error: " + ex.msg);
  }
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  return parse_scenario(e.c_str(), s.source, s.base_dir, s.name);
}

}  // namespace pamctl
