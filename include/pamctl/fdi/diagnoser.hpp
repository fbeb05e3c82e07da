#pragma once
/// @file diagnoser.hpp
/// Model-based fault detection and isolation in the loop (issue 34, docs/fault-diagnosis.md):
/// the residuals of the models the loop already has, a CUSUM test per residual, and the signature
/// table that names the faulty component. One implementation for the simulator and the
/// real-time loop (LoopParts owns it; scenario key `fdi:`).
///
/// @system FaultDiagnoser
///   inputs:  y_k (measured q, q̇ and, when sensed, the chamber pressures), u_{k−1} (the input the
///            plant held over the last period)
///   state:   MotionResidual, ChamberResidual (PAM rig), one Cusum per residual, the isolation window
///   outputs: fdi.* log columns; on isolation the component, joint and the residual values that
///            decided it (detail()), which the supervisor turns into the safe state
///
/// Per sample k (after a warm-up of `warmup` seconds in which the CUSUMs do not accumulate):
///
///   τ̂_k   = Σ R (A(ε_ag) P_g,ag − A(ε_an) P_g,an) − τ_f(q̇)    nominal muscles at the measured
///                                                              (or, unsensed, the observer's) pressures;
///                                                              a torque-driven arm: τ̂ = u_{k−1}
///   r_k, ν_q,k                                                MotionResidual
///   ν_P,k                                                     ChamberResidual (pressures sensed)
///   z = ν_q / σ_q,  ν_P / σ_ν,P,  r / (σ_τ + ρ |τ̂|)           normalised residuals
///   g ← CUSUM(z) per residual; the first alarm opens the isolation window; at its end
///   isolate() names the component from every alarm set by then.
///
/// update() allocates nothing, locks nothing, throws nothing.

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pamctl/fdi/chamber_residual.hpp"
#include "pamctl/fdi/cusum.hpp"
#include "pamctl/fdi/isolation.hpp"
#include "pamctl/fdi/motion_residual.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

class Plant;
class PamArmPlant;

namespace fdi {

struct FdiConfig {
  bool enabled = false;            ///< run the diagnosis (scenario `fdi.enabled`)
  bool act = true;                 ///< an isolated fault enters the safe state (false: logged and reported only)
  double warmup = 0.05;            ///< the CUSUMs start after this long [s] (the predictors settle)
  double isolation_window = 0.01;  ///< from the first alarm to the decision [s]
  /// While the two best explanations of the chambers' evidence lie within isolation_margin
  /// (σ², fdi::hypothesis_fit), the decision waits for more samples, up to this long [s].
  double isolation_window_max = 0.05;
  double isolation_margin = 2.0;  ///< [σ²] (docs/fault-diagnosis.md "Isolation")
  double chamber_gain = 0.1;      ///< L of the chamber predictor
  MotionResidualParams motion;
  /// σ of the pressure readings [Pa]: 0 = the sensors' pressure_noise_std, at least pressure_floor.
  double pressure_sigma = 0.0;
  double pressure_floor = 300.0;  ///< [Pa]
  /// σ of the angle readings [rad]: 0 = from the sensors, sqrt(lsb²/12 + noise_std²), at least angle_floor.
  double angle_sigma = 0.0;
  double angle_floor = 1e-5;      ///< [rad]
  double torque_sigma = 1.0;      ///< σ_τ: the torque residual's absolute scale [N m] (hysteresis: ±0.8 N m healthy)
  double torque_relative = 0.35;  ///< ρ: plus this fraction of |τ̂| (the muscles' force error)
  /// The frozen reading (docs/fault-diagnosis.md "Isolation"): a joint whose reading has not
  /// changed for at least `frozen_samples` samples when an alarm of that joint is decided, after
  /// it last changed at a speed of at least `frozen_speed` (over the 10 samples before the
  /// change), is named its encoder's fault. It only relabels an alarm the residuals raised, so it
  /// adds no false alarm. Also, where the angle noise dithers the reading across counts, a
  /// reading unchanged for longer than a healthy one stays with probability 10⁻⁶, whatever the
  /// speed. 0 = off.
  double frozen_samples = 8.0;
  /// [rad/s]; 0 = from the readings: 6 σ_q √2 / (10 Ts), the window speed's 6-σ noise.
  double frozen_speed = 0.0;
  CusumParams encoder{1.5, 8.0}, chamber{1.0, 12.0}, torque{1.0, 40.0};
};

/// What the readings are (the loop's SensorConfig says it).
struct FdiSensing {
  bool pressures = false;         ///< chamber pressures are measured
  double angle_resolution = 0.0;  ///< encoder count [rad] (0: none)
  double angle_noise = 0.0;       ///< σ of the angle noise [rad]
  double pressure_noise = 0.0;    ///< σ of the pressure noise [Pa]
  int delay = 0;                  ///< the readings' latency [samples]: the inputs are compared that much later
};

/// The diagnosis of a run (metrics.json "fdi", the result structs).
struct FdiSummary {
  bool enabled = false;
  bool detected = false;        ///< a residual's CUSUM crossed its threshold
  double detection_time = 0.0;  ///< first alarm [s]
  double isolation_time = 0.0;  ///< the table's decision [s]
  std::string component;        ///< to_string(Component)
  std::size_t joint = 0;        ///< 1-based
  std::string detail;           ///< the residuals that decided it, in words
  /// The largest CUSUM statistic of each residual kind over the run (what a healthy run's
  /// thresholds are calibrated against), and the thresholds.
  double peak_encoder = 0.0, peak_chamber = 0.0, peak_torque = 0.0;
  double threshold_encoder = 0.0, threshold_chamber = 0.0, threshold_torque = 0.0;
};

class FaultDiagnoser {
 public:
  /// `plant` is the model (a PamArmPlant: made nominal as ChamberObserver does; any other
  /// plant: its rigid arm with the input as the joint torque). Throws std::invalid_argument for
  /// settings out of range or a plant it cannot model.
  FaultDiagnoser(const Plant& plant, const FdiConfig& c, const FdiSensing& sensors, double period);
  ~FaultDiagnoser();

