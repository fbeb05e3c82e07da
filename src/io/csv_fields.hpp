#pragma once
/// @file csv_fields.hpp
/// CSV fields of pamctl's own result files (campaign runs.csv, tuning history.csv): quoting,
/// splitting and exact numbers; and the inputs' fingerprint their state files keep. Internal to
/// the library.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace pamctl::io {

/// `s` as one CSV field: quoted (with "" for ") when it holds a comma, a quote or a newline.
inline std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

/// A CSV line's fields; ok is false for a malformed line (a stray or unclosed quote).
inline std::vector<std::string> csv_split(const std::string& line, bool& ok) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  ok = true;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else
          quoted = false;
      } else
        cur += ch;
    } else if (ch == '"') {
      if (!cur.empty() || was_quoted) ok = false;
      quoted = was_quoted = true;
    } else if (ch == ',') {
      out.push_back(std::move(cur));
      cur.clear();
      was_quoted = false;
    } else {
      if (was_quoted) ok = false;
      cur += ch;
    }
  }
  if (quoted) ok = false;
  out.push_back(std::move(cur));
  return out;
}

/// %.17g: reads back as the same double.
inline std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// FNV-1a (64 bit) of a and b, each followed by a 0xff separator, as 16 hex digits: what a
/// result's state file (campaign.json, tuning.json) stores to recognise its inputs on resume.
inline std::string fingerprint_hex(const std::string& a, const std::string& b) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto mix = [&h](const std::string& s) {
    for (const unsigned char ch : s) h = (h ^ ch) * 1099511628211ULL;
    h = (h ^ 0xFF) * 1099511628211ULL;
  };
  mix(a);
  mix(b);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace pamctl::io
