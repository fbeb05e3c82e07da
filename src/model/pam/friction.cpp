/// @file friction.cpp
/// The joint friction (model/pam/friction.hpp).

#include "pamctl/model/pam/friction.hpp"

#include "local.hpp"

namespace pamctl::pam {

double joint_friction(const FrictionParams& f, double dq) noexcept { return local::joint_friction(f, dq); }

}  // namespace pamctl::pam
