#pragma once
/// @file import.hpp
/// The other way of fuzzy/export.hpp: a warm start (`controller.warm_start`, docs/interop.md)
/// reads the consequents of a controller's fuzzy system (fuzzy/system.hpp) back from the FLL or
/// FIS file an export wrote, through fuzzylite's importers (src/fuzzy/import.cpp).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "pamctl/fuzzy/system.hpp"

namespace pamctl::fuzzy {

/// The warm-start reader's limits: the file's size (16 MiB; the largest exportable system, 20 000
/// rules over 9 inputs, would be about 6 MB of FIS, scaled from the 2401-rule e-de-all table's
/// 475 kB), a line's length (characters), and the magnitude of a consequent (a larger one is no
/// adapted estimate and would overflow the controller).
inline constexpr std::uintmax_t kMaxFuzzyFileBytes = 16u << 20;
inline constexpr std::size_t kMaxFuzzyFileLine = 4096;
inline constexpr double kMaxConsequent = 1e12;

/// The other way (a warm start: `controller.warm_start`): the consequents of `expected`'s rules
/// read from an FLL or FIS file (by its extension) through fuzzylite's importers. The file must be
/// a regular file of at most kMaxFuzzyFileBytes (checked before it is opened) with lines of at
/// most kMaxFuzzyFileLine characters, and the same system: the same inputs, the same terms (class,
/// memberships equal to 1e-9 over the partitions' span, shoulders where `expected` has them) and
/// the same rules in the same order; only the Constant consequents may differ, each finite and at
/// most kMaxConsequent in magnitude. The text is outlined before fuzzylite reads it, so a file
/// with more inputs, terms, outputs or rules than `expected` is refused before fuzzylite
/// allocates them. Throws InputError naming the file, the line where it can tell, and what
/// differs; text of the file in a message is quoted with other bytes than printable ASCII as \xNN.
[[nodiscard]] std::vector<double> read_consequents(const std::filesystem::path& file, const FuzzySystem& expected);

}  // namespace pamctl::fuzzy
