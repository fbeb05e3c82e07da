/// @file key_override.cpp
/// The scenario key override (key_override.hpp): key paths with name[i], set in a scenario's
/// effective document.

#include "pamctl/io/key_override.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <optional>

#include "pamctl/error.hpp"

namespace pamctl {

namespace {

// One segment of a key path: a name and, for "name[i]", an index into the list it holds.
struct Segment {
  std::string name;
  std::optional<std::size_t> index;
};

std::vector<Segment> split_path(const std::string& path) {
  std::vector<Segment> out;
  std::size_t a = 0;
  for (;;) {
    const std::size_t b = std::min(path.find('.', a), path.size());
    std::string seg = path.substr(a, b - a);
    Segment s;
    if (const std::size_t lb = seg.find('['); lb != std::string::npos) {
      const std::size_t rb = seg.find(']', lb);
      const std::string digits = rb == std::string::npos ? "" : seg.substr(lb + 1, rb - lb - 1);
      if (rb != seg.size() - 1 || digits.empty() || digits.size() > 6 ||
          !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        throw InputError("'" + path + "': a list index is written name[i] with i = 0, 1, … (got '" + seg + "')");
      s.index = std::stoul(digits);
      seg = seg.substr(0, lb);
    }
    if (seg.empty() || seg.find_first_of(" \t[]{},:#") != std::string::npos)
      throw InputError("'" + path + "': not a key path (keys joined by '.', e.g. plant.muscle.force_scale)");
    s.name = seg;
    out.push_back(std::move(s));
    if (b == path.size()) break;
    a = b + 1;
  }
  return out;
}

}  // namespace

void check_key_path(const std::string& path) { (void)split_path(path); }

void set_key_path(YAML::Node root, const std::string& path, const std::string& value) {
  const std::vector<Segment> segs = split_path(path);
  YAML::Node node = root;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const bool last = i + 1 == segs.size();
    if (!node.IsMap() && node.IsDefined() && !node.IsNull())
      throw InputError("'" + path + "': '" + segs[i].name + "' is inside a value that is not a mapping");
    YAML::Node child = node[segs[i].name];
    if (segs[i].index) {
      if (!child.IsSequence())
        throw InputError("'" + path + "': '" + segs[i].name + "' does not hold a list here, so [" +
                         std::to_string(*segs[i].index) + "] selects nothing");
      if (*segs[i].index >= child.size())
        throw InputError("'" + path + "': index " + std::to_string(*segs[i].index) + " is past the end of '" +
                         segs[i].name + "' (" + std::to_string(child.size()) + " entries: 0 to " +
                         std::to_string(child.size() - 1) + ")");
      if (last) {
        child[*segs[i].index] = YAML::Load(value);
        return;
      }
      node.reset(child[*segs[i].index]);  // reset: `node = x` would overwrite the node's content
    } else {
      if (last) {
        node[segs[i].name] = YAML::Load(value);
        return;
      }
      node.reset(child);
    }
  }
}

Scenario apply_scenario_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                                 const std::string& source, const std::string& name) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  for (const auto& [path, value] : settings) set_key_path(root, path, value);
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  return parse_scenario(e.c_str(), source, s.base_dir, name);
}

}  // namespace pamctl
