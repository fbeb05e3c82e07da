#pragma once
/// @file excitation.hpp
/// @system ExcitationSource
/// An open-loop excitation source for system identification (issue 18 item 5,
/// docs/identification.md): per joint j it outputs
///
///   y_j(t) = bias_j − hold_gain_j (q_j − centre_j) + s_j(t)          (exciting)
///   y_j(t) = bias_j − return_gain_j (q_j − centre_j) − return_damping_j q̇_j   (returning)
///
/// clamped to |y_j − bias_j| ≤ limit_j, in the plant's input unit: on the PAM rig volts
/// relative to the valve centre (make_rig_controller drives this type in volts with volt_gain 1,
/// so u_j = u_centre + y_j; the actuator inverse is never used), on a torque plant N m.
///
/// The signal s_j(t), zero before `start`:
///   * multisine: (A_j / √m) Σ_{i=1..m} sin(2π f_i τ + φ_i), f_i log-spaced over
///     [f_min, f_max] (m = components), Schroeder phases φ_i = −π i (i − 1)/m (low crest
///     factor): the RMS A_j / √2 of one sine of amplitude A_j, peaks somewhat above A_j.
///   * chirp: A_j sin(2π (f_min τ + (f_max − f_min) τ² / (2 T))) with τ taken modulo the sweep
///     time T = sweep (repeats), a linear sweep from f_min to f_max.
///   * steps: a level held for `hold` seconds, levels drawn uniformly in [−A_j, A_j] from a
///     generator seeded with `seed` (the same per run), a new level every hold.
///   with τ = t − start; joint j ≥ 2 shifts its multisine phases by j·π/2 and its step levels
///   come from the same generator one after the other, so the joints are not excited in phase.
///
/// Safety band: when |q_j − centre_j| > band_j, or q_j is not finite, joint j stops exciting
/// and returns (the proportional-derivative pull above, which drives the joint back toward the
/// centre angle); it resumes exciting when |q_j − centre_j| < release · band_j again (release
/// < 1: a hysteresis so it does not chatter at the edge). A non-finite angle keeps the joint
/// returning with y_j = bias_j (the valve centred when bias is 0). The internal signal
/// ctrl.exc.returning<j> is 1 while joint j returns. Pressures are bounded by the supply and
/// the exhaust (a flow valve cannot exceed them); the scenarios bound the supply.
///
/// On a flow valve the volts set a flow, so the pressure difference integrates them: a volts
/// term in −q̇ acts as a stiffness and one in −q as integral action. The return pull therefore
/// leans on the damping (defaults 2 V/rad, 2 V s/rad: on the rig of tests/identify/test_identify.cpp
/// (force_scale 0.8) under the default multisine, joint 1 spent 15 % of a 12 s run returning and
/// stayed within ±0.62 rad for the 0.6 rad band; docs/identification.md).
///
/// Inputs: measured q, q̇ (reference ignored). Output: y (size n). State: the returning flags.
/// update() is noexcept and allocation-free (tests/control/test_excitation.cpp).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

enum class ExcitationSignal { Multisine, Chirp, Steps };

struct ExcitationConfig {
  ExcitationSignal signal = ExcitationSignal::Multisine;
  Eigen::VectorXd amplitude = Eigen::Vector2d(0.3, 0.3);       ///< A_j [input unit: V on the rig]
  Eigen::VectorXd bias = Eigen::Vector2d(0.0, 0.0);            ///< constant offset [V]
  Eigen::VectorXd limit = Eigen::Vector2d(2.0, 2.0);           ///< |y − bias| ≤ limit [V]
  double f_min = 0.5;                                          ///< [Hz]
  double f_max = 4.0;                                          ///< [Hz]
  int components = 8;                                          ///< multisine tones m
  double sweep = 10.0;                                         ///< chirp sweep time T [s]
  double hold = 0.8;                                           ///< steps: level hold time [s]
  int seed = 1;                                                ///< steps: level generator seed
  double start = 0.5;                                          ///< excitation begins [s]
  Eigen::VectorXd centre = Eigen::Vector2d(0.0, 0.0);          ///< centre angle [rad]
  Eigen::VectorXd band = Eigen::Vector2d(0.6, 0.6);            ///< half-width of the safe band [rad]
  double release = 0.5;                                        ///< resume below release · band
  Eigen::VectorXd hold_gain = Eigen::Vector2d(0.0, 0.0);       ///< centring while exciting [V/rad]
  Eigen::VectorXd return_gain = Eigen::Vector2d(2.0, 2.0);     ///< pull while returning [V/rad]
  Eigen::VectorXd return_damping = Eigen::Vector2d(2.0, 2.0);  ///< damping while returning [V s/rad]
};

void visit_params(ParamVisitor& v, ExcitationConfig& c);  ///< params.hpp
[[nodiscard]] ExcitationConfig excitation_defaults(std::string_view plant);

class ExcitationSource final : public Controller, public ControllerIntrospection {
 public:
  /// Throws ParamError naming the key for inconsistent values (f_min ≥ f_max, sizes).
  explicit ExcitationSource(const ExcitationConfig& c);
  [[nodiscard]] std::string_view name() const noexcept override { return "excitation"; }
  void reset(const Measurement& m, const ReferenceSample& r) override;
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  /// The study hooks are this law's own (introspection.hpp).
  [[nodiscard]] const ControllerIntrospection* introspection() const noexcept override { return this; }
  [[nodiscard]] std::string_view adapts() const noexcept override { return "nothing (open-loop excitation)"; }

  /// s_j(t): the excitation signal alone (without bias, centring or the band). No allocation.
  [[nodiscard]] double signal(std::size_t j, double t) const noexcept;
  [[nodiscard]] bool returning(std::size_t j) const noexcept { return returning_[j] != 0; }

 private:
  ExcitationConfig c_;
  std::vector<double> freq_, phase_;  ///< multisine tones
  std::vector<double> levels_;        ///< steps: kStepLevels levels per joint, cycled
  std::vector<unsigned char> returning_;
  static constexpr std::size_t kStepLevels = 256;
};

}  // namespace pamctl
