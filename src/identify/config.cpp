/// @file config.cpp
/// The identification file (identify.hpp): the base rig, the fit's settings and the declared
/// parameters with their bounds, checked to make a valid rig at their start values.

#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "pamctl/error.hpp"
#include "pamctl/identify/identify.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/scenario.hpp"
#include "parameters.hpp"

namespace pamctl::identify {

using detail::find_accessor;
using detail::parameter_list;

IdentifyConfig parse_identify_config(const std::string& yaml_text, const std::string& source,
                                     const std::filesystem::path& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  if (!root || !root.IsMap()) throw InputError(source + ": an identification file is a YAML mapping with parameters:");
  IdentifyConfig c;
  c.source = source;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff);
  const std::string base = top.text("base", "");
  if (base.empty()) {
    c.base = parse_scenario("plant: {type: pam-rig}\n", "<built-in pam-rig>").plant.rig;
  } else {
    const std::filesystem::path p =
        std::filesystem::path(base).is_absolute() ? std::filesystem::path(base) : base_dir / base;
    const Scenario s = load_scenario(p);
    if (s.plant.type != "pam-rig")
      top.fail("base", "the scenario " + p.string() + " has plant type " + s.plant.type + ", not pam-rig");
    c.base = s.plant.rig;
    c.base_source = "the plant section of " + p.string();
  }
  c.segment = top.number("segment", c.segment, Range::positive());
  c.substeps = static_cast<int>(top.integer("substeps", c.substeps, 1, 50));
  c.velocity_window = top.number("velocity_window", c.velocity_window, Range::positive());
  const std::string ip = top.choice("initial_pressures", "auto", {"auto", "logged", "fitted"});
  c.initial_pressures = ip == "logged"   ? InitialPressures::Logged
                        : ip == "fitted" ? InitialPressures::Fitted
                                         : InitialPressures::Auto;
  c.fit_pressures = top.boolean("fit_pressures", c.fit_pressures);
  c.weight_q = top.number("weight_q", c.weight_q, Range::positive());
  c.weight_p = top.number("weight_p", c.weight_p, Range::positive());
  c.max_iterations = static_cast<int>(top.integer("max_iterations", c.max_iterations, 1, 10000));
  c.max_relative_std = top.number("max_relative_std", c.max_relative_std, Range::positive());
  if (!root["parameters"] || !root["parameters"].IsMap() || root["parameters"].size() == 0)
    top.fail("parameters",
             "expected a mapping of parameter names to {min, max[, initial]}, e.g. parameters: "
             "{muscle.force_scale: {min: 0.5, max: 1.5}}; parameters: " +
                 parameter_list());
  ConfigSection ps = top.section("parameters");
  for (const auto& kv : root["parameters"]) {
    const std::string name = kv.first.as<std::string>();
    if (!find_accessor(name)) ps.fail(name, "not a fittable parameter (allowed: " + parameter_list() + ")");
    if (c.parameters.size() == 32) ps.fail(name, "at most 32 parameters");
    ConfigSection p = ps.section(name);
    ParameterSpec s;
    s.name = name;
    const double base_value = parameter_value(c.base, name);
    s.min = p.number("min", 0.0, Range::any());
    s.max = p.number("max", 0.0, Range::any());
    if (!p.has("min") || !p.has("max"))
      p.fail(p.has("min") ? "max" : "min", "every parameter needs min and max bounds");
    if (!(s.max > s.min)) p.fail("max", "must be above min (" + number_text(s.min) + ")");
    s.initial = p.number("initial", std::clamp(base_value, s.min, s.max), Range::closed(s.min, s.max));
    p.finish();
    for (const auto& q : c.parameters)
      if (q.name == name) ps.fail(name, "given twice");
    c.parameters.push_back(s);
  }
  top.finish();
  // Every start value must make a valid rig.
  PamRigConfig probe = c.base;
  for (const auto& s : c.parameters) set_parameter(probe, s.name, s.initial);
  try {
    probe.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(source + ": the initial values make an invalid rig: " + e.what());
  }
  return c;
}

IdentifyConfig read_identify_config(const std::filesystem::path& file) {
  // A regular file of at most 1 MiB, without NUL bytes (read_text_input names the file otherwise).
  return parse_identify_config(read_text_input(file, "identification file", 1u << 20), file.string(),
                               file.parent_path().empty() ? "." : file.parent_path());
}

}  // namespace pamctl::identify
