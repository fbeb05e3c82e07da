/// @file parameters.cpp
/// The fittable parameters (parameters.hpp, identify.hpp): the key paths and their accessors.

#include "parameters.hpp"

#include <stdexcept>

#include "pamctl/identify/identify.hpp"

namespace pamctl::identify {

namespace detail {

const std::vector<Accessor>& accessors() {
  static const std::vector<Accessor> a{
      {"muscle.force_scale", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.force_scale; }, true},
      {"muscle.alpha0_deg", "deg", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.alpha0_deg; }, true},
      {"muscle.eps_max", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.eps_max; }, true},
      {"muscle.r0", "m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.r0; }, true},
      {"muscle.dead_volume", "m^3", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.dead_volume; },
       true},
      {"valve.sonic_conductance", "m^3/(s Pa)",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.sonic_conductance; }, true},
      {"valve.critical_ratio", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.critical_ratio; },
       true},
      {"valve.dead_band", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.dead_band; }, true},
      {"valve.bandwidth", "Hz", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.bandwidth_hz; }, true},
      {"valve.leakage_conductance", "m^3/(s Pa)",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.leakage_conductance; }, true},
      {"friction.coulomb", "N m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.coulomb; }, true},
      {"friction.stiction", "N m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.stiction; }, true},
      {"friction.stribeck_velocity", "rad/s",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.stribeck_velocity; }, true},
      {"friction.viscous", "N m s/rad", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.viscous; },
       true},
      {"hysteresis.width", "N", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].hysteresis.width; }, true},
      {"hysteresis.slip_range", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].hysteresis.slip_range; },
       true},
      {"pulley_radius", "m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].pulley_radius; }, true},
      {"kappa0", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].kappa0; }, true},
      {"P1", "kg m^2", [](PamRigConfig& r, std::size_t) { return &r.arm.P1; }, false},
      {"P2", "kg m^2", [](PamRigConfig& r, std::size_t) { return &r.arm.P2; }, false},
      {"payload", "kg", [](PamRigConfig& r, std::size_t) { return &r.payload; }, false},
      {"polytropic_index", "", [](PamRigConfig& r, std::size_t) { return &r.polytropic_index; }, false},
  };
  return a;
}

const Accessor* find_accessor(const std::string& name) {
  for (const auto& a : accessors())
    if (name == a.name) return &a;
  return nullptr;
}

std::string parameter_list() {
  std::string s;
  for (const auto& a : accessors()) s += (s.empty() ? "" : ", ") + std::string(a.name);
  return s;
}

}  // namespace detail

using detail::Accessor;
using detail::accessors;
using detail::find_accessor;

const std::vector<ParameterInfo>& fittable_parameters() {
  static const std::vector<ParameterInfo> v = [] {
    std::vector<ParameterInfo> out;
    for (const auto& a : accessors()) out.push_back({a.name, a.unit});
    return out;
  }();
  return v;
}

double parameter_value(const PamRigConfig& rig, const std::string& name) {
  const Accessor* a = find_accessor(name);
  if (!a) throw std::invalid_argument("unknown parameter " + name);
  return *a->at(const_cast<PamRigConfig&>(rig), 0);
}

void set_parameter(PamRigConfig& rig, const std::string& name, double value) {
  const Accessor* a = find_accessor(name);
  if (!a) throw std::invalid_argument("unknown parameter " + name);
  if (!a->per_joint) {
    *a->at(rig, 0) = value;
    return;
  }
  for (std::size_t j = 0; j < rig.joints.size(); ++j) *a->at(rig, j) = value;
}

}  // namespace pamctl::identify
