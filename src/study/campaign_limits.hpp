#pragma once
/// @file campaign_limits.hpp
/// A campaign file's limits (docs/campaigns.md "Limits"), and the count of its YAML values made
/// before any tree is built. Internal to the campaign's sources.

#include <cstddef>
#include <string>

namespace pamctl::campaign_detail {

// Counts larger than these are typos, not plans; each is checked before anything of that size
// is made.
inline constexpr std::size_t kMaxRuns = 10'000'000;       // grid points × fault points × samples × controllers
inline constexpr std::size_t kMaxGridPoints = 1'000'000;  // the product of the grid parameters' counts
inline constexpr std::size_t kMaxPoints = 100'000;        // points of a linspace / logspace
inline constexpr std::size_t kMaxListValues = 10'000;     // values listed in one choice / grid (any list of the file)
inline constexpr std::size_t kMaxOtherValues = 100;       // different words or lists in all choices and grids
inline constexpr std::size_t kMaxParameters = 100;        // varied keys
inline constexpr std::size_t kMaxNodes = 50'000;          // YAML values in the file (its tree: ~0.5 kB each)
inline constexpr double kMaxMagnitude = 1e300;            // |numbers| of a distribution (its width stays finite)

/// 100000 → "100 000".
std::string count_text(std::size_t n);

/// Counts the YAML values of a campaign file's text as the parser streams them (and the entries
/// of its flow collections in the text itself, first): throws InputError at the line where a
/// list holds more than kMaxListValues entries or the file more than kMaxNodes values; polls the
/// interrupt flag. A YAML syntax error is yaml-cpp's exception.
void check_campaign_size(const std::string& text, const std::string& source);

}  // namespace pamctl::campaign_detail
