#pragma once
/// @file sensing.hpp
/// The sensing chain (SPEC §7): from the plant's true state at t_k to the Measurement the
/// controller sees.
///
///   y_k  = Q_enc( q(t_{k−d}) + n_k )          d = delay samples, n_k ~ N(0, σ²) seeded,
///                                             Q_enc = rounding to 2π/encoder_counts;
///                                             then the encoder faults, in scenario order:
///                                             dropout: NaN, stuck: held, slip: y − value,
///                                             gain: y (1 + value (t − start))
///   ẏ_k  = q̇(t_{k−d}), LPF[(y_k − y_{k−1})/Ts], Levant's differentiator or a Kalman filter
///          on (q, q̇) with R = lsb²/12 + σ²   (VelocityEstimator, velocity.hpp)
///   p_k  = P(t_{k−d}) + n_p                   pressure sensors (PAM rig, sensors.pressure)
///
/// `SimulatedSensors` is the simulation-only part (delay line, noise, encoder rounding, fault
/// injection); `SensingChain` puts the velocity estimate behind it. A hardware loop reads real
/// encoder angles and uses VelocityEstimator alone. The noise is drawn per sample joint by joint,
/// then pressure by pressure, from one generator seeded with noise_seed (same seed → same log).

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "pamctl/loop/faults.hpp"
#include "pamctl/loop/velocity.hpp"
#include "pamctl/types.hpp"

namespace pamctl {

struct SensorConfig {
  long encoder_counts = 0;       ///< counts per revolution (rig: 14400); 0 = no quantisation
  double noise_std = 0.0;        ///< white Gaussian noise on the angle before the encoder [rad]
  std::uint64_t noise_seed = 1;  ///< seed of the noise generator (same seed → same log)
  int delay = 0;                 ///< measurement delay [samples]
  VelocitySource velocity = VelocitySource::True;
  double velocity_cutoff_hz = 50;     ///< low-pass cutoff of the difference velocity [Hz]
  double velocity_lipschitz = 10;     ///< Levant: bound L on |q̈| [rad/s²]
  double velocity_process_noise = 1;  ///< Kalman: white-acceleration intensity [rad²/s³]
  bool pressure = false;              ///< chamber pressure sensors (PAM rig): Measurement::p
  double pressure_noise_std = 0;      ///< [Pa]
  [[nodiscard]] bool ideal_joints() const noexcept {
    return encoder_counts == 0 && noise_std == 0.0 && delay == 0 && velocity == VelocitySource::True;
  }
  /// The encoder's resolution 2π/encoder_counts [rad] (0 without quantisation).
  [[nodiscard]] double resolution() const noexcept;
  /// The estimator settings these sensors imply: L, q_a and R = resolution()²/12 + noise_std².
  [[nodiscard]] VelocityOptions velocity_options() const noexcept;
};

class SimulatedSensors {
 public:
  /// `faults`: the encoder faults among them (dropout, stuck, slip, gain) are applied (others
  /// are ignored). `pressures`:
  /// pressure sensors to read (0 = none). Throws std::invalid_argument on settings out of range.
  SimulatedSensors(const SensorConfig& c, const std::vector<Fault>& faults, std::size_t joints, std::size_t pressures);

  /// Restarts the run: the next read() fills the delay line with its truth (before the run the
  /// sensors have always read the initial state) and the noise restarts from the seed.
  void reset() noexcept;
  /// Reads the sensors at sample time t. In: this sample's true joint state and, when there are
  /// pressure sensors, true pressures. Out: the readings of sample k − delay: out.q (noisy,
  /// quantised, NaN when missing), out.dq (the delayed true velocity, for the estimator) and
  /// out.p (sized to the pressure count). Real-time safe: no allocation.
  void read(double t, const Measurement& truth, std::span<const double> p_true, Measurement& out) noexcept;

 private:
  SensorConfig c_;
  std::vector<Fault> faults_;  // encoder faults, in scenario order (the last active one wins)
  std::size_t n_, np_, hist_;
  std::size_t head_ = 0;
  bool first_ = true;
  double lsb_;
  std::vector<double> qh_, dqh_, ph_, stuck_value_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
};

/// The noise these sensors and this velocity estimator leave on the readings (types.hpp), measured
/// by running them on a known signal: q(t) = 0.2 sin(2π 0.2 t) rad (|q̈| ≤ 0.32 rad/s²), 20 000
/// samples at `period`, the first 2 000 discarded, the noise seeded with noise_seed + 1, no
/// delay and no faults (a delay is a lag, not noise). The same value for every joint. All zero
/// for ideal joints.
[[nodiscard]] SensingNoise measure_sensing_noise(const SensorConfig& c, std::size_t joints, double period);

/// Simulated sensors, then the velocity estimate: the truth in, the controller's Measurement out.
class SensingChain {
 public:
  SensingChain(const SensorConfig& c, const std::vector<Fault>& faults, std::size_t joints, std::size_t pressures,
               double period);
  void reset() noexcept;
  /// One sample (see SimulatedSensors::read and VelocityEstimator::update). No allocation.
  void measure(double t, const Measurement& truth, std::span<const double> p_true, Measurement& out) noexcept {
    sensors_.read(t, truth, p_true, out);
    velocity_.update(out.q, out.dq);
  }

 private:
  SimulatedSensors sensors_;
  VelocityEstimator velocity_;
};

}  // namespace pamctl
