/// @file campaign.cpp
/// Campaign files, seeds, the scenario of a run, and the CSV row (campaign.hpp, docs/campaigns.md).
/// Nothing here simulates (run_campaign_index is in campaign_run.cpp), so the reader can be fuzzed
/// on its own (fuzz/fuzz_campaign.cpp).

#include "pamctl/study/campaign.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "../io/csv_fields.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/result_name.hpp"
#include "pamctl/params.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

// Counts larger than these are typos, not plans; each is checked before anything of that size
// is made.
constexpr std::size_t kMaxRuns = 10'000'000;       // grid points × samples × controllers
constexpr std::size_t kMaxGridPoints = 1'000'000;  // the product of the grid parameters' counts
constexpr std::size_t kMaxPoints = 100'000;        // points of a linspace / logspace
constexpr std::size_t kMaxListValues = 10'000;     // values listed in one choice / grid (any list of the file)
constexpr std::size_t kMaxOtherValues = 100;       // different words or lists in all choices and grids
constexpr std::size_t kMaxParameters = 100;        // varied keys
constexpr std::size_t kMaxNodes = 50'000;          // YAML values in the file (its tree: ~0.5 kB each)
constexpr double kMaxMagnitude = 1e300;            // |numbers| of a distribution (its width stays finite)

// A listed value that is a number as the scenario reader reads one (the whole text), finite.
bool list_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

std::string count_text(std::size_t n) {  // 100000 → "100 000"
  std::string s = std::to_string(n);
  for (std::size_t i = s.size(); i > 3; i -= 3) s.insert(i - 3, " ");
  return s;
}

std::string line_prefix(const std::string& source, const YAML::Node& n) {
  const auto m = n.Mark();
  return m.is_null() ? source + ": " : source + ":" + std::to_string(m.line + 1) + ": ";
}

// A YAML value as one line of flow text ("0.7", "[1, 2]", "levant").
std::string flow_text(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Flow << n;
  return e.c_str();
}

// One segment of a key path: a name and, for "name[i]", an index into the list it holds.
struct Segment {
  std::string name;
  std::optional<std::size_t> index;
};

std::vector<Segment> split_path(const std::string& path) {
  std::vector<Segment> out;
  std::size_t a = 0;
  for (;;) {
    const std::size_t b = std::min(path.find('.', a), path.size());
    std::string seg = path.substr(a, b - a);
    Segment s;
    if (const std::size_t lb = seg.find('['); lb != std::string::npos) {
      const std::size_t rb = seg.find(']', lb);
      const std::string digits = rb == std::string::npos ? "" : seg.substr(lb + 1, rb - lb - 1);
      if (rb != seg.size() - 1 || digits.empty() || digits.size() > 6 ||
          !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        throw InputError("'" + path + "': a list index is written name[i] with i = 0, 1, … (got '" + seg + "')");
      s.index = std::stoul(digits);
      seg = seg.substr(0, lb);
    }
    if (seg.empty() || seg.find_first_of(" \t[]{},:#") != std::string::npos)
      throw InputError("'" + path + "': not a key path (keys joined by '.', e.g. plant.muscle.force_scale)");
    s.name = seg;
    out.push_back(std::move(s));
    if (b == path.size()) break;
    a = b + 1;
  }
  return out;
}

// Sets `path` in a scenario document (creating mappings on the way; a new key is then judged by
// the scenario reader, which names it when it is unknown).
void set_path(YAML::Node root, const std::string& path, const std::string& value) {
  const std::vector<Segment> segs = split_path(path);
  YAML::Node node = root;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const bool last = i + 1 == segs.size();
    if (!node.IsMap() && node.IsDefined() && !node.IsNull())
      throw InputError("'" + path + "': '" + segs[i].name + "' is inside a value that is not a mapping");
    YAML::Node child = node[segs[i].name];
    if (segs[i].index) {
      if (!child.IsSequence())
        throw InputError("'" + path + "': '" + segs[i].name + "' does not hold a list here, so [" +
                         std::to_string(*segs[i].index) + "] selects nothing");
      if (*segs[i].index >= child.size())
        throw InputError("'" + path + "': index " + std::to_string(*segs[i].index) + " is past the end of '" +
                         segs[i].name + "' (" + std::to_string(child.size()) + " entries: 0 to " +
                         std::to_string(child.size() - 1) + ")");
      if (last) {
        child[*segs[i].index] = YAML::Load(value);
        return;
      }
      node.reset(child[*segs[i].index]);  // reset: `node = x` would overwrite the node's content
    } else {
      if (last) {
        node[segs[i].name] = YAML::Load(value);
        return;
      }
      node.reset(child);
    }
  }
}

Scenario apply_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                        const std::string& source, const std::string& name) {
  return apply_scenario_settings(s, settings, source, name);
}

