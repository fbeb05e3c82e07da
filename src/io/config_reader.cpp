#include "pamctl/io/config_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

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

// ---- unknown keys: look-alike characters, near misses, keys given in the wrong section ----------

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

// A text with its look-alike characters replaced by the ASCII they pass for, and a note on the
// first non-ASCII character ("" when the text is plain ASCII).
struct Folded {
  std::string ascii, note;
};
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

// Optimal string alignment distance (edits, adjacent transpositions), ignoring letter case.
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

// Edits a misspelling of `known` may have: none on keys of up to 3 characters (only letter
// case), one up to 5, two beyond; always fewer than half the shorter word.
bool near_miss(const std::string& typed, const std::string& known, std::size_t& distance) {
  if (typed.size() > known.size() + 2 || known.size() > typed.size() + 2)
    return false;  // >= 3 edits (and a long key costs nothing)
  const std::size_t len = std::min(typed.size(), known.size());
  const std::size_t allowed = len <= 3 ? 0 : len <= 5 ? 1 : 2;
  distance = edit_distance(typed, known);
  return distance <= allowed && 2 * distance < len;
}

// "plant.disturbances[2].start" -> "plant.disturbances[].start" (the catalogue's form).
std::string catalogue_form(const std::string& path) {
  std::string out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    out += path[i];
    if (path[i] == '[')
      while (i + 1 < path.size() && std::isdigit(static_cast<unsigned char>(path[i + 1]))) ++i;
  }
  return out;
}

// While a KeyCatalogue runs its probe on this thread: where every key read is recorded.
thread_local std::vector<std::string>* t_record = nullptr;
}  // namespace

const std::vector<std::string>& KeyCatalogue::paths() const {
  std::call_once(once_, [this] {
    std::vector<std::string> rec;
    struct Recording {
      explicit Recording(std::vector<std::string>* r) { t_record = r; }
      ~Recording() { t_record = nullptr; }
    } on(&rec);
    probe_();
    std::sort(rec.begin(), rec.end());
    rec.erase(std::unique(rec.begin(), rec.end()), rec.end());
    paths_ = std::move(rec);
  });
  return paths_;
}

void ConfigSection::mark(const std::string& key) {
  read_.push_back(key);
  if (t_record) t_record->push_back(catalogue_form(key_path(key)));
}

std::string ConfigSection::unknown_key_hint(const std::string& key, const std::vector<std::string>& known) const {
  const Folded f = fold_look_alikes(key);
  std::string out = f.note.empty() ? "" : "; the key " + f.note;
  // 1. a near miss among this section's keys (or the same key, once the look-alikes are read as ASCII)
  std::vector<std::string> hints;
  std::size_t best = std::string::npos, d = 0;
  for (const auto& k : known)
    if (near_miss(f.ascii, k, d) && d < best) {
      best = d;
      hints.assign(1, key_path(k));
    }
  // 2. sections where a key of this name belongs (the catalogue; not while it is being built, and
  // not when the key is one of this section's but for letter case or look-alike characters)
  if (catalogue_ && !t_record && best != 0) {
    std::vector<std::string> exact, close;
    std::size_t close_d = std::string::npos;
    try {
      const std::string here = catalogue_form(path_);
      const auto& all = catalogue_->paths();
      const std::string mine = catalogue_form(key_path(f.ascii));
      if (std::binary_search(all.begin(), all.end(), mine)) {  // read here, but with other settings
        const bool typed = std::find(known.begin(), known.end(), "type") != known.end();
        return out + "; '" + key_path(f.ascii) + "' is a key of this section only with " +
               (typed ? "another '" + key_path("type") + "'" : "other settings");
      }
      for (const auto& p : all) {
        const std::size_t dot = p.rfind('.');
        const std::string parent = dot == std::string::npos ? "" : p.substr(0, dot);
        const std::string leaf = dot == std::string::npos ? p : p.substr(dot + 1);
        if (parent == here) continue;
        if (leaf == f.ascii) {
          exact.push_back(p);
        } else if (near_miss(f.ascii, leaf, d) && d <= close_d) {
          if (d < close_d) close.clear();
          close_d = d;
          close.push_back(p);
        }
      }
    } catch (const std::exception&) {  // a probe bug (tested) must not hide the unknown-key error
    }
    auto& other = exact.empty() && hints.empty() ? close : exact;
    // Shallow paths first, entries of lists after plain keys: 'simulation.duration' before
    // 'plant.disturbances[].duration'.
    const auto depth = [](const std::string& p) {
      return std::count(p.begin(), p.end(), '.') + std::count(p.begin(), p.end(), '[');
    };
    std::stable_sort(other.begin(), other.end(),
                     [&](const std::string& a, const std::string& b) { return depth(a) < depth(b); });
    hints.insert(hints.end(), other.begin(), other.end());
  }
  if (hints.empty()) return out;
  constexpr std::size_t kShown = 3;
  out += "; did you mean";
  for (std::size_t i = 0; i < hints.size() && i < kShown; ++i)
    out += std::string(i == 0 ? " '" : i + 1 == std::min(hints.size(), kShown) ? " or '" : ", '") + hints[i] + "'";
  if (hints.size() > kShown) out += " (or " + std::to_string(hints.size() - kShown) + " more places)";
  return out + "?";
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
      const Folded f = fold_look_alikes(v);
      const bool look_alike = std::find(allowed.begin(), allowed.end(), f.ascii) != allowed.end();
      fail(key, "expected one of " + list + " (got " + scalar_text(n) + ")" +
                    (f.note.empty() ? "" : "; the value " + f.note) +
                    (look_alike ? "; did you mean '" + f.ascii + "'?" : ""));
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
                       unknown_key_hint(k, known));
    }
  }
}

}  // namespace pamctl
