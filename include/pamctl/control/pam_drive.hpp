#pragma once
/// @file pam_drive.hpp
/// How a controller drives the PAM rig in volts (SPEC §7, docs/rig-volts.md "Controllers in volts").
///
/// `PamDrive` wraps any torque-level controller (the inner law) and turns its output into the
/// valve voltages u_j ∈ [0, 10] V (the simulator saturates and D/A-quantises them):
///
/// * **volts** — u_j = u_centre + g_v,j · y_j: the inner law's output y is read directly as a
///   voltage offset from the centred valve (g_v in V per unit of y). An adaptive law whose
///   input gain is estimated (EAFSMC's B̂) absorbs the unknown volts→acceleration gain; this
///   is how the paper runs EAFSMC on the rig. No model and no pressure sensors are needed.
/// * **inverse** — an actuator inverse for model-based laws (SMC, CTC, PID, FSMC, …): the
///   inner output is a desired joint torque τ_d,j; the nominal muscle model (Tondu–Lopez, no
///   hysteresis, nominal force_scale 1) and the measured chamber pressures give the torque the
///   pair delivers now, τ̂_j = R (A(ε_ag) P_g,ag − A(ε_an) P_g,an) with A(ε) = F_TL(1 Pa, ε);
///   a proportional torque loop sets the valve:
///       u_j = u_centre + k_τ,j (τ_d,j − τ̂_j) + u_db tanh((τ_d,j − τ̂_j)/δ_τ)
///   (u_db compensates the spool overlap). It needs pressure sensors (`sensors.pressure`).
///   On pressure regulators (`valve.type: pressure`) the inverse is static instead: the
///   setpoint difference ΔP whose nominal torque is τ_d (with the channel's fixed co-contraction
///   P_ag + P_an = Σ), ΔP = (2 τ_d / R − (A_ag − A_an) Σ) / (A_ag + A_an), through
///   pam::regulator_volts; the measured pressures are then only logged (τ̂).
/// * **observer** — the same torque loop on pressures estimated by a ChamberObserver (the
///   nominal rig's pneumatics run open loop on the sent command and the measured angles):
///   what an encoders-only rig can do (docs/rig-volts.md "Encoders only, volts out"). No
///   pressure sensors are needed.
///
/// The inner controller is frozen whenever the drive is (freeze_adaptation is forwarded).
/// update() is noexcept and allocation-free like every controller.

#include <memory>
#include <vector>

#include "pamctl/control/chamber_observer.hpp"
#include "pamctl/control/controller.hpp"
#include "pamctl/control/momentum_observer.hpp"
#include "pamctl/model/pam.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class DriveMode { Volts, Inverse, Observer };

struct PamDriveConfig {
  DriveMode mode = DriveMode::Inverse;                    ///< scenarios set it from controller.drive (make_controller)
  Eigen::VectorXd volt_gain = Eigen::Vector2d(1.0, 1.0);  ///< g_v [V per unit of the inner output]
  Eigen::VectorXd torque_gain = Eigen::Vector2d(1.0, 1.0);  ///< k_τ [V/(N m)]
  double dead_band_compensation = 0.1;                      ///< u_db [V]
  double dead_band_torque = 0.05;                           ///< δ_τ [N m]
  /// Mode observer: the observer's valve conductance (every metering edge) relative to the rig
  /// model's. 1 = the model's own; other values study what a wrong conductance does (the rig's
  /// C is not sourced: docs/rig-components.md) or correct a model known to be off.
  double observer_conductance_scale = 1.0;
  /// Mode observer: K [1/s] of a MomentumObserver that adds to the estimated torque what the
  /// arm's measured momentum says it misses (a biased pressure estimate, force error, friction).
  /// 0: none, the torque loop trusts the chamber observer alone. Default 5 1/s: with the rig's
  /// valve conductance 4.4 times off it cuts SMC's RMSE 7-fold, and costs little at the right one
  /// (docs/rig-volts.md "Encoders only, volts out", scripts/observer-sensitivity.py).
  double observer_momentum_gain = 5.0;
};

/// volt_gain, torque_gain, dead_band_compensation, dead_band_torque (params.hpp; `mode` is the
/// scenario's controller.drive).
void visit_params(ParamVisitor& v, PamDriveConfig& c);

class PamDrive final : public Controller {
 public:
  /// `model` is the nominal rig the inverse believes in (its muscles, pulleys, κ0, valves).
  /// Throws std::invalid_argument on size mismatches or non-positive gains.
  PamDrive(std::unique_ptr<Controller> inner, const PamDriveConfig& c, const PamRigConfig& model);

  [[nodiscard]] std::string_view name() const noexcept override { return inner_->name(); }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  [[nodiscard]] std::string_view fault_detail() const noexcept override { return inner_->fault_detail(); }
  /// The study hooks are the inner law's (one pointer), so that no caller needs to unwrap the drive.
  [[nodiscard]] const ControllerIntrospection* introspection() const noexcept override {
    return inner_->introspection();
  }
  /// A drive like this one around `law` (the inner's own rewrap first): the Lyapunov monitor's
  /// repeat (lyapunov_rerun_of) must drive the rig in volts like the first run.
  [[nodiscard]] std::unique_ptr<Controller> rewrap(std::unique_ptr<Controller> law) const override;

  [[nodiscard]] const Controller& inner() const noexcept { return *inner_; }
  [[nodiscard]] Controller& inner() noexcept { return *inner_; }
  [[nodiscard]] DriveMode mode() const noexcept { return c_.mode; }
  /// The observer of drive mode observer (nullptr in the other modes).
  [[nodiscard]] const ChamberObserver* observer() const noexcept { return observer_.get(); }
  /// Pressure valves (inverse and observer modes): the volts whose regulator setpoints give
  /// joint j the torque `tau` at angle q in the nominal model (pam::regulator_volts).
  [[nodiscard]] double pressure_volts(std::size_t j, double q, double tau) const noexcept;
  /// τ̂_j of the nominal model at the given pressures [Pa, absolute] and angle (inverse mode).
  [[nodiscard]] double model_torque(std::size_t j, double q, double p_ag, double p_an) const noexcept;

 private:
  std::unique_ptr<Controller> inner_;
  PamDriveConfig c_;
  PamRigConfig model_;  ///< for rewrap()
  std::vector<pam::MuscleConstants> mc_;
  std::vector<double> R_, kappa0_, neutral_, centre_;
  std::vector<ValveParams> valve_;
  std::vector<double> p_range_, co_sum_;  ///< pressure valves: full-scale setpoint, ag + an setpoints at the centre
  double patm_ = 101325.0;
  Eigen::VectorXd y_, tau_hat_;
  std::unique_ptr<ChamberObserver> observer_;   ///< mode observer
  Eigen::VectorXd u_sent_;                      ///< mode observer: the command of the last update
  std::unique_ptr<MomentumObserver> momentum_;  ///< mode observer with observer_momentum_gain > 0
  bool first_update_ = true, first_momentum_ = true;
};

}  // namespace pamctl
