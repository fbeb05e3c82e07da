/// @file friction.cpp
/// The joint friction (model/pam/friction.hpp).

#include "pamctl/model/pam/friction.hpp"

#include "local.hpp"

namespace pamctl::pam {

double joint_friction(const FrictionParams& f, double dq) noexcept {
  return local::joint_friction(f, 1.0 / f.stribeck_velocity, 1.0 / f.smoothing_velocity, dq);
}

}  // namespace pamctl::pam
