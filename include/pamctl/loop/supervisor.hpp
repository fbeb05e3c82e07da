#pragma once
/// @file supervisor.hpp
/// The loop's supervisor: one implementation for every controller, on simulation and hardware.
/// Each sample it checks the measurement (finite, plausible jump, not stale while the reference
/// moves, within the tracking watchdog) and the command (persistent saturation). While the
/// command saturates or a fault is active, adaptation is frozen (Controller::freeze_adaptation).
/// On a detected fault it enters the safe state (the actuation chain then delivers every
/// actuator's neutral input, the controller is no longer called) for the rest of the run;
/// `safe_state: false` reports without stopping.
///
/// Per sample, in this order:
///
///   check_measurement(t, y_k, r_k, u_{k−1})   → safe(), fault_now()
///   [controller update unless safe()]  [actuation of the command or of the safe state]
///   check_saturation(t, saturated)            → true: entered the safe state now (re-actuate)
///   end_sample()                              → freeze adaptation for the next update
///
/// The per-sample calls allocate nothing, lock nothing, throw nothing: a fault is recorded as a
/// SupervisorEvent (what, which joint, when, the numbers), and describe() words it afterwards.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl {

struct SupervisorConfig {
  bool enabled = true;               ///< run the checks below
  double max_velocity = 50.0;        ///< reading jumps faster than this are implausible [rad/s]
  double stale_time = 0.5;           ///< an unchanged reading for this long while the reference moves … [s]
  double stale_motion = 0.1;         ///< … by more than this …
  double stale_command = 0.5;        ///< … and the applied command by more than this [V or N m] is stale
  double saturation_time = 1.0;      ///< continuous command saturation for this long is a fault [s]
  double tracking_limit = 0.0;       ///< measured |q − q_d| beyond this … (0 = off; rig scenarios: 0.75 rad)
  double tracking_time = 1.0;        ///< … for this long without a break is a fault (watchdog) [rad, s]
  bool freeze_on_saturation = true;  ///< freeze adaptation in every sample where a command saturates
  bool safe_state = true;            ///< enter the safe state on a detected fault (false: report only)
  /// A missing reading (non-finite angle or velocity: an encoder dropout, a lost state packet)
  /// is replaced by the joint's last reading for up to this many samples in a row; one more is
  /// a NotFinite fault. 0: every missing reading is a fault.
  std::size_t hold_missing = 0;
};

/// Which check found a fault.
/// Diagnosis: the fault diagnosis (fdi/diagnoser.hpp) isolated a component.
enum class SupervisorCheck : std::uint8_t { NotFinite, Jump, Stale, Tracking, Saturation, Diagnosis };

/// A detected fault: the check, the joint (0-based), the sample time and the check's numbers
/// (Jump: |Δy|; Stale: how far the reference moved, how much the command changed; Diagnosis:
/// the diagnosis's own words, `detail`).
struct SupervisorEvent {
  SupervisorCheck check = SupervisorCheck::NotFinite;
  std::size_t joint = 0;
  double t = 0.0;
  double value = 0.0, value2 = 0.0;
  std::array<char, 200> detail{};
};

class Supervisor {
 public:
  /// period: the control period [s]; neutral: each actuator's safe input (the stale check's
  /// command reference before the first change); encoder_resolution [rad] and noise_std [rad]
  /// of the angle readings widen the jump tolerance (+2 counts + 6σ) and the stale motion
  /// (at least 4 counts). Throws std::invalid_argument unless period > 0.
  Supervisor(const SupervisorConfig& c, double period, std::vector<double> neutral, double encoder_resolution = 0.0,
             double noise_std = 0.0);

  /// Starts a run at the initial measurement and reference: no fault, not safe, counters zero.
  void reset(const Measurement& m, const ReferenceSample& r) noexcept;
  /// Before check_measurement: a missing joint reading within hold_missing samples of the
  /// last one is replaced by it (counted in held_samples()); otherwise y is left as it is.
  void hold_missing(Measurement& y) noexcept;
  /// Opens sample t: checks the measurement y against the reference r and the command the plant
  /// received over the last period (u_applied). No-op (besides opening) when disabled or safe.
  void check_measurement(double t, const Measurement& y, const ReferenceSample& r,
                         Eigen::Ref<const Eigen::VectorXd> u_applied) noexcept;
  /// The fault diagnosis named a faulty component (its words in `detail`, cut to 199 bytes):
  /// a fault like the checks' own (the safe state unless safe_state is false). No-op when
  /// disabled or safe.
  void enter_diagnosis(double t, std::size_t joint, const char* detail) noexcept;
  /// The actuation chain's saturation flags of this sample (one per actuator; ignored once
  /// safe). Returns true when a persistent saturation entered the safe state just now, so the
  /// caller actuates the safe state in this very sample.
  bool check_saturation(double t, std::span<const std::uint8_t> saturated) noexcept;
  /// Closes the sample; returns whether adaptation is frozen for the next update (safe, a
  /// measurement fault now, or saturation with freeze_on_saturation).
  bool end_sample() noexcept;

  [[nodiscard]] bool safe() const noexcept { return safe_; }
  [[nodiscard]] double safe_time() const noexcept { return safe_time_; }  ///< when safe() became true [s]
  [[nodiscard]] bool fault_now() const noexcept { return fault_now_; }    ///< a measurement fault this sample
  [[nodiscard]] bool saturated() const noexcept { return saturated_; }    ///< some command saturated this sample
  [[nodiscard]] const std::optional<SupervisorEvent>& first_fault() const noexcept { return first_; }
  [[nodiscard]] std::size_t saturated_samples() const noexcept { return saturated_samples_; }
  [[nodiscard]] std::size_t frozen_samples() const noexcept { return frozen_samples_; }
  [[nodiscard]] std::size_t held_samples() const noexcept { return held_samples_; }  ///< joint readings held
  /// The fault in words, e.g. "stale measurement: joint 1 reading unchanged for 0.500000 s while
  /// the reference moved … at t = 2.5000 s" (allocates: call it outside the cycle).
  [[nodiscard]] std::string describe(const SupervisorEvent& e) const;
  /// The same words into buf (cut to size − 1 bytes, NUL-terminated): no allocation, for the
  /// real-time cycle (the live scope's banner). Returns the full length.
  std::size_t describe(const SupervisorEvent& e, char* buf, std::size_t size) const noexcept;

 private:
  void enter_fault(SupervisorCheck check, std::size_t joint, double t, double value = 0.0,
                   double value2 = 0.0) noexcept;

  SupervisorConfig c_;
  std::vector<double> neutral_;
  double jump_limit_, stale_motion_;
  std::size_t err_samples_, stale_samples_, sat_samples_;
  bool first_sample_ = true, safe_ = false, fault_now_ = false, saturated_ = false;
  double safe_time_ = 0.0;
  std::optional<SupervisorEvent> first_;
  std::size_t saturated_samples_ = 0, frozen_samples_ = 0;
  std::vector<double> last_read_, qd_at_change_, u_at_change_;
  std::vector<std::size_t> unchanged_, sat_run_, err_run_;
  std::size_t held_samples_ = 0;
  std::vector<double> held_q_, held_dq_;
  Eigen::VectorXd held_p_;
  std::vector<std::size_t> gap_, span_;  // missing readings in a row; samples the next jump spans
};

}  // namespace pamctl
