/// @file campaign_limits.cpp
/// A campaign file's size guards (campaign_limits.hpp): its values counted before yaml-cpp builds
/// a tree of them.

#include "campaign_limits.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <sstream>
#include <vector>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"

namespace pamctl::campaign_detail {

std::string count_text(std::size_t n) {
  std::string s = std::to_string(n);
  for (std::size_t i = s.size(); i > 3; i -= 3) s.insert(i - 3, " ");
  return s;
}

namespace {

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

}  // namespace

void check_campaign_size(const std::string& text, const std::string& source) {
  check_flow_entries(text, source);
  std::istringstream in(text);
  YAML::Parser parser(in);
  NodeCounter counter(source);
  (void)parser.HandleNextDocument(counter);  // the first document: the one YAML::Load reads
}

}  // namespace pamctl::campaign_detail
