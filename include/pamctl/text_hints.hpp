#pragma once
/// @file text_hints.hpp
/// Hints for a name the user typed that is not one pamctl knows (a scenario key, a value of a
/// choice, a controller type): look-alike characters (Cyrillic and Greek letters that pass for
/// Latin ones, invisible characters, typographic dashes) and near misses ("did you mean").

#include <string>
#include <vector>

namespace pamctl {

/// A text with its look-alike characters replaced by the ASCII they pass for, and a note on the
/// first non-ASCII character ("" when the text is plain ASCII), e.g. "contains non-ASCII
/// character U+0435 (CYRILLIC SMALL LETTER IE, looks like 'e') at position 0 (counting from 0)".
struct Folded {
  std::string ascii, note;
};
Folded fold_look_alikes(const std::string& s);

/// Optimal string alignment distance (edits, adjacent transpositions), ignoring letter case.
std::size_t edit_distance(const std::string& a, const std::string& b);

/// Whether `typed` may be a misspelling of `known` (none on words of up to 3 characters but
/// letter case, one edit up to 5, two beyond; always fewer than half the shorter word); sets
/// `distance`.
bool near_miss(const std::string& typed, const std::string& known, std::size_t& distance);

/// For a value that is not among `allowed`: "; the value contains non-ASCII character …" when
/// it holds one, then "; did you mean 'x'?" for the allowed value it is a look-alike or the
/// nearest near miss of (several at the same distance: "'x' or 'y'"); "" when nothing fits.
std::string value_hint(const std::string& typed, const std::vector<std::string>& allowed);

}  // namespace pamctl
