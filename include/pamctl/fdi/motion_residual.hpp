#pragma once
/// @file motion_residual.hpp
/// The mechanical residuals of the fault diagnosis (docs/fault-diagnosis.md "Motion residuals"):
/// the generalised-momentum residual and the encoder-consistency residual.
///
/// @system MotionResidual
///   inputs:  q_k, q̇_k (measured), τ̂_k (the joint torque the model believes acts: the nominal
///            muscle torque at the measured pressures minus the nominal friction, or the applied
///            torque of a torque-driven arm)
///   state:   the momentum observer (p₀, ∫), the predictor's q̂, v̂
///   outputs: r_k ≈ τ_true − τ̂ [N m] (MomentumObserver, gain K); ν_k = q_k − q̂⁻_k [rad]
///
/// Momentum residual (De Luca & Mattone 2003): ṙ = K (τ_true − τ̂ − r), a first-order filter of the
/// torque the model misses: a muscle's force error, the payload, an external torque, a loose
/// coupling, an encoder that no longer measures the motion the torques cause.
///
/// Encoder consistency: a one-step prediction of the reading from the arm model driven by the
/// torques, corrected like an α-β tracker,
///
///   â = M(q̂)⁻¹ (τ̂ + r − C1(q̂, v̂) v̂ − G(q̂))
///   q̂⁻_k = q̂ + Ts v̂ + ½ Ts² â,   v̂⁻_k = v̂ + Ts â,   ν_k = q_k − q̂⁻_k
///   q̂ = q̂⁻_k + α ν_k,            v̂ = v̂⁻_k + (β / Ts) ν_k
///
/// The torque residual r in the drive makes the slow model errors vanish from â, so on a healthy
/// rig ν is the reading's noise and quantisation; an encoder that slips, freezes while the arm
/// moves, or loses its gain shows as a jump or a growing ν. update() is noexcept and allocation-free.

#include <memory>

#include "pamctl/control/momentum_observer.hpp"
#include "pamctl/model/rigid_arm.hpp"
#include "pamctl/types.hpp"

namespace pamctl::fdi {

struct MotionResidualParams {
  double momentum_gain = 10.0;  ///< K of the momentum residual [1/s]
  double alpha = 0.5;           ///< α of the reading predictor's correction
  double beta = 0.1;            ///< β of the reading predictor's correction
};

class MotionResidual {
 public:
  /// `arm`: the arm the diagnosis believes in (cloned). Throws std::invalid_argument for gains
  /// out of range (K > 0, 0 < α ≤ 1, 0 ≤ β < 2).
  MotionResidual(const RigidArm& arm, const MotionResidualParams& p);

  /// std(ν) / σ_q for white reading noise σ_q with the predictor exact: sqrt(1 + α²/(1 − (1 − α)²)) (α-β: approx.).
  [[nodiscard]] double sigma_factor() const noexcept;

  void reset(CVecRef q, CVecRef dq) noexcept;
  /// One period dt. Returns false (the residuals keep their values, ν is 0) for non-finite input.
  bool update(CVecRef q, CVecRef dq, CVecRef tau_hat, double dt) noexcept;
  /// The reading predictor restarts from the reading (after a gap in the samples); the momentum
  /// observer and the velocity go on.
  void resync(CVecRef q) noexcept { qh_ = q; }

  [[nodiscard]] const Eigen::VectorXd& torque_residual() const noexcept { return momentum_.residual(); }
  [[nodiscard]] const Eigen::VectorXd& innovation() const noexcept { return nu_; }
  /// The predictor's velocity v̂ after the last update [rad/s].
  [[nodiscard]] const Eigen::VectorXd& velocity() const noexcept { return vh_; }
  /// ν_j's bias per N m of unmodelled torque on joint k: Ts²/β |M⁻¹(q̂)|_jk (the α-β predictor's
  /// steady error to a constant acceleration error is Δa Ts²/β) [rad/(N m)], from the last update.
  [[nodiscard]] double torque_sensitivity(std::size_t j, std::size_t k) const noexcept {
    return sens_(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k));
  }

 private:
  std::unique_ptr<RigidArm> arm_;
  MotionResidualParams p_;
  MomentumObserver momentum_;
  Eigen::VectorXd qh_, vh_, a_, tau_, nu_, e_, a0_, ak_, zero_;
  Eigen::MatrixXd sens_;
};

}  // namespace pamctl::fdi
