#pragma once
/// @file key_override.hpp
/// The scenario key override: a scenario with some of its keys set by path ("plant.P2",
/// "controller.lambda[1]": keys joined by '.', name[i] for a list's entry), read again by the
/// scenario reader. Campaigns (`set`, varied parameters), tunings (cases, gains) and the
/// command line's overrides (with_settings, scenario.hpp) all set keys this one way.

#include <string>
#include <utility>
#include <vector>

#include "pamctl/io/scenario.hpp"

namespace YAML {
class Node;
}

namespace pamctl {

/// Throws InputError when `path` is not a scenario key path (keys joined by '.', name[i] for a
/// list entry); whether the key exists is the scenario reader's to say.
void check_key_path(const std::string& path);

/// Sets `path` in a scenario document to `value` (YAML text; a YAML::Exception when it is not
/// YAML), creating mappings on the way: a new key is then judged by the scenario reader, which
/// names it when it is unknown. Throws InputError for a path that is not a key path or that
/// leads through a value that is not a mapping, or to a list entry that is not there.
void set_key_path(YAML::Node root, const std::string& path, const std::string& value);

/// `s` with each key path set to its value (YAML text), read again by the scenario reader (which
/// names an unknown key or a value out of its range: InputError). `source` and `name` are the
/// new scenario's. Used by campaigns and by `pamctl tune`.
Scenario apply_scenario_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                                 const std::string& source, const std::string& name);

}  // namespace pamctl
