#include "pamctl/text_hints.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace pamctl {

namespace {

// Non-ASCII characters that pass for ASCII in a key: Cyrillic and Greek look-alikes of Latin
// letters, invisible characters and typographic dashes. `ascii` is what a reader sees.
struct Confusable {
  char32_t cp;
  const char* ascii;
  const char* name;
};
constexpr Confusable kConfusables[] = {
    {0x0410, "A", "CYRILLIC CAPITAL LETTER A"},
    {0x0412, "B", "CYRILLIC CAPITAL LETTER VE"},
    {0x0415, "E", "CYRILLIC CAPITAL LETTER IE"},
    {0x041A, "K", "CYRILLIC CAPITAL LETTER KA"},
    {0x041C, "M", "CYRILLIC CAPITAL LETTER EM"},
    {0x041D, "H", "CYRILLIC CAPITAL LETTER EN"},
    {0x041E, "O", "CYRILLIC CAPITAL LETTER O"},
    {0x0420, "P", "CYRILLIC CAPITAL LETTER ER"},
    {0x0421, "C", "CYRILLIC CAPITAL LETTER ES"},
    {0x0422, "T", "CYRILLIC CAPITAL LETTER TE"},
    {0x0425, "X", "CYRILLIC CAPITAL LETTER HA"},
    {0x0430, "a", "CYRILLIC SMALL LETTER A"},
    {0x0435, "e", "CYRILLIC SMALL LETTER IE"},
    {0x043E, "o", "CYRILLIC SMALL LETTER O"},
    {0x0440, "p", "CYRILLIC SMALL LETTER ER"},
    {0x0441, "c", "CYRILLIC SMALL LETTER ES"},
    {0x0443, "y", "CYRILLIC SMALL LETTER U"},
    {0x0445, "x", "CYRILLIC SMALL LETTER HA"},
    {0x0455, "s", "CYRILLIC SMALL LETTER DZE"},
    {0x0456, "i", "CYRILLIC SMALL LETTER BYELORUSSIAN-UKRAINIAN I"},
    {0x0458, "j", "CYRILLIC SMALL LETTER JE"},
    {0x04BB, "h", "CYRILLIC SMALL LETTER SHHA"},
    {0x04CF, "l", "CYRILLIC SMALL LETTER PALOCHKA"},
    {0x0501, "d", "CYRILLIC SMALL LETTER KOMI DE"},
    {0x051B, "q", "CYRILLIC SMALL LETTER QA"},
    {0x051D, "w", "CYRILLIC SMALL LETTER WE"},
    {0x0391, "A", "GREEK CAPITAL LETTER ALPHA"},
    {0x0392, "B", "GREEK CAPITAL LETTER BETA"},
    {0x0395, "E", "GREEK CAPITAL LETTER EPSILON"},
    {0x0396, "Z", "GREEK CAPITAL LETTER ZETA"},
    {0x0397, "H", "GREEK CAPITAL LETTER ETA"},
    {0x0399, "I", "GREEK CAPITAL LETTER IOTA"},
    {0x039A, "K", "GREEK CAPITAL LETTER KAPPA"},
    {0x039C, "M", "GREEK CAPITAL LETTER MU"},
    {0x039D, "N", "GREEK CAPITAL LETTER NU"},
    {0x039F, "O", "GREEK CAPITAL LETTER OMICRON"},
    {0x03A1, "P", "GREEK CAPITAL LETTER RHO"},
    {0x03A4, "T", "GREEK CAPITAL LETTER TAU"},
    {0x03A5, "Y", "GREEK CAPITAL LETTER UPSILON"},
    {0x03A7, "X", "GREEK CAPITAL LETTER CHI"},
    {0x03B1, "a", "GREEK SMALL LETTER ALPHA"},
    {0x03B9, "i", "GREEK SMALL LETTER IOTA"},
    {0x03BA, "k", "GREEK SMALL LETTER KAPPA"},
    {0x03BD, "v", "GREEK SMALL LETTER NU"},
    {0x03BF, "o", "GREEK SMALL LETTER OMICRON"},
    {0x03C1, "p", "GREEK SMALL LETTER RHO"},
    {0x03C5, "u", "GREEK SMALL LETTER UPSILON"},
    {0x03C7, "x", "GREEK SMALL LETTER CHI"},
    {0x0131, "i", "LATIN SMALL LETTER DOTLESS I"},
    {0x00A0, " ", "NO-BREAK SPACE"},
    {0x200B, "", "ZERO WIDTH SPACE"},
    {0xFEFF, "", "ZERO WIDTH NO-BREAK SPACE (byte order mark)"},
    {0x2010, "-", "HYPHEN"},
    {0x2011, "-", "NON-BREAKING HYPHEN"},
    {0x2013, "-", "EN DASH"},
    {0x2212, "-", "MINUS SIGN"},
};

// Decodes the UTF-8 sequence at s[i]; returns its length in bytes, 0 when it is not valid UTF-8.
std::size_t utf8_at(const std::string& s, std::size_t i, char32_t& cp) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned c = b(i);
  const std::size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (len == 0 || i + len > s.size()) return 0;
  cp = len == 1 ? c : c & (0x7Fu >> len);
  for (std::size_t k = 1; k < len; ++k) {
    if ((b(i + k) >> 6) != 0x2) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3Fu);
  }
  const char32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
  return cp < min[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF) ? 0 : len;
}

