/// @file muscle.cpp
/// The muscle (model/pam/muscle.hpp): Tondu–Lopez constants, force, volume, wall and the
/// Maxwell-slip hysteresis elements.

#include "pamctl/model/pam/muscle.hpp"

#include <cmath>
#include <numbers>

#include "local.hpp"

namespace pamctl::pam {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

// ---- prepared kernels -------------------------------------------------------------
// The formulas of the public functions below with their configuration-only sub-expressions
// passed in precomputed (docs/pam-accuracy.md "Simulation speed"). Each kernel performs the public
// function's floating-point operations in the same order, and a precomputed constant is the
// value the plain formula computes on the fly, so PamArmPlant::derivative(), which calls the
// kernels with constants prepared once in init(), gives bit for bit the plain formulas' results.
namespace kernel {

MuscleFactors muscle_factors(const MuscleConstants& c) noexcept {
  return {c.area * c.l0, 3.0 * c.kv, c.force_scale * c.area, c.a / (3.0 * c.kv)};
}

}  // namespace kernel

MuscleConstants muscle_constants(const MuscleParams& p) {
  MuscleConstants c;
  const double a0 = p.alpha0_deg * kDeg;
  c.l0 = p.l0;
  c.r0 = p.r0;
  c.area = std::numbers::pi * p.r0 * p.r0;
  c.a = 3.0 / std::pow(std::tan(a0), 2);
  c.b = 1.0 / std::pow(std::sin(a0), 2);
  c.k = (1.0 - std::sqrt(c.b / c.a)) / p.eps_max;  // a (1 − k ε_max)² = b
  c.kv = p.volume_model == MuscleVolumeModel::EnergyConsistent ? c.k : 1.0;
  c.eps_max = p.eps_max;
  c.dead_volume = p.dead_volume;
  c.force_scale = p.force_scale;
  c.wall_stiffness = p.wall_stiffness;
  c.wall_damping = p.wall_damping;
  return c;
}

double tondu_lopez_force(const MuscleConstants& c, double p_gauge, double eps) noexcept {
  return kernel::tondu_lopez_force(c, kernel::muscle_factors(c), p_gauge, eps);
}

double muscle_volume(const MuscleConstants& c, double eps) noexcept {
  return kernel::muscle_volume(c, kernel::muscle_factors(c), eps);
}

double muscle_volume_slope(const MuscleConstants& c, double eps) noexcept {
  return kernel::muscle_volume_slope(c, kernel::muscle_factors(c), eps);
}

double wall_force(const MuscleConstants& c, double eps, double deps) noexcept {
  return local::wall_force(c, eps, deps);
}

MaxwellSlip::MaxwellSlip(const HysteresisParams& p) : inv_p_ref_(1.0 / p.p_ref), p_(p.sharpness) {
  const auto N = static_cast<std::size_t>(p.elements);
  delta_.resize(N);
  k_.resize(N);
  inv_delta_.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    delta_[i] = static_cast<double>(i + 1) / static_cast<double>(N) * p.slip_range;
    k_[i] = p.width / (2.0 * static_cast<double>(N) * delta_[i]);
    inv_delta_[i] = 1.0 / delta_[i];
  }
}

void MaxwellSlip::rates(const double* z, double dx, double* dz) const noexcept { local::slip_rates(*this, z, dx, dz); }

double MaxwellSlip::force(const double* z) const noexcept { return local::slip_force(*this, z); }

}  // namespace pamctl::pam
