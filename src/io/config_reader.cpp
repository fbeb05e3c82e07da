#include "pamctl/io/config_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "pamctl/io/key_hints.hpp"
#include "pamctl/text_hints.hpp"

namespace pamctl {

namespace {
// Shortest text that reads back as the same double (0.05, not 0.050000000000000003).
YAML::Node num(double v) { return YAML::Node(number_text(v)); }
std::string fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}
bool parse_number(const YAML::Node& n, double& v) {
  if (!n.IsScalar()) return false;
  const std::string& s = n.Scalar();
  if (s == ".nan" || s == ".NaN" || s == ".NAN" || s == "nan" || s == "NaN") {
    v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (s == ".inf" || s == ".Inf" || s == "+.inf" || s == "inf") {
    v = std::numeric_limits<double>::infinity();
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-inf") {
    v = -std::numeric_limits<double>::infinity();
    return true;
  }
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

}  // namespace

void ConfigSection::mark(const std::string& key) {
  read_.push_back(key);
  record_key_read(key_path(key));
}

ConfigSection::ConfigSection(YAML::Node node, std::string path, std::string file, YAML::Node effective,
                             const KeyCatalogue* catalogue)
    : node_(std::move(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      eff_(std::move(effective)),
      catalogue_(catalogue) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    throw InputError(where(node_) + "key '" + (path_.empty() ? "<top level>" : path_) +
                     "': expected a mapping of keys (got " + scalar_text(node_) + ")");
}

std::string ConfigSection::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string ConfigSection::where(const YAML::Node& n) const {
  const auto m = n.Mark();
  if (m.is_null()) return file_ + ": ";
  return file_ + ":" + std::to_string(m.line + 1) + ": ";
}

void ConfigSection::fail(const std::string& key, const std::string& what) const {
  YAML::Node n = (node_ && node_.IsMap()) ? node_[key] : YAML::Node();
  throw InputError(where(n && n.IsDefined() ? n : node_) + "key '" + key_path(key) + "': " + what);
}

bool ConfigSection::has(const std::string& key) const {
  return node_ && node_.IsMap() && node_[key] && !node_[key].IsNull();
}

double ConfigSection::number(const std::string& key, double def, Range r) {
  mark(key);
  double v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!parse_number(n, v)) fail(key, "expected " + r.describe() + " (got " + scalar_text(n) + ")");
    if (!std::isfinite(v))
      fail(key, "expected " + r.describe() + ", NaN and Inf are not allowed (got " + scalar_text(n) + ")");
    if (!r.contains(v)) fail(key, "expected " + r.describe() + " (got " + fmt(v) + ")");
  }
  eff_[key] = num(v);
  return v;
}

long ConfigSection::integer(const std::string& key, long def, long lo, long hi) {
  mark(key);
  long v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    double d = 0;
    if (!parse_number(n, d) || !std::isfinite(d) || d != std::floor(d))
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                    scalar_text(n) + ")");
    if (d < static_cast<double>(lo) || d > static_cast<double>(hi))
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + fmt(d) + ")");
    v = static_cast<long>(d);
  }
  eff_[key] = v;
  return v;
}

bool ConfigSection::boolean(const std::string& key, bool def) {
  mark(key);
  bool v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    if (s == "true" || s == "True" || s == "yes" || s == "on")
      v = true;
    else if (s == "false" || s == "False" || s == "no" || s == "off")
      v = false;
    else
      fail(key, "expected true or false (got " + scalar_text(n) + ")");
  }
  eff_[key] = v;
  return v;
}

std::string ConfigSection::text(const std::string& key, const std::string& def) {
  mark(key);
  std::string v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!n.IsScalar()) fail(key, "expected a text value (got " + scalar_text(n) + ")");
    v = n.Scalar();
  }
  eff_[key] = v;
  return v;
}

std::string ConfigSection::choice(const std::string& key, const std::string& def,
                                  const std::vector<std::string>& allowed) {
  mark(key);
  std::string v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    v = n.IsScalar() ? n.Scalar() : "";
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(key, "expected one of " + list + " (got " + scalar_text(n) + ")" + value_hint(v, allowed));
    }
  }
  eff_[key] = v;
  return v;
}

std::vector<double> ConfigSection::vector(const std::string& key, const std::vector<double>& def, std::size_t size,
                                          Range r) {
  return read_list(key, def, size, r, true);
}

std::vector<double> ConfigSection::list(const std::string& key, std::size_t size, Range r) {
  return read_list(key, {}, size, r, false);
}

std::vector<double> ConfigSection::list(const std::string& key, const std::vector<double>& def, std::size_t size,
                                        Range r) {
  return read_list(key, def, size, r, false);
}

