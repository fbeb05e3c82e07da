/// @file log.cpp
/// Logged runs and their column map (identify/log.hpp). No solver here: the fuzz target
/// (fuzz/fuzz_identify_log.cpp) links this file alone with io/.

#include "pamctl/identify/log.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/config_reader.hpp"

namespace pamctl::identify {

namespace {

std::vector<std::string> names_at(ConfigSection& sec, const YAML::Node& root, const std::string& key,
                                  const std::vector<std::string>& def, const std::string& source) {
  if (!root || !root.IsMap() || !root[key]) return def;
  const YAML::Node n = root[key];
  const auto bad = [&](const std::string& what) {
    throw InputError(source + ":" + std::to_string(n.Mark().line + 1) + ": key '" + key + "': " + what);
  };
  std::vector<std::string> out;
  if (n.IsScalar()) {
    out.push_back(sec.text(key, def.empty() ? std::string() : def[0]));
  } else if (n.IsSequence()) {
    sec.allow(key);
    for (const auto& e : n) {
      if (!e.IsScalar()) bad("expected a list of column names");
      out.push_back(e.as<std::string>());
    }
    if (out.empty() || out.size() > 64) bad("expected 1 to 64 column names, one per joint");
  } else {
    bad("expected a column name (with {j} for the joint number) or a list of names, one per joint");
  }
  for (const auto& s : out)
    if (s.empty()) bad("empty column name");
  return out;
}

std::string expand(const std::string& pattern, std::size_t j) {
  std::string s = pattern;
  const auto p = s.find("{j}");
  if (p != std::string::npos) s.replace(p, 3, std::to_string(j + 1));
  return s;
}
bool is_pattern(const std::vector<std::string>& v) { return v.size() == 1 && v[0].find("{j}") != std::string::npos; }

/// Splits one CSV line on commas; fields trimmed of spaces and tabs, one level of "quotes" removed.
void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t p = 0;
  while (true) {
    const std::size_t c = line.find(',', p);
    std::string_view f = line.substr(p, c == std::string_view::npos ? std::string_view::npos : c - p);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) f.remove_suffix(1);
    if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
    out.push_back(f);
    if (c == std::string_view::npos) break;
    p = c + 1;
  }
}

std::string shown(std::string_view f) {
  std::string s(f.substr(0, 40));
  for (auto& ch : s)
    if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f) ch = '?';
  return s + (f.size() > 40 ? "..." : "");
}

}  // namespace

ColumnMap parse_column_map(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  if (root && !root.IsNull() && !root.IsMap()) throw InputError(source + ": a column map is a YAML mapping");
  ColumnMap m;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection sec(root, "", source, eff);
  m.time = sec.text("time", m.time);
  if (m.time.empty()) sec.fail("time", "empty column name");
  m.u = names_at(sec, root, "u", m.u, source);
  m.q = names_at(sec, root, "q", m.q, source);
  const bool given = sec.has("p_ag") || sec.has("p_an");
  if (given && !(sec.has("p_ag") && sec.has("p_an")))
    sec.fail(sec.has("p_ag") ? "p_ag" : "p_an", "give both p_ag and p_an, or neither");
  if (given) {
    m.p_ag = names_at(sec, root, "p_ag", m.p_ag, source);
    m.p_an = names_at(sec, root, "p_an", m.p_an, source);
    m.pressures_optional = false;
  }
  m.pressures_optional = sec.boolean("pressures_optional", m.pressures_optional);
  m.use_pressures = sec.boolean("use_pressures", m.use_pressures);
  const std::string tu = sec.choice("time_unit", "s", {"s", "ms"});
  m.time_scale = tu == "ms" ? 1e-3 : 1.0;
  const std::string au = sec.choice("angle_unit", "rad", {"rad", "deg"});
  m.angle_scale = au == "deg" ? 3.14159265358979323846 / 180.0 : 1.0;
  const std::string pu = sec.choice("pressure_unit", "Pa", {"Pa", "kPa", "bar"});
  m.pressure_scale = pu == "bar" ? 1e5 : pu == "kPa" ? 1e3 : 1.0;
  m.pressure_gauge = sec.choice("pressure_reference", "absolute", {"absolute", "gauge"}) == "gauge";
  sec.finish();
  const std::size_t nu = is_pattern(m.u) ? 0 : m.u.size(), nq = is_pattern(m.q) ? 0 : m.q.size();
  if (nu && nq && nu != nq)
    sec.fail("q", "lists " + std::to_string(nq) + " angles but u lists " + std::to_string(nu) + " volts");
  return m;
}

