/// @file import.cpp
/// The warm-start reader: FLL / FIS files → a controller fuzzy system's consequents, through
/// fuzzylite's importers and checked against the system (include/pamctl/fuzzy/import.hpp).

#include "pamctl/fuzzy/import.hpp"

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string_view>

#include "pamctl/error.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "pamctl/input_file.hpp"

namespace pamctl::fuzzy {

namespace {

std::string antecedent(const fl::Rule& r) {
  const std::string& t = r.getText();
  return t.substr(0, t.find(" then "));
}

/// Membership of two terms over [lo, hi]: the largest difference at 401 points.
double term_difference(const fl::Term& a, const fl::Term& b, double lo, double hi) {
  double worst = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double x = lo + (hi - lo) * i / 400.0;
    worst = std::max(worst, std::abs(a.membership(x) - b.membership(x)));
  }
  return worst;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Where each part of a file is, and how many there are: counted from the text before fuzzylite
/// reads it (its importers allocate a term or rule per line, whatever their number), as
/// fuzzylite's FllImporter and FisImporter split the text. Line numbers are 1-based.
struct Outline {
  std::vector<std::size_t> input_line;                               // the line of each input variable
  std::vector<std::vector<std::size_t>> term_line;                   // the line of each input's terms
  std::map<std::string, std::size_t, std::less<>> output_term_line;  // output term name → line
  std::size_t outputs = 0, output_terms = 0, blocks = 0;
  std::vector<std::size_t> rule_line;  // the line of each rule
};

[[nodiscard]] std::size_t line_of(const std::vector<std::size_t>& v, std::size_t i) { return i < v.size() ? v[i] : 0; }

/// File text as it may be quoted in a message: printable ASCII as it is, any other byte (an ESC,
/// a control character, UTF-8) as \xNN, and at most max_chars of it.
std::string printable(std::string_view text, std::size_t max_chars = 80) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i == max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", static_cast<unsigned>(c));
      out += hex;
    }
  }
  return out;
}

std::string without_space(std::string_view s) {
  std::string out;
  for (const char c : s)
    if (!is_space(c) && c != '\'') out += c;
  return out;
}

/// fuzzylite's message without where in its own sources it was thrown ("{at FILE::FUNCTION()
/// [line:N]}"), which tells a user nothing, quoted printable.
std::string fuzzylite_message(const std::exception& e) {
  std::string what = e.what();
  if (const auto at = what.find("{at "); at != std::string::npos) what.erase(at);
  while (!what.empty() && (what.back() == '\n' || is_space(what.back()))) what.pop_back();
  return printable(what, 200);
}

// fuzzylite's own term parsers (protected in its importers), for one line at a time.
struct FllTerms : fl::FllImporter {
  using fl::FllImporter::parseTerm;
};
struct FisTerms : fl::FisImporter {
  using fl::FisImporter::parseTerm;
};

}  // namespace

