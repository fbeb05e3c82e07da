#pragma once
/// @file local.hpp
/// Inline bodies shared by the model/pam/ sources (private to src/model/pam/): the public
/// functions are interposable in the shared-library build (-fPIC), so the compiler may not inline
/// them into PamArmPlant::derivative(); these copies it may (the public functions call them: one
/// definition). Also the regulators' command helpers and the config checks' error helpers.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "pamctl/model/pam/friction.hpp"
#include "pamctl/model/pam/muscle.hpp"
#include "pamctl/model/pam/pneumatics.hpp"

namespace pamctl::pam::local {

[[noreturn]] inline void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("PamRigConfig." + field + ": " + why);
}

inline void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) bad(field, why);
}

inline bool finite(double v) { return std::isfinite(v); }

// Pressure regulators: s(c) = max(0, (c − d)/(1 − d)).
inline double regulator_shape(double c, double d) noexcept { return std::max(0.0, (c - d) / (1.0 - d)); }

// The agonist's normalised command x (after `invert`) for volts u.
inline double regulator_command(const ValveParams& v, double u) noexcept {
  const double x = (std::clamp(u, v.u_min, v.u_max) - v.u_min) / (v.u_max - v.u_min);
  return v.invert ? 1.0 - x : x;
}

// The agonist's normalised command whose setpoints differ by dp (clamped to ±p_range).
inline double regulator_command_for(double d, double p_range, double dp) noexcept {
  if (!(p_range > 0.0)) return 0.5;
  const double D = std::clamp(dp / p_range, -1.0, 1.0) * (1.0 - d);
  if (D > 1.0 - 2.0 * d) return D + d;           // antagonist at 0
  if (D < -(1.0 - 2.0 * d)) return D + 1.0 - d;  // agonist at 0
  return 0.5 * (D + 1.0);                        // both active
}

inline double wall_force(const MuscleConstants& c, double eps, double deps) noexcept {
  if (eps >= 0.0) return 0.0;
  const double d = -eps, dd = -deps;  // penetration and its rate
  return std::max(0.0, c.wall_stiffness * d + c.wall_damping * d * dd);
}

// Joint friction (docs/pam-friction-hysteresis.md "Joint friction"):
//   τ_f = (F_c + (F_s − F_c) exp(−w²)) tanh(v) + b q̇,  w = q̇ / v_s,  v = q̇ / v_ε,
// with tanh(v) = sign(v) (1 − e)/(1 + e), e = exp(−2|v|): two calls of glibc's exp instead of
// exp and tanh (whose expm1 costs more), within 4 ulp of 1 of std::tanh (absolute; tests/model/test_rig_accuracy.cpp).
// The exponentials are skipped where their double result is exact without them: exp(−w²) is +0 for w² > 746
// (underflow), tanh(v) is ±1 for |v| ≥ 22.
// inv_vs, inv_ve: 1/v_s and 1/v_ε (prepared once by the plant; the public function computes them).
inline double joint_friction(const FrictionParams& f, double inv_vs, double inv_ve, double dq) noexcept {
  const double w = dq * inv_vs, v = dq * inv_ve;
  const double stribeck = w * w > 746.0 ? 0.0 : std::exp(-w * w);
  double smooth = v >= 22.0 ? 1.0 : -1.0;
  if (std::abs(v) < 22.0) {
    const double e = std::exp(-2.0 * std::abs(v));
    smooth = std::copysign((1.0 - e) / (1.0 + e), v);
  }
  return (f.coulomb + (f.stiction - f.coulomb) * stribeck) * smooth + f.viscous * dq;
}

// r^p by squaring (p = 8: three multiplications); rp starts at 1 as before, so 1 · r^8 = r^8.
inline double power(double base, int p) noexcept {
  double rp = 1.0;
  for (int e = p; e > 0; e >>= 1) {
    if (e & 1) rp *= base;
    base *= base;
  }
  return rp;
}

// dz_i = dx (1 − |z_i/Δ_i|^P) (|z_i| times 1/Δ_i) when loading towards the slip threshold (dx z_i > 0), dx when
// unloading or at rest (the element is elastic). Written without a branch on the element so the
// compiler can vectorise it (the |z|/Δ of an unloading element is computed and not used); P is a
// template parameter for the default sharpness so the power unrolls.
template <int P>
inline void slip_rates_p(const double* inv_delta, std::size_t n, int p, const double* z, double dx,
                         double* dz) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::abs(z[i]) * inv_delta[i];
    double rp;
    if constexpr (P == 8) {  // power(r, 8) step for step: 1 · ((r²)²)²
      const double r2 = r * r, r4 = r2 * r2;
      rp = r4 * r4;
    } else {
      rp = power(r, p);
    }
    const double loading = dx * (1.0 - rp);
    dz[i] = dx * z[i] > 0.0 ? loading : dx;
  }
}

inline void slip_rates(const MaxwellSlip& m, const double* z, double dx, double* dz) noexcept {
  const auto& delta = m.inverse_thresholds();
  if (m.sharpness() == 8)
    slip_rates_p<8>(delta.data(), delta.size(), 8, z, dx, dz);
  else
    slip_rates_p<0>(delta.data(), delta.size(), m.sharpness(), z, dx, dz);
}

inline double slip_force(const MaxwellSlip& m, const double* z) noexcept {
  const auto& k = m.stiffnesses();
  double f = 0.0;
  for (std::size_t i = 0; i < k.size(); ++i) f += k[i] * z[i];
  return f;
}

}  // namespace pamctl::pam::local
