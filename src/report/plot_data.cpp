/// @file plot_data.cpp
/// Data blocks for gnuplot scripts and the thinning of a line to its figure's pixel columns
/// (report/plot_data.hpp).

#include "pamctl/report/plot_data.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace pamctl {

std::vector<std::size_t> every_nth_row(std::size_t n, unsigned every) {
  std::vector<std::size_t> rows;
  const std::size_t step = std::max(1u, every);
  rows.reserve(n / step + 1);
  for (std::size_t r = step - 1; r < n; r += step) rows.push_back(r);
  return rows;
}

namespace {

void check_rows(const std::vector<double>& x, const std::vector<double>& y, const std::vector<std::size_t>& rows,
                const char* what) {
  const std::size_t n = std::min(x.size(), y.size());
  for (const std::size_t r : rows)
    if (r >= n && r != kDataBreak)
      throw std::invalid_argument(std::string(what) + ": row " + std::to_string(r) + " is out of range (" +
                                  std::to_string(n) + " points)");
}

/// Appends to `out` the points of one column, rows[a, b): first, lowest, highest, last (in order, once each).
void keep_column(const std::vector<double>& x, const std::vector<double>& y, const std::vector<std::size_t>& rows,
                 std::size_t a, std::size_t b, std::vector<std::size_t>& out) {
  std::size_t lo = a, hi = a;
  for (std::size_t k = a; k < b; ++k) {
    if (!std::isfinite(x[rows[k]]) || !std::isfinite(y[rows[k]])) {  // gnuplot breaks the line: keep it as it is
      out.insert(out.end(), rows.begin() + static_cast<std::ptrdiff_t>(a),
                 rows.begin() + static_cast<std::ptrdiff_t>(b));
      return;
    }
    if (y[rows[k]] < y[rows[lo]]) lo = k;
    if (y[rows[k]] > y[rows[hi]]) hi = k;
  }
  std::size_t keep[4] = {a, std::min(lo, hi), std::max(lo, hi), b - 1};
  for (std::size_t i = 0; i < 4; ++i)
    if (i == 0 || keep[i] != keep[i - 1]) out.push_back(rows[keep[i]]);
}

}  // namespace

std::vector<std::size_t> decimate_line(const std::vector<double>& x, const std::vector<double>& y,
                                       const std::vector<std::size_t>& rows, std::size_t columns) {
  check_rows(x, y, rows, "decimate_line");
  if (columns == 0 || rows.size() <= 4 * columns) return rows;
  const double x0 = x[rows.front()], x1 = x[rows.back()];
  if (!(std::isfinite(x0) && std::isfinite(x1) && x1 > x0)) return rows;
  const double per = static_cast<double>(columns) / (x1 - x0);
  auto column_of = [&](std::size_t k) {
    const double v = x[rows[k]];
    if (!std::isfinite(v)) return std::size_t{0};  // kept with its neighbours' column
    return std::min(columns - 1, static_cast<std::size_t>(std::max(0.0, (v - x0) * per)));
  };
  std::vector<std::size_t> out;
  out.reserve(4 * columns + 8);
  std::size_t a = 0;
  while (a < rows.size()) {
    const std::size_t c = column_of(a);
    std::size_t b = a + 1;
    while (b < rows.size() && (column_of(b) == c || !std::isfinite(x[rows[b]]))) ++b;
    keep_column(x, y, rows, a, b, out);
    a = b;
  }
  return out;
}

std::vector<std::size_t> clip_path(const std::vector<double>& x, const std::vector<double>& y,
                                   const std::vector<std::size_t>& rows, double x0, double x1, double y0, double y1) {
  check_rows(x, y, rows, "clip_path");
  std::vector<std::size_t> out;
  std::size_t last = kDataBreak;
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
    const std::size_t p = rows[k], q = rows[k + 1];
    if (p == kDataBreak || q == kDataBreak) continue;
    const bool meets = std::max(x[p], x[q]) >= x0 && std::min(x[p], x[q]) <= x1 && std::max(y[p], y[q]) >= y0 &&
                       std::min(y[p], y[q]) <= y1;  // false for a non-finite end
    if (!meets) continue;
    if (last != p) {
      if (!out.empty()) out.push_back(kDataBreak);
      out.push_back(p);
    }
    out.push_back(q);
    last = q;
  }
  return out;
}

std::string gnuplot_datablock(const std::string& name, const std::vector<const std::vector<double>*>& columns,
                              const std::vector<std::size_t>& rows) {
  const bool ident = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                     std::all_of(name.begin(), name.end(),
                                 [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
  if (!ident)
    throw std::invalid_argument("gnuplot_datablock: '" + name + "' is not a data block name (letters, digits, _)");
  std::size_t n = std::numeric_limits<std::size_t>::max();
  for (const auto* c : columns) n = std::min(n, c->size());
  std::string s = "$" + name + " << EOD\n";
  s.reserve(s.size() + rows.size() * columns.size() * 24 + 8);
  char b[32];
  for (const std::size_t r : rows) {
    if (r == kDataBreak) {
      s += '\n';
      continue;
    }
    if (r >= n)
      throw std::invalid_argument("gnuplot_datablock: row " + std::to_string(r) + " is out of range (" +
                                  std::to_string(n) + " rows)");
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) s += ' ';
      const double v = (*columns[c])[r];
      if (!std::isfinite(v)) {  // undefined for gnuplot, as in a log it reads
        s += "NaN";
        continue;
      }
      const auto res = std::to_chars(b, b + sizeof b, v);
      s.append(b, res.ptr);
    }
    s += '\n';
  }
  return s + "EOD\n";
}

}  // namespace pamctl
