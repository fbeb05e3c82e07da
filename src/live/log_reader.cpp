/// @file log_reader.cpp
/// The offline scope's check of a log's head (live/log_reader.hpp). No server here: the fuzz
/// target (fuzz/fuzz_scope_log.cpp) links this file alone with io/.

#include "pamctl/live/log_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <string_view>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"

namespace pamctl::live {

namespace {

/// At most 40 characters of `f`, control and non-ASCII bytes as '?' (nothing raw to the terminal).
std::string shown(std::string_view f) {
  std::string s(f.substr(0, 40));
  for (auto& ch : s)
    if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f) ch = '?';
  return s + (f.size() > 40 ? "..." : "");
}

/// Line `line_no` of the log, without its '\n' and a '\r' before it; false at the end of the file.
bool next_line(std::istream& in, std::string& line, std::size_t line_no, const std::string& source) {
  const LineRead r = read_line(in, line, kScopeLogMaxLineChars);
  const std::string at = source + ":" + std::to_string(line_no) + ": ";
  if (line.find('\0') != std::string::npos) throw InputError(at + "not a pamctl log (not text: contains NUL bytes)");
  if (r == LineRead::TooLong)
    throw InputError(at + "not a pamctl log (a line longer than " + std::to_string(kScopeLogMaxLineChars >> 20) +
                     " MiB; a log's lines hold at most " + std::to_string(kScopeLogMaxColumns) + " values)");
  if (r == LineRead::End) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

/// Splits on commas (the caller has checked the count).
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t p = 0;
  for (;;) {
    const std::size_t c = line.find(',', p);
    out.push_back(line.substr(p, c == std::string_view::npos ? std::string_view::npos : c - p));
    if (c == std::string_view::npos) return out;
    p = c + 1;
  }
}

std::size_t fields_in(std::string_view line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

}  // namespace

std::vector<std::string> read_log_signals(std::istream& in, const std::string& source) {
  std::string line;
  if (!next_line(in, line, 1, source)) throw InputError(source + ":1: not a pamctl log (empty: no header line)");
  const std::string at1 = source + ":1: ";
  const std::size_t columns = fields_in(line);
  if (columns > kScopeLogMaxColumns)
    throw InputError(at1 + "not a pamctl log (a header of " + std::to_string(columns) + " columns; at most " +
                     std::to_string(kScopeLogMaxColumns) + ")");
  std::vector<std::string> names;
  names.reserve(columns);
  for (const std::string_view f : split(line)) names.emplace_back(f);
  if (names.front() != "t")
    throw InputError(at1 + "not a pamctl log (its header starts with '" + shown(names.front()) + "', not \"t\")");
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string col = "column " + std::to_string(c + 1) + ": ";
    if (names[c].empty()) throw InputError(at1 + col + "empty column name");
    if (std::any_of(names[c].begin(), names[c].end(), [](char ch) {
          return static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f;
        }))
      throw InputError(at1 + col + "column name '" + shown(names[c]) +
                       "' has a control or non-ASCII character: not a pamctl log");
  }
  // The first data row: as many numbers as names, the time finite (a log of the header alone,
  // a run stopped before its first sample, is served as it is).
  if (!next_line(in, line, 2, source)) return names;
  const std::string at2 = source + ":2: ";
  const std::size_t fields = fields_in(line);
  if (fields != names.size())
    throw InputError(at2 + std::to_string(fields) + " fields, but the header (line 1) has " +
                     std::to_string(names.size()) + " columns");
  const auto row = split(line);
  for (std::size_t c = 0; c < row.size(); ++c) {
    const std::string col = "column '" + shown(names[c]) + "' (column " + std::to_string(c + 1) + "): ";
    const std::string_view f = row[c];
    double v = 0.0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || r.ec == std::errc::invalid_argument || r.ptr != f.data() + f.size())
      throw InputError(at2 + col + "'" + shown(f) + "' is not a number");
    if (r.ec == std::errc::result_out_of_range)
      throw InputError(at2 + col + "'" + shown(f) + "' is out of the range of a double");
    if (c == 0 && !std::isfinite(v)) throw InputError(at2 + col + "time " + shown(f) + " is not a finite number");
  }
  return names;
}

std::vector<std::string> read_log_signals(const std::filesystem::path& csv) {
  // No size cap: the log is streamed to the page, never held (see the header).
  (void)check_input_file(csv, "log", std::numeric_limits<std::uintmax_t>::max());
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw InputError(csv.string() + ": cannot open the log");
  return read_log_signals(in, csv.string());
}

}  // namespace pamctl::live
