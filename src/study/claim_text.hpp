#pragma once
/// @file claim_text.hpp
/// The wording of the claims' evidence and verdicts (claims.cpp, rig_claims.cpp): numbers as the
/// report prints them, windows, and `Parts`, the statements a verdict is made of.

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/report/markdown.hpp"
#include "pamctl/study/reproduce.hpp"

namespace pamctl::claim_text {

inline std::string fmt(double v) { return format_number(v); }
inline std::string pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f %%", 100.0 * v);
  return b;
}
inline std::string pct1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100.0 * v);
  return b;
}
inline std::string win(double from, double to) { return "t ∈ [" + fmt(from) + ", " + fmt(to) + "] s"; }

inline double worst(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}
inline double sum(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  return m;
}
inline std::string pair(const std::vector<double>& v) {
  return v.size() >= 2 ? fmt(v[0]) + " / " + fmt(v[1]) : fmt(worst(v));
}

/// "a vs b" with as many significant digits as it takes to tell them apart (3 to 6), or "both a".
inline std::string vs(double a, double b) {
  for (int d = 3; d <= 6; ++d)
    if (format_number(a, d) != format_number(b, d)) return format_number(a, d) + " vs " + format_number(b, d);
  return "both " + fmt(a);
}

/// "a / b" as "a / b× lower" wording: how many times x is below y.
inline std::string times(double x, double y) { return fmt(y / std::max(x, 1e-300)) + "×"; }

/// Parts of a claim: each a statement that holds or not; the mark is ✓ when all hold, ✗ when
/// none does, partly otherwise, and the verdict lists which hold and which do not.
struct Parts {
  std::vector<std::pair<bool, std::string>> list;
  void add(bool ok, std::string what) { list.emplace_back(ok, std::move(what)); }
  [[nodiscard]] std::string mark() const {
    std::size_t n = 0;
    for (const auto& p : list) n += p.first ? 1 : 0;
    return list.empty() || n == 0 ? kClaimRefuted : n == list.size() ? kClaimConfirmed : kClaimPartly;
  }
  [[nodiscard]] std::string text() const {
    std::string yes, no;
    for (const auto& [ok, w] : list) (ok ? yes : no) += ((ok ? yes : no).empty() ? "" : "; ") + w;
    if (no.empty()) return yes;
    if (yes.empty()) return no;
    return "holds: " + yes + ". Does not hold: " + no;
  }
  void judge(Claim& c) const {
    c.mark = mark();
    c.verdict = claim_verdict(c.mark, text());
  }
};

}  // namespace pamctl::claim_text