std::vector<double> ConfigSection::read_list(const std::string& key, const std::vector<double>& def, std::size_t size,
                                             Range r, bool per_joint) {
  mark(key);
  std::vector<double> v = def;
  const std::string shape = size ? "a list of " + std::to_string(size) + " numbers" : "a non-empty list of numbers";
  if (has(key) && per_joint && size && node_[key].IsScalar()) {  // one number: every joint's value
    const YAML::Node n = node_[key];
    double d = 0;
    if (!parse_number(n, d) || !std::isfinite(d) || !r.contains(d))
      fail(key, "expected " + r.describe() + " for every joint, or " + shape + " (one per joint) (got " +
                    scalar_text(n) + ")");
    v.assign(size, d);
  } else if (has(key)) {
    const YAML::Node n = node_[key];
    const std::string or_one = per_joint && size ? "; or one number for every joint" : "";
    if (!n.IsSequence())
      fail(key, "expected " + shape + ", each " + r.describe() + " (got " + scalar_text(n) + ")" + or_one);
    if ((size && n.size() != size) || n.size() == 0)
      fail(key, "expected " + shape + (per_joint ? " (one per joint)" : "") + " (got " + std::to_string(n.size()) +
                    " entries)" + or_one);
    v.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      double d = 0;
      if (!parse_number(n[i], d) || !std::isfinite(d) || !r.contains(d))
        fail(key, "entry " + std::to_string(i + 1) + ": expected " + r.describe() + " (got " + scalar_text(n[i]) + ")");
      v.push_back(d);
    }
  } else if (size && v.size() != size) {
    fail(key, "required: " + shape + " (no default for this size)");
  }
  YAML::Node seq(YAML::NodeType::Sequence);
  for (double d : v) seq.push_back(num(d));
  seq.SetStyle(YAML::EmitterStyle::Flow);
  eff_[key] = seq;
  return v;
}

std::vector<std::vector<double>> ConfigSection::matrix(const std::string& key,
                                                       const std::vector<std::vector<double>>& def, std::size_t rows,
                                                       Range r) {
  mark(key);
  auto v = def;
  if (has(key)) {
    const YAML::Node n = node_[key];
    if (!n.IsSequence() || (rows && n.size() != rows))
      fail(key, "expected a list of " + std::to_string(rows) + " lists of numbers (one per joint) (got " +
                    (n.IsSequence() ? std::to_string(n.size()) + " entries" : scalar_text(n)) + ")");
    v.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsSequence() || n[i].size() == 0)
        fail(key,
             "row " + std::to_string(i + 1) + ": expected a non-empty list of numbers (got " + scalar_text(n[i]) + ")");
      std::vector<double> row;
      for (std::size_t k = 0; k < n[i].size(); ++k) {
        double d = 0;
        if (!parse_number(n[i][k], d) || !std::isfinite(d) || !r.contains(d))
          fail(key, "row " + std::to_string(i + 1) + ", entry " + std::to_string(k + 1) + ": expected " + r.describe() +
                        " (got " + scalar_text(n[i][k]) + ")");
        row.push_back(d);
      }
      v.push_back(row);
    }
  } else if (rows && v.size() != rows) {
    fail(key, "required: a list of " + std::to_string(rows) + " lists of numbers (no default for this size)");
  }
  YAML::Node out;
  for (const auto& row : v) {
    YAML::Node rn;
    for (double d : row) rn.push_back(num(d));
    rn.SetStyle(YAML::EmitterStyle::Flow);
    out.push_back(rn);
  }
  eff_[key] = out;
  return v;
}

ConfigSection ConfigSection::section(const std::string& key) {
  mark(key);
  YAML::Node child = has(key) ? node_[key] : YAML::Node();
  eff_[key] = YAML::Node(YAML::NodeType::Map);
  YAML::Node eff = eff_[key];
  return ConfigSection(child, key_path(key), file_, eff, catalogue_);
}

bool ConfigSection::is_list(const std::string& key) const { return has(key) && node_[key].IsSequence(); }

std::vector<ConfigSection> ConfigSection::section_list(const std::string& key) {
  mark(key);
  std::vector<ConfigSection> out;
  if (!is_list(key)) fail(key, "expected a list of mappings");
  const YAML::Node n = node_[key];
  if (n.size() == 0) fail(key, "expected a non-empty list");
  eff_[key] = YAML::Node(YAML::NodeType::Sequence);
  YAML::Node seq = eff_[key];
  for (std::size_t i = 0; i < n.size(); ++i) {
    seq.push_back(YAML::Node(YAML::NodeType::Map));
    YAML::Node e = seq[i];
    e.SetStyle(YAML::EmitterStyle::Flow);
    out.emplace_back(n[i], key_path(key) + "[" + std::to_string(i) + "]", file_, e, catalogue_);
  }
  return out;
}

void ConfigSection::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::vector<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar())
      throw InputError(where(kv.first) + "key in '" + (path_.empty() ? "<top level>" : path_) +
                       "': expected a text key (got " + scalar_text(kv.first) + " used as a key)");
    const std::string k = kv.first.Scalar();
    if (std::find(seen.begin(), seen.end(), k) != seen.end())
      throw InputError(where(kv.first) + "key '" + key_path(k) + "': duplicate key (given twice in this mapping)");
    seen.push_back(k);
    if (std::find(read_.begin(), read_.end(), k) == read_.end()) {
      std::vector<std::string> known = read_;
      std::sort(known.begin(), known.end());
      known.erase(std::unique(known.begin(), known.end()), known.end());
      std::string list;
      for (const auto& a : known) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where(kv.first) + "unknown key '" + key_path(k) + "' (allowed here: " + list + ")" +
                       unknown_key_hint(k, path_, known, catalogue_));
    }
  }
}

}  // namespace pamctl