ColumnMap read_column_map(const std::string& path) {
  return parse_column_map(read_text_input(path, "column map", 1u << 20), path);
}

namespace {

/// The log reader: fed one line at a time (the header first), so that a file is read in
/// bounded pieces (read_run_log streams it) and a string in the same way (parse_run_log).
class LogReader {
 public:
  LogReader(const ColumnMap& m, const std::string& source, double atmospheric)
      : m_(m), source_(source), poff_(m.pressure_gauge ? atmospheric : 0.0) {
    log_.source = source;
  }

  /// One line of the file without its '\n' (line_no counts from 1); `too_long`: the line has
  /// more than kMaxLogLineChars characters and `line` holds the first of them.
  void feed(std::string_view line, std::size_t line_no, bool too_long) {
    const std::string at = source_ + ":" + std::to_string(line_no) + ": ";
    if (line.find('\0') != std::string_view::npos) throw InputError(at + "not a text file (contains NUL bytes)");
    if (too_long)
      throw InputError(at + "line longer than " + std::to_string(kMaxLogLineChars >> 20) +
                       " MiB (a log line holds at most " + std::to_string(kMaxLogColumns) +
                       " fields of a number each): not a CSV log");
    // Blank lines and lines starting with '#' are skipped; the first other line is the header.
    const std::size_t f = line.find_first_not_of(" \t\r");
    if (f == std::string_view::npos || line[f] == '#') return;
    // Fields counted before any is stored: at most kMaxLogColumns, and a row as many as the header.
    const std::size_t count = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    if (header_.empty())
      header(line, line_no, count, at);
    else
      row(line, line_no, count, at);
  }

  RunLog finish() {
    if (header_.empty()) throw InputError(source_ + ": empty log (no header line)");
    if (log_.t.size() < 2)
      throw InputError(source_ + ": needs at least 2 data rows after the header (has " + std::to_string(log_.t.size()) +
                       ")");
    return std::move(log_);
  }

 private:
  long find(const std::string& name) const {
    for (std::size_t i = 0; i < header_.size(); ++i)
      if (header_[i] == name) return static_cast<long>(i);
    return -1;
  }
  [[noreturn]] void missing(const std::string& name, const std::string& role) const {
    std::string have;
    for (std::size_t i = 0; i < header_.size() && i < 24; ++i) have += (i ? ", " : "") + shown(header_[i]);
    if (header_.size() > 24) have += ", ...";
    throw InputError(source_ + ":" + std::to_string(header_line_) + ": no column '" + name + "' (" + role +
                     ") in the header; the header has: " + have + " (map columns with --columns map.yaml)");
  }

