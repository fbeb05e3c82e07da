/// @file run_files.cpp
/// The offline scope's side files and log windows (include/pamctl/live/run_files.hpp).

#include "pamctl/live/run_files.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "pamctl/input_file.hpp"
#include "pamctl/live/log_reader.hpp"

namespace pamctl::live {

namespace {

/// The text of `path`, or empty when it is missing, not a regular file, larger than `cap` or
/// unreadable (the scope shows "–" for what it would have said).
std::string side_file(const std::filesystem::path& path, std::uintmax_t cap) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return {};
  try {
    return read_text_input(path, path.filename().string(), cap);
  } catch (const std::exception&) {
    return {};
  }
}

/// A printable, bounded copy of a string read from a side file (shown on the page).
std::string shown(const std::string& s) {
  std::string out = s.substr(0, 512);
  for (auto& ch : out)
    if (static_cast<unsigned char>(ch) < 0x20) ch = ' ';
  return out;
}

void from_config(const std::string& text, ScopeMeta& m) {
  if (text.empty()) return;
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) return;
    if (m.scenario.empty() && root["name"] && root["name"].IsScalar())
      m.scenario = shown(root["name"].as<std::string>());
    if (m.controller.empty() && root["controller"] && root["controller"].IsMap() && root["controller"]["type"] &&
        root["controller"]["type"].IsScalar())
      m.controller = shown(root["controller"]["type"].as<std::string>());
    if (!(m.period > 0) && root["simulation"] && root["simulation"].IsMap() && root["simulation"]["period"] &&
        root["simulation"]["period"].IsScalar()) {
      const double p = root["simulation"]["period"].as<double>();
      if (p > 0 && std::isfinite(p)) m.period = p;
    }
  } catch (const std::exception&) {  // malformed: what was read so far stays
  }
}

/// The fault diagnosis' thresholds (fdi::summary_json: metrics.json's "fdi", or timing.json's
/// for `pamctl rt`): the residual panel's alarm lines. All three positive, or nothing.
void from_fdi(const nlohmann::json& j, ScopeMeta& m) {
  if (m.fdi.enabled || !j.contains("fdi") || !j["fdi"].is_object() || !j["fdi"].contains("threshold")) return;
  const auto& h = j["fdi"]["threshold"];
  auto positive = [&](const char* k, double& out) {
    if (!h.is_object() || !h.contains(k) || !h[k].is_number()) return false;
    out = h[k].get<double>();
    return out > 0 && std::isfinite(out);
  };
  ScopeFdi f;
  f.enabled = positive("encoder", f.encoder_threshold) && positive("chamber", f.chamber_threshold) &&
              positive("torque", f.torque_threshold);
  if (f.enabled) m.fdi = f;
}

void from_metrics(const std::string& text, ScopeMeta& m) {
  if (text.empty()) return;
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object()) return;
  auto str = [&](const nlohmann::json& o, const char* k) -> std::string {
    return o.contains(k) && o[k].is_string() ? shown(o[k].get<std::string>()) : std::string();
  };
  if (m.scenario.empty()) m.scenario = str(j, "scenario");
  if (m.controller.empty()) m.controller = str(j, "controller");
  if (!(m.period > 0) && j.contains("period_s") && j["period_s"].is_number()) {
    const double p = j["period_s"].get<double>();
    if (p > 0 && std::isfinite(p)) m.period = p;
  }
  if (j.contains("supervisor") && j["supervisor"].is_object()) {
    const auto& s = j["supervisor"];
    if (s.contains("safe_state") && s["safe_state"].is_boolean() && s["safe_state"].get<bool>()) {
      m.safe_reason = str(s, "fault");
      if (m.safe_reason.empty()) m.safe_reason = "safe state";
      m.safe_time = s.contains("safe_state_time_s") && s["safe_state_time_s"].is_number()
                        ? s["safe_state_time_s"].get<double>()
                        : std::nan("");
    }
  }
  from_fdi(j, m);
}

/// The time of a log line (its first field), or NaN.
double time_of(std::string_view line) {
  const std::size_t c = line.find(',');
  const std::string_view f = line.substr(0, c);
  double t = std::nan("");
  const auto r = std::from_chars(f.data(), f.data() + f.size(), t);
  return r.ec == std::errc() && r.ptr == f.data() + f.size() ? t : std::nan("");
}

}  // namespace

ScopeMeta read_run_meta(const std::filesystem::path& log_csv, ScopeMeta meta) {
  const std::filesystem::path dir = log_csv.parent_path().empty() ? "." : log_csv.parent_path();
  from_config(side_file(dir / "config.yaml", kScopeConfigMaxBytes), meta);
  from_metrics(side_file(dir / "metrics.json", kScopeMetricsMaxBytes), meta);
  if (log_csv.filename() == "log.aborted.csv")
    from_metrics(side_file(dir / "aborted.json", kScopeMetricsMaxBytes), meta);
  if (!meta.fdi.enabled) {  // `pamctl rt` writes the diagnosis into timing.json
    const std::string timing = side_file(dir / "timing.json", kScopeMetricsMaxBytes);
    const nlohmann::json j = timing.empty() ? nlohmann::json() : nlohmann::json::parse(timing, nullptr, false);
    if (j.is_object()) from_fdi(j, meta);
  }
  return meta;
}

std::string read_log_window(const std::filesystem::path& log_csv, double t0, double t1, std::size_t max_rows) {
  max_rows = std::clamp<std::size_t>(max_rows, 2, kScopeWindowMaxRows);
  std::string line;
  // Pass 1: the rows in the window, counted (the row before and after included).
  std::size_t count = 0;
  {
    std::ifstream in(log_csv, std::ios::binary);
    if (!in || read_line(in, line, kScopeLogMaxLineChars) != LineRead::Ok) return {};
    bool before = false;
    while (read_line(in, line, kScopeLogMaxLineChars) == LineRead::Ok) {
      const double t = time_of(line);
      if (!std::isfinite(t)) break;
      if (t < t0) {
        before = true;
        continue;
      }
      ++count;
      if (t > t1) break;  // the row after the window
    }
    count += before ? 1 : 0;
  }
  const std::size_t stride = std::max<std::size_t>(1, (count + max_rows - 1) / max_rows);
  // Pass 2: the rows, every stride-th (the first, the last).
  std::ifstream in(log_csv, std::ios::binary);
  std::string out;
  if (!in || read_line(in, line, kScopeLogMaxLineChars) != LineRead::Ok) return {};
  if (!line.empty() && line.back() == '\r') line.pop_back();
  out = line + "\n";
  std::string prev;
  bool have_prev = false;
  std::size_t k = 0;
  std::string last;
  bool last_pending = false;
  auto emit = [&](const std::string& l) {
    if (out.size() + l.size() + 1 > kScopeWindowMaxBytes) return false;
    out += l;
    out += '\n';
    return true;
  };
  while (read_line(in, line, kScopeLogMaxLineChars) == LineRead::Ok) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const double t = time_of(line);
    if (!std::isfinite(t)) break;
    if (t < t0) {
      prev = line;
      have_prev = true;
      continue;
    }
    if (have_prev) {  // the row before the window, first
      if (!emit(prev)) return out;
      have_prev = false;
      ++k;
    }
    if (k++ % stride == 0) {
      if (!emit(line)) return out;
      last_pending = false;
    } else {
      last = line;
      last_pending = true;
    }
    if (t > t1) break;
  }
  if (have_prev) (void)emit(prev);  // a window after the log's end: its last row
  if (last_pending) (void)emit(last);
  return out;
}

}  // namespace pamctl::live