namespace {

/// The warm-start reader's message: the file, the line when known (0: none), what is wrong.
[[noreturn]] void fail_at(const std::string& file, std::size_t line, const std::string& what) {
  throw InputError(file + (line ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

enum class Section { None, Input, Output, Rules, Other };

/// One line of the file as fuzzylite's importers split it: its key ("InputVariable",
/// "OutputVariable", "RuleBlock", "MF" for a term, "rule") and value, with the section it opens or
/// lies in. False for a line with nothing to read (blank, a comment).
bool split_line(std::string_view raw, bool fll, Section& section, std::string_view& key, std::string_view& value,
                const std::string& name, std::size_t n) {
  std::string_view line = trim(raw);
  if (fll) {  // FllImporter: '#' starts a comment; "key: value"
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) return false;
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) fail_at(name, n, "expected 'key: value', found '" + printable(line) + "'");
    key = trim(line.substr(0, colon));
    value = trim(line.substr(colon + 1));
    if (key == "InputVariable") section = Section::Input;
    if (key == "OutputVariable") section = Section::Output;
    if (key == "RuleBlock") section = Section::Rules;
    if (key == "term") key = "MF";  // as FIS calls a term
  } else {  // FisImporter: lines starting with '#' or '%' are comments; "[Section]", "key=value"
    if (line.empty() || line.front() == '#' || line.front() == '%') return false;
    if (line.front() == '[') {
      key = line.starts_with("[Input") ? "InputVariable" : line.starts_with("[Output") ? "OutputVariable" : "";
      if (line.starts_with("[Rules]")) key = "RuleBlock";
      section = key == "InputVariable"    ? Section::Input
                : key == "OutputVariable" ? Section::Output
                : key == "RuleBlock"      ? Section::Rules
                                          : Section::Other;
    } else if (section == Section::Rules) {
      key = "rule";
    } else {
      const std::size_t eq = line.find('=');
      key = trim(line.substr(0, eq));
      if (key.starts_with("MF")) key = "MF";
      value = eq == std::string_view::npos ? std::string_view() : trim(line.substr(eq + 1));
    }
  }
  return true;
}

/// A term's text through fuzzylite's own parser, here where its line is known.
void check_term_text(std::string_view value, bool fll, const std::string& name, std::size_t n) {
  try {
    fl::Engine scratch;
    std::string v(value);
    if (!fll) v.erase(std::remove(v.begin(), v.end(), '\''), v.end());
    const std::unique_ptr<fl::Term> parsed(fll ? FllTerms().parseTerm(v, &scratch) : FisTerms().parseTerm(v, &scratch));
    if (!parsed) fail_at(name, n, "not a term: '" + printable(value) + "'");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail_at(name, n, "not a valid term: " + fuzzylite_message(e));
  }
}

/// Records line n's part in the outline, refusing one more input, output, rule block, term or
/// rule than `expected` has.
void count_part(Outline& o, std::string_view key, std::string_view value, Section section, bool fll,
                const FuzzySystem& expected, const std::string& name, std::size_t n) {
  const std::size_t rules_expected = expected.consequents.size(), inputs_expected = expected.inputs.size();
  if (key == "InputVariable") {
    if (o.input_line.size() == inputs_expected)
      fail_at(name, n,
              "more than " + std::to_string(inputs_expected) + " inputs: the " + expected.name + " system has " +
                  std::to_string(inputs_expected));
    o.input_line.push_back(n);
    o.term_line.emplace_back();
  } else if (key == "OutputVariable") {
    if (++o.outputs > 1) fail_at(name, n, "a second output (the " + expected.name + " system has one, y)");
  } else if (key == "RuleBlock") {
    if (++o.blocks > 1) fail_at(name, n, "a second rule block (the " + expected.name + " system has one)");
  } else if (key == "MF" && section == Section::Input && !o.term_line.empty()) {
    const std::size_t i = o.term_line.size() - 1, k = expected.partitions[i]->size();
    if (o.term_line[i].size() == k)
      fail_at(name, n,
              "input " + std::to_string(i + 1) + " has more than " + std::to_string(k) + " terms, the " +
                  expected.name + " system " + std::to_string(k));
    o.term_line[i].push_back(n);
  } else if (key == "MF" && section == Section::Output) {
    if (o.output_terms++ == rules_expected)
      fail_at(name, n,
              "more than " + std::to_string(rules_expected) + " output terms (the " + expected.name +
                  " system has one Constant per rule)");
    // FLL "NAME Class …"; FIS "'NAME':'constant',[…]" (fuzzylite drops the quotes)
    std::string_view term_name = value.substr(0, value.find_first_of(fll ? " \t" : ":"));
    if (!fll) {
      std::string unquoted;
      for (const char c : term_name)
        if (c != '\'') unquoted += c;
      o.output_term_line.emplace(trim(unquoted), n);
    } else {
      o.output_term_line.emplace(term_name, n);
    }
  } else if (key == "rule" && section == Section::Rules) {
    if (o.rule_line.size() == rules_expected)
      fail_at(name, n,
              "more than " + std::to_string(rules_expected) + " rules, the " + expected.name + " system " +
                  std::to_string(rules_expected));
    o.rule_line.push_back(n);
  }
}

/// The outline, with the caps: never more inputs, terms or rules than the expected system has
/// (such a file is refused later anyway), so fuzzylite never allocates for more.
Outline outline_of(const std::string& text, bool fll, const FuzzySystem& expected, const std::string& name) {
  Outline o;
  Section section = Section::None;
  std::size_t n = 0;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    std::string_view raw(text.data() + at, end - at);
    at = end + 1;
    ++n;
    if (raw.size() > kMaxFuzzyFileLine)
      fail_at(name, n,
              "line longer than " + std::to_string(kMaxFuzzyFileLine) + " characters ('" + printable(raw, 60) + "')");
    std::string_view key, value;
    if (!split_line(raw, fll, section, key, value, name, n)) continue;
    if (key == "MF" && (section == Section::Input || section == Section::Output)) check_term_text(value, fll, name, n);
    count_part(o, key, value, section, fll, expected, name, n);
  }
  return o;
}

/// The line of the file fuzzylite's message `what` points at: the first that holds a text it
/// quotes between < and > (compared without blanks and quotes: fuzzylite quotes "key:value"), the
/// longest first; 0 when none does.
std::size_t line_quoted(const std::string& text, const std::string& what) {
  std::vector<std::string> quoted;
  for (std::size_t lt = what.find('<'); lt != std::string::npos; lt = what.find('<', lt + 1))
    if (const std::size_t gt = what.find('>', lt + 1); gt != std::string::npos)
      if (std::string q = without_space(std::string_view(what).substr(lt + 1, gt - lt - 1)); q.size() >= 2)
        quoted.push_back(std::move(q));
  std::sort(quoted.begin(), quoted.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  std::size_t line = 0;
  for (const auto& q : quoted) {
    std::size_t n = 0;
    for (std::size_t at = 0; at < text.size() && line == 0;) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      const std::string candidate = without_space(std::string_view(text.data() + at, end - at));
      at = end + 1;
      ++n;
      if (candidate.find(q) != std::string::npos) line = n;
    }
    if (line) break;
  }
  return line;
}

/// The engine fuzzylite's importer reads from the text (its logging off: it would print the text).
std::unique_ptr<fl::Engine> import_engine(const std::string& text, bool fll, const std::string& name) {
  std::unique_ptr<fl::Engine> got;
  const bool logging = fl::fuzzylite::isLogging();
  fl::fuzzylite::setLogging(false);
  try {
    got.reset(fll ? fl::FllImporter().fromString(text) : fl::FisImporter().fromString(text));
  } catch (const std::exception& e) {
    fl::fuzzylite::setLogging(logging);
    const std::string what = fuzzylite_message(e);
    fail_at(name, line_quoted(text, what),
            "not a valid " + std::string(fll ? "FLL" : "FIS") + " file: fuzzylite cannot read it: " + what);
  }
  fl::fuzzylite::setLogging(logging);
  return got;
}

/// Input i's terms in the file against this controller's: name, class, shoulders, and the
/// memberships over the span the partition covers.
void compare_terms(const fl::InputVariable& g, const fl::InputVariable& w, std::size_t i, const Outline& o,
                   const FuzzySystem& expected, const std::string& name) {
  // The span the partition covers: the terms' centres ± the largest spacing.
  const auto& mfs = expected.partitions[i]->mfs();
  const double g_i = expected.gains[i];
  double lo = mfs.front().p[0], hi = mfs.front().p[0];
  for (const auto& mf : mfs) {
    lo = std::min(lo, mf.p[0]);
    hi = std::max(hi, mf.p[0]);
  }
  const double pad = hi > lo ? hi - lo : 1.0;
  lo = (lo - pad) / g_i;
  hi = (hi + pad) / g_i;
  if (lo > hi) std::swap(lo, hi);
  for (std::size_t t = 0; t < w.numberOfTerms(); ++t) {
    const fl::Term* tw = w.getTerm(t);
    const fl::Term* tg = g.getTerm(t);
    const std::size_t line = i < o.term_line.size() ? line_of(o.term_line[i], t) : 0;
    if (tg->getName() != tw->getName() || tg->className() != tw->className())
      fail_at(name, line,
              "input '" + w.getName() + "' term " + std::to_string(t + 1) + " is " + printable(tg->getName()) + " " +
                  tg->className() + ", this controller has " + tw->getName() + " " + tw->className());
    // A shoulder must be one (its outer vertices beyond the input's range): equal memberships
    // over the span alone would let a trapezoid that falls to 0 just beyond it through.
    if (const auto* zw = dynamic_cast<const fl::Trapezoid*>(tw)) {
      const auto& zg = dynamic_cast<const fl::Trapezoid&>(*tg);
      if ((std::isinf(zw->getVertexA()) != std::isinf(zg.getVertexA())) ||
          (std::isinf(zw->getVertexD()) != std::isinf(zg.getVertexD())))
        fail_at(name, line,
                "input '" + w.getName() + "' term " + tw->getName() +
                    (std::isinf(zw->getVertexA()) || std::isinf(zw->getVertexD())
                         ? " is not a shoulder: this controller's is (its outer vertices must lie beyond the "
                           "input's range)"
                         : " is a shoulder (outer vertices beyond the input's range): this controller's is not"));
    }
    if (const double d = term_difference(*tg, *tw, lo, hi); !(d <= 1e-9))
      fail_at(name, line,
              "input '" + w.getName() + "' term " + tw->getName() + ": membership differs from this controller's by " +
                  std::to_string(d) + " (other membership functions or premise gains)");
  }
}

/// The file's inputs against this controller's: their number, names and terms.
void compare_inputs(const fl::Engine& got, const fl::Engine& want, const Outline& o, const FuzzySystem& expected,
                    const std::string& name) {
  if (got.numberOfInputVariables() != want.numberOfInputVariables())
    fail_at(name, 0,
            "has " + std::to_string(got.numberOfInputVariables()) + " inputs, the " + expected.name + " system " +
                std::to_string(want.numberOfInputVariables()));
  for (std::size_t i = 0; i < want.numberOfInputVariables(); ++i) {
    const fl::InputVariable* w = want.getInputVariable(i);
    const fl::InputVariable* g = got.getInputVariable(i);
    if (g->getName() != w->getName())
      fail_at(
          name, line_of(o.input_line, i),
          "input " + std::to_string(i + 1) + " is '" + printable(g->getName()) + "', expected '" + w->getName() + "'");
    if (g->numberOfTerms() != w->numberOfTerms())
      fail_at(name, line_of(o.input_line, i),
              "input '" + w->getName() + "' has " + std::to_string(g->numberOfTerms()) + " terms, this controller " +
                  std::to_string(w->numberOfTerms()));
    compare_terms(*g, *w, i, o, expected, name);
  }
}

/// The rules against this controller's, in order, and their Constant consequents: θ.
std::vector<double> consequents_of(const fl::Engine& got, const fl::Engine& want, const Outline& o,
                                   const FuzzySystem& expected, const std::string& name) {
  if (got.numberOfOutputVariables() != 1)
    fail_at(name, 0, "has " + std::to_string(got.numberOfOutputVariables()) + " outputs, expected 1");
  if (got.numberOfRuleBlocks() != 1)
    fail_at(name, 0, "has " + std::to_string(got.numberOfRuleBlocks()) + " rule blocks, expected 1");
  const fl::RuleBlock* rg = got.getRuleBlock(0);
  const fl::RuleBlock* rw = want.getRuleBlock(0);
  if (rg->numberOfRules() != rw->numberOfRules())
    fail_at(name, 0,
            "has " + std::to_string(rg->numberOfRules()) + " rules, the " + expected.name + " system " +
                std::to_string(rw->numberOfRules()));
  const fl::OutputVariable* y = got.getOutputVariable(0);
  std::vector<double> theta(rw->numberOfRules());
  for (std::size_t l = 0; l < theta.size(); ++l) {
    const fl::Rule* r = rg->getRule(l);
    const std::size_t line = line_of(o.rule_line, l);
    if (antecedent(*r) != antecedent(*rw->getRule(l)))
      fail_at(name, line,
              "rule " + std::to_string(l + 1) + " is '" + printable(r->getText()) + "', expected '" +
                  antecedent(*rw->getRule(l)) + " then ...'");
    // The consequent "y is C<l>" (a FIS rule may add "with <weight>", which must be 1).
    std::istringstream consequent(r->getText().substr(r->getText().find(" then ") + 6));
    std::string variable, is, term_name;
    consequent >> variable >> is >> term_name;
    if (r->getWeight() != 1.0)
      fail_at(name, line,
              "rule " + std::to_string(l + 1) + " has weight " + std::to_string(r->getWeight()) + ", expected 1");
    const auto* c = dynamic_cast<const fl::Constant*>(y->hasTerm(term_name) ? y->getTerm(term_name) : nullptr);
    if (c == nullptr)
      fail_at(
          name, line,
          "rule " + std::to_string(l + 1) + ": its consequent '" + printable(term_name) + "' is not a Constant term");
    theta[l] = c->getValue();
    if (!(std::abs(theta[l]) <= kMaxConsequent)) {  // also NaN
      const auto it = o.output_term_line.find(term_name);
      char v[32];
      std::snprintf(v, sizeof v, "%.17g", theta[l]);
      fail_at(name, it != o.output_term_line.end() ? it->second : line,
              "rule " + std::to_string(l + 1) + ": consequent " + term_name + " = " + v +
                  (std::isfinite(theta[l]) ? " is beyond the largest magnitude accepted (1e12)" : " is not finite"));
    }
  }
  return theta;
}

}  // namespace

std::vector<double> read_consequents(const std::filesystem::path& file, const FuzzySystem& expected) {
  const std::string name = file.string();
  const std::string ext = file.extension().string();
  if (ext != ".fll" && ext != ".fis") fail_at(name, 0, "not an FLL or FIS file (allowed extensions: .fll, .fis)");
  // A regular file within the size cap, checked from its status before it is opened.
  const std::string text = read_text_input(file, "the " + expected.name + " system's file", kMaxFuzzyFileBytes);
  const bool fll = ext == ".fll";
  const Outline o = outline_of(text, fll, expected, name);
  const std::unique_ptr<fl::Engine> got = import_engine(text, fll, name);
  auto want = to_fuzzylite_engine(expected);
  restore_shoulders(*want);
  restore_shoulders(*got);
  compare_inputs(*got, *want, o, expected, name);
  return consequents_of(*got, *want, o, expected, name);
}

}  // namespace pamctl::fuzzy