  void header(std::string_view line, std::size_t line_no, std::size_t count, const std::string& at) {
    if (count > kMaxLogColumns)
      throw InputError(at + "the header has " + std::to_string(count) + " fields, more than the " +
                       std::to_string(kMaxLogColumns) + " a log may have");
    split(line, fields_);
    header_.assign(fields_.begin(), fields_.end());
    header_line_ = line_no;
    const ColumnMap& m = m_;
    // Joint count: an explicit list gives it; a pattern counts u{j} columns from 1 on.
    std::size_t n = 0;
    if (!is_pattern(m.u))
      n = m.u.size();
    else if (!is_pattern(m.q))
      n = m.q.size();
    else
      while (n < 64 && find(expand(m.u[0], n)) >= 0) ++n;
    if (n == 0) missing(expand(m.u[0], 0), "valve volts of joint 1");
    auto names = [&](const std::vector<std::string>& v) {
      std::vector<std::string> out;
      for (std::size_t j = 0; j < n; ++j) out.push_back(is_pattern(v) ? expand(v[0], j) : v[j]);
      return out;
    };
    if (!is_pattern(m.q) && m.q.size() != n)
      throw InputError(source_ + ": the column map lists " + std::to_string(m.q.size()) + " angles for " +
                       std::to_string(n) + " volts");
    const auto un = names(m.u), qn = names(m.q);
    for (std::size_t j = 0; j < n; ++j) {
      cu_.push_back(find(un[j]));
      if (cu_.back() < 0) missing(un[j], "valve volts u" + std::to_string(j + 1));
      cq_.push_back(find(qn[j]));
      if (cq_.back() < 0) missing(qn[j], "joint angle q" + std::to_string(j + 1));
    }
    ct_ = find(m.time);
    if (ct_ < 0) missing(m.time, "time");
    pressures_ = m.use_pressures && !m.p_ag.empty() && !m.p_an.empty();
    if (pressures_) {
      if ((!is_pattern(m.p_ag) && m.p_ag.size() != n) || (!is_pattern(m.p_an) && m.p_an.size() != n))
        throw InputError(source_ + ": the column map lists pressures for a different number of joints than the " +
                         std::to_string(n) + " volts");
      const auto agn = names(m.p_ag), ann = names(m.p_an);
      for (std::size_t j = 0; j < n && pressures_; ++j) {
        cag_.push_back(find(agn[j]));
        can_.push_back(find(ann[j]));
        if (cag_.back() < 0 || can_.back() < 0) {
          if (m.pressures_optional) {
            pressures_ = false;
          } else {
            missing(cag_.back() < 0 ? agn[j] : ann[j], "muscle pressure of joint " + std::to_string(j + 1));
          }
        }
      }
    }
    log_.n = n;
    log_.u.assign(n, {});
    log_.q.assign(n, {});
    if (pressures_) {
      log_.pag.assign(n, {});
      log_.pan.assign(n, {});
    }
  }

  /// The number in column c of the current row: finite, named by file, line and column otherwise.
  double value(long c, const std::string& at) const {
    const std::string_view f = fields_[static_cast<std::size_t>(c)];
    const auto col = [&] {
      return "column '" + shown(header_[static_cast<std::size_t>(c)]) + "' (column " + std::to_string(c + 1) + ")";
    };
    double v = 0.0;
    const char* b = f.data();
    const char* e = f.data() + f.size();
    if (b != e && *b == '+') ++b;
    const auto r = std::from_chars(b, e, v);
    if (f.empty() || r.ec == std::errc::invalid_argument || r.ptr != e)
      throw InputError(at + col() + ": '" + shown(f) + "' is not a number");
    if (r.ec == std::errc::result_out_of_range)
      throw InputError(at + col() + ": '" + shown(f) + "' is out of the range of a double");
    if (!std::isfinite(v)) throw InputError(at + col() + ": " + shown(f) + " (not a finite number)");
    return v;
  }

