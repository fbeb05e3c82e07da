#pragma once
/// @file parameters.hpp
/// The fittable parameters (private to src/identify/): one accessor per key path of the plant
/// section that `parameters:` may name, behind fittable_parameters(), parameter_value() and
/// set_parameter() (identify.hpp).

#include <cstddef>
#include <string>
#include <vector>

#include "pamctl/model/pam.hpp"

namespace pamctl::identify::detail {

struct Accessor {
  const char* name;
  const char* unit;
  double* (*at)(PamRigConfig&, std::size_t joint);  ///< joint ignored for rig-level values
  bool per_joint;
};

const std::vector<Accessor>& accessors();
/// The accessor of `name`, or null when it is not fittable.
const Accessor* find_accessor(const std::string& name);
/// Every fittable name, comma-separated (for messages).
std::string parameter_list();

}  // namespace pamctl::identify::detail
