/// @file key_hints.cpp
/// "Did you mean" for unknown keys (io/key_hints.hpp).

#include "pamctl/io/key_hints.hpp"

#include <algorithm>
#include <cctype>

#include "pamctl/text_hints.hpp"

namespace pamctl {

namespace {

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

void record_key_read(const std::string& key_path) {
  if (t_record) t_record->push_back(catalogue_form(key_path));
}

std::string unknown_key_hint(const std::string& key, const std::string& section_path,
                             const std::vector<std::string>& known, const KeyCatalogue* catalogue) {
  const auto key_path = [&](const std::string& k) { return section_path.empty() ? k : section_path + "." + k; };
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
  if (catalogue && !t_record && best != 0) {
    std::vector<std::string> exact, close;
    std::size_t close_d = std::string::npos;
    try {
      const std::string here = catalogue_form(section_path);
      const auto& all = catalogue->paths();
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

}  // namespace pamctl