  void row(std::string_view line, std::size_t line_no, std::size_t count, const std::string& at) {
    if (count != header_.size())
      throw InputError(at + "expected " + std::to_string(header_.size()) + " fields like the header (line " +
                       std::to_string(header_line_) + "), found " + std::to_string(count));
    if (log_.t.size() == kMaxLogRows)
      throw InputError(at + "more than " + std::to_string(kMaxLogRows) +
                       " data rows (an hour at 1 kHz is 3600000): cut the log, or keep every k-th row");
    split(line, fields_);
    const ColumnMap& m = m_;
    const std::size_t n = log_.n;
    const double t = value(ct_, at) * m.time_scale;  // finite: time_scale is 1 or 1e-3
    if (!log_.t.empty() && !(t > log_.t.back()))
      throw InputError(at + "column '" + shown(header_[static_cast<std::size_t>(ct_)]) + "' (column " +
                       std::to_string(ct_ + 1) + "): time " + shown(fields_[static_cast<std::size_t>(ct_)]) +
                       " does not increase (previous row, line " + std::to_string(log_.line.back()) + ", has " +
                       std::to_string(log_.t.back() / m.time_scale) + "); time must increase strictly");
    // Every value of the row first, then stored: a bad field leaves no partial row behind.
    vals_.clear();
    for (std::size_t j = 0; j < n; ++j) {
      vals_.push_back(value(cu_[j], at));
      vals_.push_back(scaled(cq_[j], m.angle_scale, 0.0, at));
      if (pressures_) {
        vals_.push_back(scaled(cag_[j], m.pressure_scale, poff_, at));
        vals_.push_back(scaled(can_[j], m.pressure_scale, poff_, at));
      }
    }
    log_.t.push_back(t);
    log_.line.push_back(line_no);
    const std::size_t per = pressures_ ? 4 : 2;
    for (std::size_t j = 0; j < n; ++j) {
      log_.u[j].push_back(vals_[j * per]);
      log_.q[j].push_back(vals_[j * per + 1]);
      if (pressures_) {
        log_.pag[j].push_back(vals_[j * per + 2]);
        log_.pan[j].push_back(vals_[j * per + 3]);
      }
    }
  }
  /// value(c) × scale + offset, which must stay finite (a unit conversion of 1e308 bar does not).
  double scaled(long c, double scale, double offset, const std::string& at) const {
    const double v = value(c, at) * scale + offset;
    if (!std::isfinite(v))
      throw InputError(at + "column '" + shown(header_[static_cast<std::size_t>(c)]) + "' (column " +
                       std::to_string(c + 1) + "): " + shown(fields_[static_cast<std::size_t>(c)]) +
                       " is out of range after the unit conversion");
    return v;
  }

  const ColumnMap& m_;
  std::string source_;
  double poff_;
  RunLog log_;
  std::vector<std::string> header_;
  std::size_t header_line_ = 0;
  std::vector<std::string_view> fields_;
  std::vector<double> vals_;
  long ct_ = -1;
  std::vector<long> cu_, cq_, cag_, can_;
  bool pressures_ = false;
};

}  // namespace

RunLog parse_run_log(std::string_view text, const ColumnMap& m, const std::string& source, double atmospheric) {
  LogReader reader(m, source, atmospheric);
  std::size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    const std::size_t e = std::min(text.find('\n', pos), text.size());
    const std::size_t len = e - pos;
    reader.feed(text.substr(pos, std::min(len, kMaxLogLineChars)), ++line_no, len > kMaxLogLineChars);
    pos = e + 1;
  }
  return reader.finish();
}

RunLog read_run_log(const std::string& path, const ColumnMap& m, double atmospheric) {
  // Streamed: only the current line (at most kMaxLogLineChars) and the mapped columns are held.
  std::ifstream in = open_input_file(path, "log file", kMaxLogBytes);
  LogReader reader(m, path, atmospheric);
  std::string line;
  std::size_t line_no = 0;
  for (;;) {
    const LineRead r = read_line(in, line, kMaxLogLineChars);
    if (r == LineRead::End) break;
    reader.feed(line, ++line_no, r == LineRead::TooLong);
    if ((line_no & 0xffff) == 0) throw_if_interrupted();
  }
  if (in.bad()) throw InputError(path + ":" + std::to_string(line_no + 1) + ": read error");
  return reader.finish();
}

}  // namespace pamctl::identify
