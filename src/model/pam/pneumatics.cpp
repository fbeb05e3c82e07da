/// @file pneumatics.cpp
/// The valves and the chamber (model/pam/pneumatics.hpp): ISO 6358 flow, metering-edge
/// opening, the pressure regulators' static map and its inverse.

#include "pamctl/model/pam/pneumatics.hpp"

#include <algorithm>
#include <cmath>

#include "local.hpp"

namespace pamctl::pam {

// ---- prepared kernels -------------------------------------------------------------
// The formulas of the public functions below with their configuration-only sub-expressions
// passed in precomputed (docs/pam-accuracy.md "Simulation speed"). Each kernel performs the public
// function's floating-point operations in the same order, and a precomputed constant is the
// value the plain formula computes on the fly, so PamArmPlant::derivative(), which calls the
// kernels with constants prepared once in init(), gives bit for bit the plain formulas' results.
namespace kernel {

FlowShape flow_shape(double b, double r_lam) noexcept {
  FlowShape f{b, 1.0 - b, r_lam, 1.0, 1.0 - r_lam, 1.0 / (1.0 - b), 1.0};
  f.phi_lam = flow_sub(r_lam, f);
  f.lam_slope = f.phi_lam / f.omr;
  return f;
}

Opening opening(double dead_band, double blend) noexcept {
  Opening o{dead_band, dead_band + blend, 2.0 * blend, 0.5 * blend, 1.0, blend > 0.0 ? 1.0 / (2.0 * blend) : 0.0, 1.0};
  o.full = opening_raw(1.0, o);
  o.inv_full = 1.0 / o.full;
  return o;
}

}  // namespace kernel

double flow_function(double r, double b, double r_lam) noexcept {
  return kernel::flow_function(r, kernel::flow_shape(b, r_lam));
}

double iso6358_mass_flow(double C, double p_a, double p_b, double b, double r_lam, const GasConstants& g) noexcept {
  return kernel::mass_flow(C * g.rho0 * std::sqrt(g.T0 / g.T), p_a, p_b, kernel::flow_shape(b, r_lam));
}

double valve_opening(double xi, double dead_band, double blend) noexcept {
  return kernel::valve_opening(xi, kernel::opening(dead_band, blend));
}

double regulator_range(const ValveParams& v, double supply) noexcept {
  return v.regulator.pressure_range > 0.0 ? v.regulator.pressure_range : supply;
}

RegulatorSetpoints regulator_setpoints(const ValveParams& v, double p_range, double u) noexcept {
  const double x = local::regulator_command(v, u), d = v.regulator.dead_band;
  return {p_range * local::regulator_shape(x, d), p_range * local::regulator_shape(1.0 - x, d)};
}

double regulator_volts(const ValveParams& v, double p_range, double dp) noexcept {
  const double xa = local::regulator_command_for(v.regulator.dead_band, p_range, dp);
  const double x = v.invert ? 1.0 - xa : xa;
  return std::clamp(v.u_min + x * (v.u_max - v.u_min), v.u_min, v.u_max);
}

double smooth_dead_zone(double e, double a, double w) noexcept {
  const double m = std::abs(e) - a;
  if (m <= 0.0) return 0.0;
  const double r = m < w ? m * m / (2.0 * w) : m - 0.5 * w;
  return e > 0.0 ? r : -r;
}

}  // namespace pamctl::pam
