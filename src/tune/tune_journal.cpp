/// @file tune_journal.cpp
/// history.csv and journal.csv of a tuning (tune_journal.hpp).

#include "tune_journal.hpp"

#include <fstream>

#include "../io/csv_fields.hpp"
#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"

namespace fs = std::filesystem;

namespace pamctl::tune::detail {

using io::csv_field;
using io::csv_split;
using io::exact;

std::string csv_header(const Tuning& t) {
  std::string h = "eval";
  for (const auto& v : t.variables) h += ",unit:" + v.name();
  for (const auto& v : t.variables) h += "," + v.name();
  h += ",objective,feasible";
  for (const auto& c : t.constraint_names()) h += ",c:" + c;
  for (const auto& c : t.cases) {
    h += "," + c.name + ".status," + c.name + ".reason," + c.name + ".cost";
    for (std::size_t j = 0; j < t.dof; ++j) h += "," + c.name + ".rmse_j" + std::to_string(j + 1);
    for (std::size_t j = 0; j < t.dof; ++j) h += "," + c.name + ".max_abs_e_j" + std::to_string(j + 1);
    h += "," + c.name + ".saturated_share";
  }
  return h;
}

std::string csv_row(const Tuning& t, std::size_t k, const Evaluation& e) {
  std::string r = std::to_string(k);
  for (const double x : e.x) r += "," + exact(x);
  for (std::size_t i = 0; i < e.x.size(); ++i) r += "," + exact(t.variables[i].value(e.x[i]));
  r += "," + exact(e.objective) + "," + (e.feasible() ? "1" : "0");
  for (const double c : e.constraints) r += "," + exact(c);
  for (const auto& c : e.cases) {
    r += "," + csv_field(c.status) + "," + csv_field(c.reason) + "," + exact(c.cost);
    for (std::size_t j = 0; j < t.dof; ++j) r += "," + (c.rmse.empty() ? std::string() : exact(c.rmse[j]));
    for (std::size_t j = 0; j < t.dof; ++j) r += "," + (c.max_abs_e.empty() ? std::string() : exact(c.max_abs_e[j]));
    r += "," + exact(c.saturated_share);
  }
  return r;
}

namespace {

double parse_number(const std::string& s, const std::string& where) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size()) throw InputError(where + ": '" + s + "' is not a number");
  return v;
}

}  // namespace

std::vector<Evaluation> read_journal(const Tuning& t, const fs::path& f) {
  // A journal holds at most max_evaluations rows of a fixed width: the caps follow from the file.
  const std::size_t n = t.variables.size(), m = t.constraint_count();
  const std::size_t per_case = 4 + 2 * t.dof, width = 1 + 2 * n + 2 + m + per_case * t.cases.size();
  const std::size_t max_line = 64 * 1024 + 96 * width;
  check_input_file(f, "tuning journal", static_cast<std::uintmax_t>(max_line) * (t.max_evaluations + 1));
  std::ifstream in(f, std::ios::binary);
  if (!in) throw InputError(f.string() + ": cannot open the tuning journal");
  std::string line;
  if (read_line(in, line, max_line) != LineRead::Ok || line != csv_header(t))
    throw InputError(f.string() + ":1: the journal's columns are not this tuning's (file or cases changed)");
  std::vector<Evaluation> out;
  for (std::size_t ln = 2;; ++ln) {
    const LineRead got = read_line(in, line, max_line);
    if (got == LineRead::End) break;
    const std::string where = f.string() + ":" + std::to_string(ln);
    if (got == LineRead::TooLong)
      throw InputError(where + ": a journal row longer than " + std::to_string(max_line) + " characters");
    bool ok = true;
    const auto fields = csv_split(line, ok);
    // The last row, cut short by a process that was stopped while writing it: not evaluated.
    if (in.eof() && (!ok || fields.size() != width)) break;
    if (out.size() >= t.max_evaluations)
      throw InputError(where + ": more rows than the tuning's max_evaluations (" + std::to_string(t.max_evaluations) +
                       ")");
    if (!ok || fields.size() != width)
      throw InputError(where + ": a malformed journal row (" + std::to_string(fields.size()) + " fields, expected " +
                       std::to_string(width) + ")");
    if (fields[0] != std::to_string(out.size()))
      throw InputError(where + ": evaluation " + fields[0] + " out of order");
    std::vector<double> x;
    for (std::size_t i = 0; i < n; ++i) x.push_back(parse_number(fields[1 + i], where));
    std::vector<CaseResult> cases;
    std::size_t p = 1 + 2 * n + 2 + m;
    for (std::size_t c = 0; c < t.cases.size(); ++c) {
      CaseResult r;
      r.status = fields[p];
      r.reason = fields[p + 1];
      r.cost = parse_number(fields[p + 2], where);
      const bool metrics = !fields[p + 3].empty();
      for (std::size_t j = 0; j < t.dof && metrics; ++j) r.rmse.push_back(parse_number(fields[p + 3 + j], where));
      for (std::size_t j = 0; j < t.dof && metrics; ++j)
        r.max_abs_e.push_back(parse_number(fields[p + 3 + t.dof + j], where));
      r.saturated_share = parse_number(fields[p + 3 + 2 * t.dof], where);
      cases.push_back(std::move(r));
      p += per_case;
    }
    Evaluation e = combine(t, x, cases);
    if (exact(e.objective) != fields[1 + 2 * n])
      throw InputError(where + ": the objective does not follow from the row's case results");
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace pamctl::tune::detail