// The base with each controller switched in, parsed once per call site.
Scenario base_scenario(const Campaign& c) {
  return parse_scenario(c.base_yaml, "campaign " + c.name + " (base scenario " + c.base_name + ")", c.base_dir,
                        c.base_name);
}

double unit_uniform(std::uint64_t& state) {  // [0, 1) with 53 bits, from splitmix64
  state += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// A standard normal draw (Box–Muller, one of the pair): written out rather than
// std::normal_distribution so that the draws are the same with every standard library.
double standard_normal(std::uint64_t& state) {
  const double u1 = 1.0 - unit_uniform(state);  // (0, 1]
  const double u2 = unit_uniform(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

std::string draw(const CampaignParameter& p, std::uint64_t seed) {
  std::uint64_t st = seed;
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      return number_text(p.a + (p.b - p.a) * unit_uniform(st));
    case CampaignParameter::Kind::Choice:
      return p.values[std::min(p.values.size() - 1,
                               static_cast<std::size_t>(unit_uniform(st) * static_cast<double>(p.values.size())))];
    case CampaignParameter::Kind::Normal:
    case CampaignParameter::Kind::LogNormal:
      // Truncation by rejection; parse_campaign made sure the bounds hold ≥ 1e-6 of the mass.
      for (int k = 0; k < 100'000'000; ++k) {
        const double z = standard_normal(st);
        const double v = p.kind == CampaignParameter::Kind::Normal ? p.a + p.b * z : p.a * std::exp(p.b * z);
        if (v >= p.lo && v <= p.hi) return number_text(v);
      }
      throw NumericalError("campaign parameter '" + p.path + "': no draw inside the truncation bounds");
    case CampaignParameter::Kind::Grid:
      break;
  }
  throw std::logic_error("draw: grid parameters are not drawn");
}

std::string kind_name(CampaignParameter::Kind k) {
  switch (k) {
    case CampaignParameter::Kind::Uniform:
      return "uniform";
    case CampaignParameter::Kind::Normal:
      return "normal";
    case CampaignParameter::Kind::LogNormal:
      return "log_normal";
    case CampaignParameter::Kind::Choice:
      return "choice";
    case CampaignParameter::Kind::Grid:
      return "grid";
  }
  return "?";
}

// ---- the reader ---------------------------------------------------------------------------------

// The file's YAML values counted as the parser streams them, before any tree is built: yaml-cpp
// spends about half a kilobyte per value, so a 1 MiB file of "1," would be a 300 MB tree before a
// list's length could be checked. Refuses a list of more than kMaxListValues entries (at its
// line) and a file of more than kMaxNodes values; polls the interrupt flag.
// Entries of flow collections ([a, b, …], {k: v, …}) counted in the text itself, before yaml-cpp
// reads it: its scanner holds every token of a flow collection that could still be a mapping
// key (~270 bytes each) until the collection closes, so NodeCounter alone would see the first
// entry of a 500 000-entry list only after 140 MB. Quotes and comments are skipped; an
// approximate count (a plain scalar with a quote inside) only weakens this guard, not the exact
// count of NodeCounter that follows.
void check_flow_entries(const std::string& text, const std::string& source) {
  std::size_t depth = 0, entries = 0, line = 1;
  char prev = '\n';
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '\n') ++line;
    const bool token_start =
        prev == '\n' || prev == ' ' || prev == '\t' || prev == '[' || prev == '{' || prev == ',' || prev == ':';
    if ((ch == '\'' || ch == '"') && token_start) {  // a quoted scalar: to its closing quote
      for (++i; i < text.size(); ++i) {
        if (text[i] == '\n') ++line;
        if (ch == '"' && text[i] == '\\') {
          ++i;
          continue;
        }
        if (text[i] == ch) {
          if (ch == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
            ++i;
            continue;
          }
          break;
        }
      }
    } else if (ch == '#' && (prev == '\n' || prev == ' ' || prev == '\t')) {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (ch == '[' || ch == '{') {
      ++depth;
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    } else if (ch == ',' && depth > 0 && ++entries > kMaxNodes) {
      throw InputError(source + ":" + std::to_string(line) + ": more than " + count_text(kMaxNodes) +
                       " entries in the file's lists [a, b, …] and mappings {k: v, …}; a campaign file holds at "
                       "most " +
                       count_text(kMaxNodes) + " YAML values (a choice or grid lists at most " +
                       count_text(kMaxListValues) + " values; linspace / logspace give up to " +
                       count_text(kMaxPoints) + " points)");
    }
    prev = i < text.size() ? text[i] : prev;
  }
}

class NodeCounter final : public YAML::EventHandler {
 public:
  explicit NodeCounter(const std::string& source) : source_(source) {}
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { value(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { value(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t, const std::string&) override { value(m); }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    value(m);
    open_.push_back({m, 0, true});
  }
  void OnSequenceEnd() override { open_.pop_back(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    value(m);
    open_.push_back({m, 0, false});
  }
  void OnMapEnd() override { open_.pop_back(); }

 private:
  struct Open {
    YAML::Mark mark;
    std::size_t entries;
    bool list;
  };
  std::string at(const YAML::Mark& m) const { return source_ + ":" + std::to_string(m.line + 1) + ": "; }
  void value(const YAML::Mark& m) {
    if (++values_ % 4096 == 0) throw_if_interrupted();
    if (values_ > kMaxNodes)
      throw InputError(at(m) + "the file holds more than " + count_text(kMaxNodes) +
                       " YAML values; a campaign file holds at most " + count_text(kMaxNodes) +
                       " (a choice or grid lists at most " + count_text(kMaxListValues) +
                       " values; linspace / logspace give up to " + count_text(kMaxPoints) + " points)");
    if (!open_.empty() && open_.back().list && ++open_.back().entries > kMaxListValues)
      throw InputError(at(open_.back().mark) + "a list of more than " + count_text(kMaxListValues) +
                       " entries; a choice or grid lists at most " + count_text(kMaxListValues) +
                       " values (linspace / logspace give up to " + count_text(kMaxPoints) + " points)");
  }
  std::string source_;
  std::vector<Open> open_;
  std::size_t values_ = 0;
};

struct Reader {
  std::string source;
  YAML::Node root;

  [[noreturn]] void fail(const YAML::Node& at, const std::string& what) const {
    throw InputError(line_prefix(source, at) + what);
  }
};

// `words`: the different values that are not numbers in the lists read so far (each costs a
// scenario read per controller in the schema check).
CampaignParameter read_parameter(ConfigSection sec, const YAML::Node& node, std::size_t i, const Reader& rd,
                                 std::size_t& words) {
  CampaignParameter p;
  p.line = node.Mark().is_null() ? 0 : node.Mark().line + 1;
  const std::string where = "parameters[" + std::to_string(i) + "]";
  if (!node.IsMap()) rd.fail(node, where + ": a mapping {path: KEY, <distribution>: …} (got " + flow_text(node) + ")");
  p.path = sec.text("path", "");
  if (p.path.empty()) sec.fail("path", "the scenario key to vary, e.g. plant.muscle.force_scale");
  try {
    (void)split_path(p.path);
  } catch (const InputError& e) {
    sec.fail("path", e.what());
  }
  static const std::vector<std::string> kinds{"uniform", "normal",   "log_normal", "choice",
                                              "grid",    "linspace", "logspace"};
  std::vector<std::string> given;
  for (const auto& k : kinds)
    if (sec.has(k)) given.push_back(k);
  if (given.size() != 1) {
    std::string g;
    for (const auto& k : given) g += (g.empty() ? "" : ", ") + k;
    rd.fail(node, where + " ('" + p.path + "'): exactly one of uniform, normal, log_normal, choice, grid, linspace, " +
                      "logspace (got " + (g.empty() ? "none" : g) + ")");
  }
  const std::string k = given.front();
  const auto list_values = [&](const std::string& key) {
    sec.allow(key);
    const YAML::Node v = node[key];
    if (!v.IsSequence() || v.size() == 0)
      sec.fail(key, "a non-empty list of values (got " + (v.IsMap() ? std::string("a mapping") : flow_text(v)) + ")");
    if (v.size() > kMaxListValues)
      sec.fail(key, "at most " + count_text(kMaxListValues) + " values (got " + count_text(v.size()) +
                        "); linspace / logspace give up to " + count_text(kMaxPoints) + " points");
    std::vector<std::string> out;
    out.reserve(v.size());
    std::set<std::string> others;  // each is one scenario read per controller (support_probes)
    for (const auto& e : v) {
      if (out.size() % 4096 == 0) throw_if_interrupted();
      if (!e.IsScalar() && !e.IsSequence())
        sec.fail(key, "values are numbers, words or lists (got " + flow_text(e) + ")");
      out.push_back(flow_text(e));
      double x = 0;
      if (!list_number(out.back(), x) && others.insert(out.back()).second && words + others.size() > kMaxOtherValues)
        sec.fail(key, "the campaign's choices and grids list more than " + count_text(kMaxOtherValues) +
                          " different values that are not numbers (words, lists); at most " +
                          count_text(kMaxOtherValues) + " (numbers: up to " + count_text(kMaxListValues) +
                          " per list)");
    }
    words += others.size();
    return out;
  };
  if (k == "uniform") {
    p.kind = CampaignParameter::Kind::Uniform;
    const auto ab = sec.list("uniform", 2, Range::closed(-kMaxMagnitude, kMaxMagnitude));
    if (!(ab[0] < ab[1]))
      sec.fail("uniform", "[low, high] with low < high (got [" + number_text(ab[0]) + ", " + number_text(ab[1]) + "])");
    p.a = ab[0];
    p.b = ab[1];
  } else if (k == "normal" || k == "log_normal") {
    const bool normal = k == "normal";
    p.kind = normal ? CampaignParameter::Kind::Normal : CampaignParameter::Kind::LogNormal;
    auto d = sec.section(k);
    const Range finite = Range::closed(-kMaxMagnitude, kMaxMagnitude);
    const Range positive{0.0, kMaxMagnitude, true, false};
    p.a = normal ? d.number("mean", 0.0, finite) : d.number("median", 1.0, positive);
    p.b = d.number(normal ? "std" : "sigma", 1.0, positive);
    p.lo = d.number("min", normal ? -1e300 : 0.0, finite);
    p.hi = d.number("max", 1e300, finite);
    if (!(p.lo < p.hi)) d.fail("max", "above min (got min " + number_text(p.lo) + ", max " + number_text(p.hi) + ")");
    const double zl = normal ? (p.lo - p.a) / p.b : (p.lo > 0 ? std::log(p.lo / p.a) / p.b : -1e300);
    const double zh = normal ? (p.hi - p.a) / p.b : std::log(p.hi / p.a) / p.b;
    if (normal_cdf(zh) - normal_cdf(zl) < 1e-6)
      d.fail("min", "the bounds [min, max] hold less than 1e-6 of the distribution: no draw would fall inside");
    d.finish();
  } else if (k == "choice") {
    p.kind = CampaignParameter::Kind::Choice;
    p.values = list_values("choice");
  } else if (k == "grid") {
    p.kind = CampaignParameter::Kind::Grid;
    p.values = list_values("grid");
  } else {
    p.kind = CampaignParameter::Kind::Grid;
    auto d = sec.section(k);
    const Range ends =
        k == "logspace" ? Range{0.0, kMaxMagnitude, true, false} : Range::closed(-kMaxMagnitude, kMaxMagnitude);
    const double from = d.number("from", 0.0, ends);
    const double to = d.number("to", 1.0, ends);
    const long n = d.integer("count", 2, 2, static_cast<long>(kMaxPoints));
    d.finish();
    p.values.reserve(static_cast<std::size_t>(n));
    for (long j = 0; j < n; ++j) {
      if (j % 4096 == 0) throw_if_interrupted();
      const double f = static_cast<double>(j) / static_cast<double>(n - 1);
      p.values.push_back(number_text(k == "logspace" ? from * std::pow(to / from, f) : from + (to - from) * f));
    }
  }
  sec.finish();
  return p;
}

// The values whose acceptance stands for the whole support: the ends (and a middle value, so an
// integer key given a continuous distribution is caught). Of a list: the scenario reader checks
// a number against a range and, for some keys, for being whole, so the smallest and the largest
// number and the first that is not whole stand for every number listed; each different word or
// list is tried once. Without this a list of 100 000 numbers was 100 000 scenario reads per
// controller (minutes); now it is at most three plus the words.
std::vector<std::pair<std::string, std::string>> support_probes(const CampaignParameter& p) {
  std::vector<std::pair<std::string, std::string>> v;  // (what, value)
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      v = {{"its low end", number_text(p.a)},
           {"its high end", number_text(p.b)},
           {"a value inside", number_text(0.5 * (p.a + p.b))}};
      break;
    case CampaignParameter::Kind::Normal:
    case CampaignParameter::Kind::LogNormal: {
      const bool normal = p.kind == CampaignParameter::Kind::Normal;
      v = {{p.lo > (normal ? -1e300 : 0.0)
                ? "its min"
                : (normal ? "its lower tail (-1e300: give min)" : "its lower tail (near 0: give min)"),
            number_text(normal ? p.lo : std::max(p.lo, 1e-300))},
           {p.hi < 1e300 ? "its max" : "its upper tail (1e300: give max)", number_text(p.hi)},
           {normal ? "its mean" : "its median", number_text(p.a)}};
      break;
    }
    case CampaignParameter::Kind::Choice:
    case CampaignParameter::Kind::Grid: {
      std::size_t lo = p.values.size(), hi = lo, fraction = lo;
      double vlo = 0, vhi = 0;
      std::set<std::string> others;
      std::vector<std::size_t> other_at;
      for (std::size_t i = 0; i < p.values.size(); ++i) {
        if (i % 4096 == 0) throw_if_interrupted();
        double x = 0;
        if (list_number(p.values[i], x)) {
          if (lo == p.values.size() || x < vlo) lo = i, vlo = x;
          if (hi == p.values.size() || x > vhi) hi = i, vhi = x;
          if (fraction == p.values.size() && x != std::floor(x)) fraction = i;
        } else if (others.insert(p.values[i]).second) {
          other_at.push_back(i);
        }
      }
      std::vector<std::size_t> at;
      for (const std::size_t i : {lo, hi, fraction})
        if (i < p.values.size() && std::find(at.begin(), at.end(), i) == at.end()) at.push_back(i);
      at.insert(at.end(), other_at.begin(), other_at.end());
      for (const std::size_t i : at) v.emplace_back("the value " + p.values[i], p.values[i]);
      break;
    }
  }
  return v;
}

// A scenario error of the generated text, without that text's line number (it means nothing in
// the campaign file): "the scenario:13: unknown key 'plant.P3' …" → "unknown key 'plant.P3' …".
std::string scenario_complaint(const std::string& what) {
  const std::string lead = "the scenario:";
  if (what.rfind(lead, 0) != 0) return what;
  std::size_t i = lead.size();
  while (i < what.size() && what[i] >= '0' && what[i] <= '9') ++i;
  return i + 1 < what.size() && what[i] == ':' ? what.substr(i + 2) : what;
}

}  // namespace

void check_key_path(const std::string& path) { (void)split_path(path); }

Scenario apply_scenario_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                                 const std::string& source, const std::string& name) {
  YAML::Node root = YAML::Load(s.effective_yaml);
  for (const auto& [path, value] : settings) set_path(root, path, value);
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  return parse_scenario(e.c_str(), source, s.base_dir, name);
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index) noexcept {
  std::uint64_t z = seed ^ (index * 0xD6E8FEB86659FD93ULL + 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::size_t Campaign::grid_points() const {
  std::size_t n = 1;
  for (const auto& g : grid) n *= g.values.size();
  return n;
}

std::string Campaign::fingerprint() const { return io::fingerprint_hex(file_text, base_yaml); }

Campaign parse_campaign(const std::string& text, const std::string& source, const fs::path& base_dir) {
  return parse_campaign_with_base(text, source, base_dir, nullptr, nullptr);
}

Campaign parse_campaign_with_base(const std::string& text, const std::string& source, const fs::path& base_dir,
                                  const std::string* stored_base_yaml, const fs::path* stored_base_dir) {
  Reader rd{source, {}};
  try {
    check_flow_entries(text, source);
    std::istringstream in(text);
    YAML::Parser parser(in);
    NodeCounter counter(source);
    (void)parser.HandleNextDocument(counter);  // the first document: the one YAML::Load reads
    rd.root = YAML::Load(text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  if (!rd.root.IsMap()) rd.fail(rd.root, "a campaign file is a mapping (name, base, controllers, parameters, …)");
  Campaign c;
  c.source = source;
  c.file_text = text;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(rd.root, "", source, eff);
  c.name = top.text("name", "");
  if (c.name.empty())
    top.fail("name", "the campaign's name (a plain folder name: the default output is results/<name>)");
  if (const std::string bad = result_name_problem(c.name); !bad.empty())
    top.fail("name",
             "the campaign's name: " + bad + " (" + kResultNameRule + "; the default output is results/<name>)");
  c.description = top.text("description", "");

  // The base scenario: a file (relative to the campaign file), a built-in name, or inline.
  Scenario base;
  const bool has_base = top.has("base"), has_inline = top.has("scenario");
  top.allow("scenario");
  if (has_base == has_inline)
    rd.fail(rd.root, "give the base scenario as exactly one of base: FILE (or a built-in name) and scenario: {…}");
  const std::string base_ref = has_base ? top.text("base", "") : "";
  if (stored_base_yaml) {
    base = parse_scenario(*stored_base_yaml, source + " (stored base)", stored_base_dir ? *stored_base_dir : base_dir);
  } else if (has_base) {
    const fs::path f = base_dir / base_ref;
    const auto names = builtin_scenario_names();
    if (std::find(names.begin(), names.end(), base_ref) != names.end() && !fs::exists(f))
      base = builtin_scenario(base_ref);
    else {
      try {
        base = load_scenario(f);
      } catch (const InputError& e) {
        top.fail("base", std::string("the base scenario: ") + e.what());
      }
    }
  } else {
    const YAML::Node inl = rd.root["scenario"];
    if (!inl.IsMap()) rd.fail(inl, "scenario: a scenario mapping (as in a scenario file)");
    YAML::Emitter e;
    e.SetDoublePrecision(17);
    e << inl;
    base = parse_scenario(e.c_str(), source + " (scenario:)", base_dir, c.name);
  }
  // Once more from its own effective text, as merge and MPI ranks read it (base.yaml): every
  // way of running a campaign then starts from the same text.
  if (!stored_base_yaml) base = parse_scenario(base.effective_yaml, base.source, base.base_dir, base.name);
  c.base_yaml = base.effective_yaml;
  c.base_name = base.name;
  c.base_dir = base.base_dir;
  c.dof = base.plant.dof();
  c.input = base.plant.type == "pam-rig" ? "u" : "tau";

  // Controllers.
  const YAML::Node cn = rd.root["controllers"];
  top.allow("controllers");
  const auto all = tracking_controller_types(), known = controller_types();
  std::string known_list;
  for (const auto& t : known) known_list += (known_list.empty() ? "" : ", ") + t;
  if (!cn || cn.IsNull())
    rd.fail(rd.root,
            "key 'controllers': a list of controller types, or all (every tracking type); allowed: " + known_list);
  if (cn.IsScalar() && cn.Scalar() == "all")
    c.controllers = all;
  else if (cn.IsSequence()) {
    for (const auto& e : cn) {
      const std::string t = e.IsScalar() ? e.Scalar() : flow_text(e);
      if (std::find(known.begin(), known.end(), t) == known.end())
        rd.fail(e, "key 'controllers': unknown controller type '" + t + "' (allowed: " + known_list + ", or all)");
      if (std::find(c.controllers.begin(), c.controllers.end(), t) != c.controllers.end())
        rd.fail(e, "key 'controllers': '" + t + "' is listed twice");
      c.controllers.push_back(t);
    }
    if (c.controllers.empty())
      rd.fail(cn, "key 'controllers': the list is empty; name at least one controller type (allowed: " + known_list +
                      ", or all)");
  } else
    rd.fail(cn, "key 'controllers': a list of controller types or all (got " + flow_text(cn) + ")");

  c.samples = static_cast<std::size_t>(top.integer("samples", 1, 1, static_cast<long>(kMaxRuns)));
  c.seed = static_cast<std::uint64_t>(top.integer("seed", 1, 0, 1L << 62));
  c.per_sample_noise_seed = top.choice("noise_seed", "per-sample", {"per-sample", "base"}) == "per-sample";
  c.tolerance = top.number("tolerance", c.tolerance, Range::positive());

  // Fixed settings.
  if (top.has("set")) {
    top.allow("set");
    const YAML::Node sn = rd.root["set"];
    if (!sn.IsMap()) rd.fail(sn, "key 'set': a mapping of scenario key paths to values (simulation.duration: 10)");
    for (const auto& kv : sn) {
      if (!kv.first.IsScalar())
        rd.fail(kv.first, "key 'set': a key is a scenario key path, not " + flow_text(kv.first));
      const std::string path = kv.first.as<std::string>();
      try {
        (void)split_path(path);
      } catch (const InputError& e) {
        rd.fail(kv.first, std::string("key 'set': ") + e.what());
      }
      c.fixed.emplace_back(path, flow_text(kv.second));
    }
  }

  // Parameters.
  if (top.has("parameters")) {
    if (!top.is_list("parameters")) top.fail("parameters", "a list of {path: KEY, <distribution>: …}");
    std::vector<ConfigSection> secs = top.section_list("parameters");
    const YAML::Node pn = rd.root["parameters"];
    if (secs.size() > kMaxParameters)
      top.fail("parameters",
               "at most " + count_text(kMaxParameters) + " varied keys (got " + count_text(secs.size()) + ")");
    std::set<std::string> seen;
    std::size_t points = 1, words = 0;  // grid points so far; different words and lists so far
    for (std::size_t i = 0; i < secs.size(); ++i) {
      throw_if_interrupted();
      CampaignParameter p = read_parameter(secs[i], pn[i], i, rd, words);
      if (!seen.insert(p.path).second)
        rd.fail(pn[i], "parameters[" + std::to_string(i) + "]: '" + p.path + "' is varied twice");
      for (const auto& f : c.fixed)
        if (f.first == p.path) rd.fail(pn[i], "'" + p.path + "' is both fixed (set) and varied (parameters)");
      if (p.kind == CampaignParameter::Kind::Grid) {
        if (p.values.size() > kMaxGridPoints / points)
          rd.fail(pn[i], "parameters[" + std::to_string(i) + "] ('" + p.path + "'): the grid has more than " +
                             count_text(kMaxGridPoints) + " points with this parameter's " +
                             count_text(p.values.size()) + " values (" + count_text(points) + " before it); at most " +
                             count_text(kMaxGridPoints) + " grid points");
        points *= p.values.size();
      }
      (p.kind == CampaignParameter::Kind::Grid ? c.grid : c.random).push_back(std::move(p));
    }
  }
  top.finish();
  if (c.per_sample_noise_seed) {
    bool named = false;
    for (const auto& f : c.fixed) named = named || f.first == "sensors.noise_seed";
    for (const auto* ps : {&c.random, &c.grid})
      for (const auto& p : *ps) named = named || p.path == "sensors.noise_seed";
    if (named)
      top.fail("noise_seed",
               "is per-sample (each sample's own noise seed), so sensors.noise_seed cannot also be set "
               "or varied: give noise_seed: base to set it yourself");
  }
  // grid points ≤ 10⁶ and samples ≤ 10⁷: the product is far inside std::size_t.
  if (c.run_count() > kMaxRuns)
    top.fail("samples", "the campaign has " + count_text(c.run_count()) + " runs (" + count_text(c.grid_points()) +
                            " grid points × " + count_text(c.samples) + " samples × " +
                            count_text(c.controllers.size()) + " controllers); at most " + count_text(kMaxRuns));

  // Schema check: every path, over its support (support_probes: a few values per parameter, not
  // one per listed value), for every controller.
  std::vector<const CampaignParameter*> varied;
  for (const auto* ps : {&c.random, &c.grid})
    for (const auto& p : *ps) varied.push_back(&p);
  std::vector<std::vector<std::pair<std::string, std::string>>> probes;
  for (const auto* p : varied) probes.push_back(support_probes(*p));
  for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) {
    throw_if_interrupted();
    const std::string& type = c.controllers[ci];
    const Scenario sc = with_controller(base, type);
    const std::string who = " (controller " + type + ")";
    Scenario fixed_sc;
    try {
      fixed_sc = apply_settings(sc, c.fixed, "the scenario", c.name);
    } catch (const InputError& e) {
      rd.fail(rd.root["set"], std::string("key 'set'") + who + ": " + scenario_complaint(e.what()));
    }
    for (std::size_t k = 0; k < varied.size(); ++k) {
      const CampaignParameter& p = *varied[k];
      for (const auto& [what, value] : probes[k]) {
        throw_if_interrupted();
        try {
          (void)apply_settings(fixed_sc, {{p.path, value}}, "the scenario", c.name);
        } catch (const InputError& e) {
          throw InputError(source + ":" + std::to_string(p.line) + ": parameter '" + p.path + "' (" +
                           kind_name(p.kind) + ")" + who + ": " + what + " = " + value +
                           " is refused by the scenario: " + scenario_complaint(e.what()));
        }
      }
    }
  }
  return c;
}

Campaign load_campaign(const fs::path& file) {
  const std::string text = read_text_input(file, "campaign file", 1u << 20);
  return parse_campaign(text, file.string(), file.parent_path().empty() ? fs::path(".") : file.parent_path());
}

CampaignRunId campaign_run_id(const Campaign& c, std::size_t index) {
  CampaignRunId id;
  id.index = index;
  id.controller = index % c.controllers.size();
  const std::size_t gs = index / c.controllers.size();
  id.sample = gs % c.samples;
  id.grid = gs / c.samples;
  return id;
}

std::vector<std::pair<std::string, std::string>> campaign_settings(const Campaign& c, std::size_t index) {
  const CampaignRunId id = campaign_run_id(c, index);
  const std::uint64_t sample_seed = derive_seed(c.seed, id.sample);
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t p = 0; p < c.random.size(); ++p)
    out.emplace_back(c.random[p].path, draw(c.random[p], derive_seed(sample_seed, p)));
  // Grid point g: the last grid parameter varies fastest.
  std::size_t g = id.grid;
  std::vector<std::string> gv(c.grid.size());
  for (std::size_t p = c.grid.size(); p-- > 0;) {
    gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
    g /= c.grid[p].values.size();
  }
  for (std::size_t p = 0; p < c.grid.size(); ++p) out.emplace_back(c.grid[p].path, gv[p]);
  if (c.per_sample_noise_seed) out.emplace_back("sensors.noise_seed", std::to_string(sample_seed >> 2));
  return out;
}

Scenario campaign_scenario(const Campaign& c, std::size_t index) {
  const CampaignRunId id = campaign_run_id(c, index);
  auto settings = c.fixed;
  for (auto& kv : campaign_settings(c, index)) settings.push_back(std::move(kv));
  const Scenario sc = with_controller(base_scenario(c), c.controllers[id.controller]);
  // The source names the campaign, not its file: a row's reason then reads the same whichever
  // copy of the campaign (file, shard, MPI message) the run was made from.
  return apply_settings(sc, settings, "campaign " + c.name + " run " + std::to_string(index),
                        c.name + "-" + std::to_string(index));
}

// ---- runs.csv -----------------------------------------------------------------------------------

using io::csv_field;
using io::csv_split;
using io::exact;

std::string campaign_csv_header(const Campaign& c) {
  std::string h = "run,grid,sample,controller";
  for (const auto& p : c.random) h += "," + csv_field(p.path);
  for (const auto& p : c.grid) h += "," + csv_field(p.path);
  if (c.per_sample_noise_seed) h += ",sensors.noise_seed";
  h += ",status,reason";
  for (const char* m : {"rmse", "max_abs_e", "tv", "energy"})
    for (std::size_t j = 1; j <= c.dof; ++j) h += std::string(",") + m + "_j" + std::to_string(j);
  return h + ",saturated_share";
}

std::string campaign_csv_row(const Campaign& c, const CampaignRow& r) {
  std::string s = std::to_string(r.index) + "," + std::to_string(r.grid) + "," + std::to_string(r.sample) + "," +
                  csv_field(r.controller);
  for (const auto& v : r.values) s += "," + csv_field(v);
  s += "," + csv_field(r.status) + "," + csv_field(r.reason);
  for (const auto* m : {&r.rmse, &r.max_abs_e, &r.total_variation, &r.energy})
    for (std::size_t j = 0; j < c.dof; ++j) s += "," + (j < m->size() ? exact((*m)[j]) : std::string());
  return s + "," + exact(r.saturated_share);
}

CampaignRow parse_campaign_row(const Campaign& c, const std::string& line, const std::string& where) {
  bool ok = true;
  const std::vector<std::string> f = csv_split(line, ok);
  const std::size_t nv = c.random.size() + c.grid.size() + (c.per_sample_noise_seed ? 1 : 0);
  const std::size_t want = 4 + nv + 2 + 4 * c.dof + 1;
  if (!ok) throw InputError(where + ": a malformed CSV row (unbalanced quotes)");
  if (f.size() != want)
    throw InputError(where + ": " + std::to_string(f.size()) + " fields, the campaign's rows have " +
                     std::to_string(want));
  const auto whole = [&](const std::string& s, const char* name) {
    if (s.empty() || s.size() > 19 || !std::all_of(s.begin(), s.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      throw InputError(where + ": field '" + name + "' is not a whole number (got '" + s + "')");
    return static_cast<std::size_t>(std::stoull(s));
  };
  // What a run writes (run_campaign_index): metrics of a completed run (ok, safe state) are
  // finite and ≥ 0 (a non-finite state or command aborts the run, which then has none), and the
  // saturated share is in [0, 1] whatever the status.
  const auto column = [&](std::size_t col) {  // "column 12 (rmse_j1)", for messages
    bool hok = true;
    const std::vector<std::string> h = csv_split(campaign_csv_header(c), hok);
    return "column " + std::to_string(col + 1) + (col < h.size() ? " (" + h[col] + ")" : std::string());
  };
  const auto number = [&](std::size_t col, bool share) {
    const std::string& s = f[col];
    char* end = nullptr;
    const double v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v < 0 || (share && v > 1))
      throw InputError(where + ": " + column(col) + ": expected " +
                       (share ? "a share in [0, 1]" : "a finite number ≥ 0") + ", as a run writes it (got '" + s +
                       "')");
    return v;
  };
  CampaignRow r;
  r.index = whole(f[0], "run");
  if (r.index >= c.run_count())
    throw InputError(where + ": run " + f[0] + " is not in the campaign (0 to " + std::to_string(c.run_count() - 1) +
                     ")");
  const CampaignRunId id = campaign_run_id(c, r.index);
  r.grid = whole(f[1], "grid");
  r.sample = whole(f[2], "sample");
  r.controller = f[3];
  if (r.grid != id.grid || r.sample != id.sample || r.controller != c.controllers[id.controller])
    throw InputError(where + ": run " + f[0] + " is grid " + std::to_string(id.grid) + ", sample " +
                     std::to_string(id.sample) + ", " + c.controllers[id.controller] + " in this campaign");
  std::size_t k = 4;
  const auto settings = campaign_settings(c, r.index);
  for (std::size_t v = 0; v < nv; ++v, ++k) {
    if (f[k] != settings[v].second)
      throw InputError(where + ": " + column(k) + ": run " + f[0] + " has the value " + settings[v].second +
                       " in this campaign (got '" + f[k] + "')");
    r.values.push_back(f[k]);
  }
  r.status = f[k++];
  r.reason = f[k++];
  static const std::set<std::string> statuses{"ok", "safe state", "aborted", "error"};
  if (!statuses.count(r.status))
    throw InputError(where + ": field 'status' is one of ok, safe state, aborted, error (got '" + r.status + "')");
  const bool metrics = r.status == "ok" || r.status == "safe state";
  for (auto* m : {&r.rmse, &r.max_abs_e, &r.total_variation, &r.energy})
    for (std::size_t j = 0; j < c.dof; ++j, ++k) {
      if (metrics)
        m->push_back(number(k, false));
      else if (!f[k].empty())
        throw InputError(where + ": " + column(k) + ": a run with status " + r.status + " has no metrics (got '" +
                         f[k] + "')");
    }
  r.saturated_share = number(k, true);
  return r;
}

}  // namespace pamctl
