#pragma once
/// @file chamber_observer.hpp
/// An estimate of the PAM rig's chamber pressures from what an encoders-only rig knows: the
/// valve command it sent and the joint angles it measured (issue 18; docs/rig-volts.md
/// "Encoders only, volts out").
///
/// @system ChamberObserver
///   inputs:  u_j (the command held over the last period, V), q_j (measured at both ends of it)
///   state:   per joint P̂_ag, P̂_an (absolute, Pa), the spool ξ̂ and the hysteresis elements
///   outputs: P̂_ag, P̂_an per joint
///
/// The observer is a copy of the nominal rig's pneumatics run open loop: over each control
/// period [t − Ts, t] it integrates the rig model's own chamber and valve equations
/// (PamArmPlant::derivative: ISO 6358 edges, polytropic chambers, first-order spool; or the
/// pressure regulator of `valve.type: pressure`) with the held command u, the joint angle
/// interpolated linearly between the two samples and the velocity (q(t) − q(t − Ts))/Ts, so the
/// volume it sees change is exactly the measured displacement. The mechanics of the copy are
/// not used (its q, q̇ are overwritten by the measurement at every sub-step).
///
/// Why it converges without a correction term: the chamber equations are contracting in P. A
/// chamber's flow falls as its pressure rises towards the upstream edge and rises as it falls
/// towards the downstream one, so ∂Ṗ/∂P < 0 at any opening, and an error in P̂ decays at the
/// rate of the open edges (tens of ms with the valve open, the leakage rate, seconds, when it is
/// centred). What it cannot remove is a model error: a wrong conductance, supply or dead
/// volume biases P̂; the position law outside has to absorb that, as it absorbs the force error.
///
/// "Nominal": force_scale 1, the constant supply_pressure (no schedule, no hook), no
/// disturbances, whatever the simulated plant does.
///
/// Integration: classical RK4 with sub-steps of at most `max_substep` (0.25 ms): the stiffest
/// chamber eigenvalue, near equilibrium with an open edge in the ISO 6358 laminar band, is
/// ≈ −3600 1/s, inside RK4's real-axis stability bound 2.78/h = 11 100 1/s.
/// advance() is noexcept and allocation-free (the real-time path).

#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "pamctl/model/pam.hpp"

namespace pamctl {

class ChamberObserver {
 public:
  static constexpr double kMaxSubstep = 2.5e-4;  ///< [s]

  /// `model` is the rig the observer believes in (made nominal as above). Throws
  /// std::invalid_argument for an invalid model.
  explicit ChamberObserver(const PamRigConfig& model);

  [[nodiscard]] std::size_t dof() const noexcept { return n_; }

  /// Starts from the model's own initial pressures (its initial_mode and initial_pressure at
  /// the measured angles q), the spool centred, the hysteresis relaxed.
  void reset(std::span<const double> q) noexcept;

  /// Integrates over one period dt > 0 from the previous sample's angles to q with the held
  /// command u (clamped to the valve's range as the D/A does). Non-finite q or u: no change,
  /// returns false.
  bool advance(std::span<const double> q, std::span<const double> u, double dt) noexcept;

  /// The estimated absolute pressures of joint j [Pa].
  [[nodiscard]] double p_ag(std::size_t j) const noexcept { return x_[plant_->offset(j)]; }
  [[nodiscard]] double p_an(std::size_t j) const noexcept { return x_[plant_->offset(j) + 1]; }

  /// The estimated spool ξ̂ of joint j (flow valves; pressure valves: the lagged command).
  [[nodiscard]] double spool(std::size_t j) const noexcept { return x_[plant_->offset(j) + 2]; }
  /// Overwrites joint j's estimated pressures [Pa, absolute]: a corrected estimate (the fault
  /// diagnosis's chamber predictor, fdi/chamber_residual.hpp, feeds the measurement back).
  void set_pressures(std::size_t j, double p_ag, double p_an) noexcept {
    x_[plant_->offset(j)] = p_ag;
    x_[plant_->offset(j) + 1] = p_an;
  }

  [[nodiscard]] const PamArmPlant& model() const noexcept { return *plant_; }

  /// Takes over o's whole state (pressures, spool, hysteresis, the last angles and the clock):
  /// o must observe a rig of the same layout (the same joints and valve types; its supply or
  /// conductances may differ). Allocation-free: the fault diagnosis's one-step hypotheses
  /// (fdi/chamber_residual.hpp) start from the predictor's state every sample they run.
  void copy_state_from(const ChamberObserver& o) noexcept {
    std::copy(o.x_.begin(), o.x_.end(), x_.begin());
    std::copy(o.q_prev_.begin(), o.q_prev_.end(), q_prev_.begin());
    t_ = o.t_;
  }

 private:
  std::unique_ptr<PamArmPlant> plant_;
  std::size_t n_ = 0, first_ = 0;  ///< first_: index of the first pneumatic state (2 n)
  std::vector<double> x_, xs_, k1_, k2_, k3_, k4_, q_prev_, u_;
  double t_ = 0.0;
};

}  // namespace pamctl