  /// fdi.* columns: per joint r_tau<j>, nu_q<j>, [nu_ag<j>, nu_an<j>], g_q<j>, [g_ag<j>, g_an<j>],
  /// g_tau<j>, then fdi.alarm (0 none, else the Component code) and fdi.joint (1-based, 0 none).
  [[nodiscard]] static std::vector<std::string> signal_names(std::size_t n, bool pressures);
  [[nodiscard]] std::size_t signal_count() const noexcept { return names_; }

  void reset(const Measurement& m) noexcept;
  /// Sample t: y (after the supervisor's hold), the input held over the last period. Returns true
  /// in the sample the table names a component.
  bool update(double t, const Measurement& y, CVecRef u_applied) noexcept;

  /// Whether an isolated fault enters the safe state (FdiConfig::act).
  [[nodiscard]] bool acts() const noexcept { return c_.act; }
  [[nodiscard]] bool isolated() const noexcept { return decided_.component != Component::None; }
  [[nodiscard]] const Isolation& isolation() const noexcept { return decided_; }
  /// The decision in words (NUL-terminated, fixed buffer: no allocation).
  [[nodiscard]] const char* detail() const noexcept { return detail_.data(); }
  /// Writes signal_count() values (the fdi.* columns of this sample).
  void write(double* out) const noexcept;
  [[nodiscard]] FdiSummary summary() const;

 private:
  struct Tests;  // the CUSUMs, one per residual
  void torque_estimate(const Measurement& y, CVecRef u) noexcept;
  void decide(double t) noexcept;
  void collect_evidence(bool armed) noexcept;
  void latch_alarms(bool chambers) noexcept;

  FdiConfig c_;
  std::size_t n_, names_;
  bool pressures_;
  double period_, sigma_q_, sigma_p_;
  const PamArmPlant* rig_ = nullptr;  ///< the chamber residual's nominal model (rig only)
  std::unique_ptr<ChamberResidual> chambers_;
  std::unique_ptr<MotionResidual> motion_;
  std::unique_ptr<Tests> tests_;
  std::vector<double> xs_, q_, u_, p_;
  std::vector<double> tau_scale_;  ///< σ_τ + ρ |τ̂_k| per joint, this sample
  // The inputs sent over the last delay + 1 periods (a ring, oldest at head_): a reading delayed
  // by d samples is compared with the input of d periods before the last.
  std::vector<double> sent_;
  std::size_t delay_ = 0, head_ = 0;
  Eigen::VectorXd u_old_;
  // The frozen reading per joint: the last reading, how many samples it has not changed since,
  // and the window speed at which it last changed; the last kFrozenWindow readings (a ring).
  static constexpr std::size_t kFrozenWindow = 10;
  struct Frozen {
    double q = 0.0, v0 = 0.0;
    std::size_t samples = 0;
  };
  std::vector<Frozen> frozen_;
  std::vector<double> readings_;  ///< n × kFrozenWindow, oldest at ring_
  std::size_t ring_ = 0;
  double frozen_speed_ = 0.0;   ///< [rad/s]
  double frozen_dither_ = 0.0;  ///< samples a dithering healthy reading cannot stand still (0: no dither)
  void track_readings(double dt) noexcept;
  Eigen::VectorXd tau_hat_;
  std::vector<JointSignature> sig_;
  double t_prev_ = 0.0, t0_ = 0.0, first_alarm_ = -1.0, first_ever_ = -1.0, decided_t_ = 0.0;
  bool started_ = false;
  Isolation decided_;
  std::array<char, 200> detail_{};
};

}  // namespace fdi
}  // namespace pamctl
