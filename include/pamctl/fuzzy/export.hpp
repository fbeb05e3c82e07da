#pragma once
/// @file export.hpp
/// A controller's fuzzy systems (Controller::fuzzy_systems()) as fuzzylite engines and as FLL and
/// MATLAB FIS text through fuzzylite's own exporters (docs/interop.md, "Fuzzy systems").
///
/// Each system is a zero-order Takagi–Sugeno engine: one input variable per input (range ±1e6,
/// not locked), its terms the partition's membership functions in the input's own units (a
/// Gaussian exp(−((g x − c)/w)²) is fuzzylite's Gaussian with mean c/g and σ = w/(g√2); the
/// sigmoid shoulders are fuzzylite's Sigmoid with inflection c/g and slope ∓2g/w), one output `y`
/// with a Constant term per rule (the consequent, written with 17 significant digits), product
/// conjunction, no implication, weighted-average defuzzification, one rule per grid cell.
/// fuzzylite skips a rule whose firing is not above its machine epsilon (1e-6 by default):
/// evaluate with fl::fuzzylite::setMachEps(0) (what the round-trip test does) to keep every rule.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pamctl/control/controller.hpp"

namespace fl {
class Engine;
}

namespace pamctl::fuzzy {

/// The engine of one system (throws InputError for a membership shape fuzzylite has no term for:
/// triangles).
[[nodiscard]] std::unique_ptr<fl::Engine> to_fuzzylite_engine(const Controller::FuzzySystem& s);
/// FLL and FIS text of one system (fuzzylite's FllExporter and FisExporter, 17 digits).
[[nodiscard]] std::string to_fll(const Controller::FuzzySystem& s);
[[nodiscard]] std::string to_fis(const Controller::FuzzySystem& s);
/// Writes <dir>/<name>.fll and <dir>/<name>.fis for every system; returns the paths.
std::vector<std::filesystem::path> write_fuzzy_systems(const std::vector<Controller::FuzzySystem>& systems,
                                                       const std::filesystem::path& dir);

}  // namespace pamctl::fuzzy
