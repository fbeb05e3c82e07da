#include "pamctl/sim/log.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "pamctl/error.hpp"

namespace pamctl {

SignalLog::SignalLog(std::vector<std::string> names) : names_(std::move(names)) {}

void SignalLog::append(std::span<const double> row) {
  if (row.size() != names_.size()) throw std::invalid_argument("SignalLog::append: row size mismatch");
  data_.insert(data_.end(), row.begin(), row.end());
}

std::size_t SignalLog::index(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return i;
  std::string known;
  for (const auto& n : names_) known += (known.empty() ? "" : ", ") + n;
  throw std::out_of_range("no signal '" + name + "' in log (signals: " + known + ")");
}

bool SignalLog::has(const std::string& name) const noexcept {
  for (const auto& n : names_)
    if (n == name) return true;
  return false;
}

std::vector<double> SignalLog::column(const std::string& name) const {
  const std::size_t c = index(name);
  std::vector<double> out(rows());
  for (std::size_t r = 0; r < out.size(); ++r) out[r] = at(r, c);
  return out;
}

void SignalLog::append_csv_header(std::string& out, const std::vector<std::string>& names) {
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (c) out.push_back(',');
    out += names[c];
  }
  out.push_back('\n');
}

void SignalLog::append_csv_row(std::string& out, std::span<const double> row) {
  constexpr std::size_t kMaxValue = 32;  // to_chars of a double needs at most 24 characters
  char buf[kMaxValue];
  for (std::size_t c = 0; c < row.size(); ++c) {
    if (c) out.push_back(',');
    const auto res = std::to_chars(buf, buf + sizeof buf, row[c]);
    out.append(buf, res.ptr);
  }
  out.push_back('\n');
}

void SignalLog::write_csv(const std::filesystem::path& file) const {
  // Shortest round-trip text for every value (std::to_chars), formatted into a 256 KiB buffer
  // that stays in cache and is written whenever it fills (no buffer of the whole file).
  std::FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + file.string());
  constexpr std::size_t kChunk = std::size_t{1} << 18;
  std::string out;
  out.reserve(kChunk + 4096);
  bool ok = true;
  auto flush = [&] {
    ok = ok && std::fwrite(out.data(), 1, out.size(), f) == out.size();
    out.clear();
  };
  append_csv_header(out, names_);
  const std::size_t n = names_.size();
  for (std::size_t r = 0; r < rows(); ++r) {
    append_csv_row(out, std::span<const double>(data_.data() + r * n, n));
    if (out.size() >= kChunk) flush();
  }
  flush();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("error writing " + file.string());
}

SignalLog SignalLog::read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open log");
  std::string line;
  if (!std::getline(in, line)) throw InputError(file.string() + ":1: empty log file");
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) names.push_back(cell);
  }
  SignalLog log(names);
  std::vector<double> row(names.size());
  std::size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::size_t c = 0;
    const char* p = line.data();
    const char* end = line.data() + line.size();
    while (p <= end && c < row.size()) {
      const auto res = std::from_chars(p, end, row[c]);
      if (res.ec != std::errc{}) throw InputError(file.string() + ":" + std::to_string(lineno) + ": not a number");
      p = res.ptr + 1;
      ++c;
    }
    if (c != row.size()) throw InputError(file.string() + ":" + std::to_string(lineno) + ": wrong cell count");
    log.append(row);
  }
  return log;
}

}  // namespace pamctl
