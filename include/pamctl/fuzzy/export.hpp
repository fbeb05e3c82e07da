#pragma once
/// @file export.hpp
/// A controller's fuzzy systems (fuzzy/system.hpp; ControllerIntrospection::fuzzy_systems()) as
/// fuzzylite engines and as FLL and MATLAB FIS text through fuzzylite's own exporters
/// (docs/interop.md, "Fuzzy systems").
///
/// Each system is a zero-order Takagi–Sugeno engine: one input variable per input (range
/// ±kExportRange, not locked), its terms the partition's membership functions in the input's own
/// units (a Gaussian exp(−((g x − c)/w)²) is fuzzylite's Gaussian with mean c/g and σ = w/(g√2);
/// the sigmoid shoulders are fuzzylite's Sigmoid with inflection c/g and slope ∓2g/w; a triangle
/// (a, b, c) is fuzzylite's Triangle(a/g, b/g, c/g), and a triangular shoulder (a = b or b = c,
/// the FSMC family's NB and PB: 1 on the whole outer side) a Trapezoid whose two outer vertices
/// are finite and lie beyond the input's range, at ∓2M and ∓3M with M = max(kExportRange, |a/g|,
/// |c/g|): over the range the same membership, and a file the
/// fuzzy-logic-toolkit's evalfis can evaluate (its trapmf refuses infinite vertices); a comment at the
/// top of each file names them, and restore_shoulders() makes them infinite again), one output
/// `y` with a Constant term per rule (the consequent, written in scientific notation with 17
/// significant digits, so it reads back as the same double; fuzzylite's formatter writes a
/// |θ| < 1e-16 as 0, a change of the output below 1e-16), product conjunction, no implication,
/// aggregation UnboundedSum (FIS: AggMethod='sum'; fuzzylite's weighted average does not use it,
/// but Octave's evalfis (fuzzy-logic-toolkit) merges rules with equal consequents by it, and only the sum
/// keeps the weighted average), weighted-average defuzzification, one rule per grid cell.
/// fuzzylite skips a rule whose firing is not above its machine epsilon (1e-6 by default):
/// evaluate with fl::fuzzylite::setMachEps(0) (what the round-trip test does) to keep every rule.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pamctl/fuzzy/system.hpp"

namespace fl {
class Engine;
}

namespace pamctl::fuzzy {

/// The range of every exported input and output variable: ±1e6 (in the input's units).
inline constexpr double kExportRange = 1e6;

/// The engine of one system, as the files hold it (finite shoulders).
[[nodiscard]] std::unique_ptr<fl::Engine> to_fuzzylite_engine(const FuzzySystem& s);
/// FLL and FIS text of one system (fuzzylite's FllExporter and FisExporter).
[[nodiscard]] std::string to_fll(const FuzzySystem& s);
[[nodiscard]] std::string to_fis(const FuzzySystem& s);
/// The most rules a system may have to be exported. fuzzylite builds and parses every rule's
/// text: EAFSMC on the 6-link arm (7^6 = 117 649 rules in each of 48 systems) would write about
/// 1 GB and take minutes, so a controller with a larger system is not exported.
inline constexpr std::size_t kMaxExportRules = 20000;
/// Whether every system has at most kMaxExportRules rules; otherwise `why` says which does not.
[[nodiscard]] bool exportable(const std::vector<FuzzySystem>& systems, std::string* why = nullptr);
/// Writes <dir>/<name>.fll and <dir>/<name>.fis for every system; returns the paths. When the
/// systems are not exportable(), writes only <dir>/NOT-EXPORTED.txt saying why.
std::vector<std::filesystem::path> write_fuzzy_systems(const std::vector<FuzzySystem>& systems,
                                                       const std::filesystem::path& dir);

/// The shoulders of an engine read from a file back to infinite vertices: every Trapezoid of an
/// input whose two outer vertices (A and B, or C and D) both lie beyond that input's range gets
/// −inf (or +inf) there, which changes no membership inside the range. Returns how many.
std::size_t restore_shoulders(fl::Engine& e);

}  // namespace pamctl::fuzzy