std::string code_point(char32_t cp) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(cp));
  return buf;
}

}  // namespace

Folded fold_look_alikes(const std::string& s) {
  Folded f;
  std::size_t pos = 0;  // in characters
  for (std::size_t i = 0; i < s.size(); ++pos) {
    char32_t cp = 0;
    const std::size_t len = utf8_at(s, i, cp);
    if (len == 1) {
      f.ascii += s[i++];
      continue;
    }
    const Confusable* c = nullptr;
    for (const auto& k : kConfusables)
      if (len && k.cp == cp) c = &k;
    if (f.note.empty()) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(s[i])));
      f.note = len == 0 ? std::string("contains byte ") + hex + ", which is not UTF-8 text,"
                        : "contains non-ASCII character " + code_point(cp) +
                              (c ? std::string(" (") + c->name +
                                       (*c->ascii ? std::string(", looks like '") + c->ascii + "'" : "") + ")"
                                 : "");
      f.note += " at position " + std::to_string(pos) + " (counting from 0)";
    }
    if (c)
      f.ascii += c->ascii;
    else
      f.ascii.append(s, i, std::max<std::size_t>(len, 1));
    i += std::max<std::size_t>(len, 1);
  }
  return f;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = lower(a[i - 1]) == lower(b[j - 1]);
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same ? 0 : 1)});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

bool near_miss(const std::string& typed, const std::string& known, std::size_t& distance) {
  if (typed.size() > known.size() + 2 || known.size() > typed.size() + 2)
    return false;  // >= 3 edits (and a long key costs nothing)
  const std::size_t len = std::min(typed.size(), known.size());
  const std::size_t allowed = len <= 3 ? 0 : len <= 5 ? 1 : 2;
  distance = edit_distance(typed, known);
  return distance <= allowed && 2 * distance < len;
}

std::string value_hint(const std::string& typed, const std::vector<std::string>& allowed) {
  const Folded f = fold_look_alikes(typed);
  std::string out = f.note.empty() ? "" : "; the value " + f.note;
  std::vector<std::string> best;
  std::size_t best_d = std::string::npos, d = 0;
  for (const auto& a : allowed) {
    if (a == f.ascii) {
      d = 0;
    } else if (!near_miss(f.ascii, a, d)) {
      // a prefix of a longer name ("eafsm" of "eafsmc") or the name with a suffix
      const bool prefix = f.ascii.size() >= 3 && (a.rfind(f.ascii, 0) == 0 || f.ascii.rfind(a, 0) == 0);
      if (!prefix) continue;
      d = a.size() > f.ascii.size() ? a.size() - f.ascii.size() : f.ascii.size() - a.size();
      if (d > 3) continue;
    }
    if (d < best_d) {
      best_d = d;
      best.clear();
    }
    if (d == best_d) best.push_back(a);
  }
  if (best.empty()) return out;
  out += "; did you mean '" + best[0] + "'";
  for (std::size_t i = 1; i < best.size() && i < 3; ++i) out += " or '" + best[i] + "'";
  return out + "?";
}

}  // namespace pamctl
