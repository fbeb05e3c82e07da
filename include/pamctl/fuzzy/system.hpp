#pragma once
/// @file system.hpp
/// A fuzzy system as a controller holds it: what the study hook
/// ControllerIntrospection::fuzzy_systems() (control/introspection.hpp) lists and what the
/// export and the warm start (fuzzy/export.hpp) write and read. A description only: the
/// partitions stay owned by the controller.

#include <string>
#include <vector>

namespace pamctl::fuzzy {

class InputPartition;

/// One of the controller's fuzzy systems as it stands (zero-order Takagi–Sugeno on a grid of
/// input partitions, product conjunction, weighted average), for export (docs/interop.md):
/// y(x) = Σ_l θ_l Π_i μ_{a_i(l)}(g_i x_i) / Σ_l Π_i μ_{a_i(l)}(g_i x_i), rule l's digits a(l)
/// over the inputs with the first input slowest.
struct FuzzySystem {
  std::string name;                               ///< file stem: "F_1", "B_12", "H_2"
  std::vector<std::string> inputs;                ///< "s1", "s2"
  std::vector<const InputPartition*> partitions;  ///< one per input (owned by the controller)
  std::vector<double> gains;                      ///< g_i: the partition sees g_i x_i
  std::vector<double> consequents;                ///< θ_l, one per grid rule
};

}  // namespace pamctl::fuzzy
