#pragma once
/// @file hardware.hpp
/// @system The hardware interface: what the real-time loop (rt_loop.hpp) talks to, whether the
/// arm is simulated in-process (sim_hardware.hpp), a plant server on loopback or a D/A card.
/// Modelled on ros2_control's SystemInterface (its lifecycle and its read/write of named
/// interfaces), standalone: an adapter to ros2_control stays a thin wrapper.
///
///   Unconfigured --configure()--> Inactive --activate()--> Active --deactivate()--> Inactive
///                                                     \--report_error()--> Error
///   Active: (read(t, period), write(t, period))* once per control period
///
/// State interfaces (filled by read into a buffer allocated at configure):
///   "jointN/position" [rad]                           required, one per joint
///   "jointN/velocity" [rad/s]                          when the hardware measures it
///   "jointN/pressure_agonist", "jointN/pressure_antagonist" [Pa, absolute]  PAM rig sensors
/// Command interfaces (sent by write): "jointN/valve" [V] (PAM rig, 0–10 V) or
///   "jointN/effort" [N m] (torque-driven arm), one per actuator, in the plant's input order.
///
/// The safe command (valves centred at 5 V, torque 0) is written by deactivate() and
/// report_error() before they return, and by the loop on every stop path. read() and write()
/// are refused (ReturnType::Error) unless Active. read/write and the on_read/on_write hooks
/// allocate nothing, lock nothing, throw nothing.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pamctl/types.hpp"

namespace pamctl::hw {

/// Result of a lifecycle transition (ros2_control's CallbackReturn).
enum class CallbackReturn { Success, Failure, Error };
/// Result of read / write (ros2_control's return_type).
enum class ReturnType { Ok, Error };
enum class Lifecycle { Unconfigured, Inactive, Active, Error };
[[nodiscard]] const char* to_string(Lifecycle s) noexcept;

/// One named interface and its unit.
struct InterfaceInfo {
  std::string name;  ///< "joint1/position"
  std::string unit;  ///< "rad"
};

/// A backend's count or figure for the run's report (timing.json "hardware"), e.g. "missing_readings".
struct Counter {
  std::string name;
  double value = 0.0;
};

/// What a backend declares in on_configure.
struct InterfaceSpec {
  std::vector<InterfaceInfo> states;
  std::vector<InterfaceInfo> commands;
  std::vector<double> safe_command;  ///< one per command interface: 5 V per valve, 0 N m per joint
};

class HardwareInterface {
 public:
  virtual ~HardwareInterface() = default;

  /// Unconfigured → Inactive: the backend declares its interfaces; the buffers are allocated.
  CallbackReturn configure();
  /// Inactive → Active.
  CallbackReturn activate();
  /// Active → Inactive: writes the safe command, then on_deactivate().
  CallbackReturn deactivate();
  /// Any state → Error: writes the safe command (when configured), then on_error(). noexcept.
  CallbackReturn report_error() noexcept;

  /// Fills states() with the readings of sample time t [s]; period: time since the last read.
  ReturnType read(double t, double period) noexcept;
  /// Sends commands(). Refused unless Active.
  ReturnType write(double t, double period) noexcept;
  /// Puts the safe command into commands() and writes it (when configured; Active or not).
  ReturnType write_safe_command(double t) noexcept;

  [[nodiscard]] Lifecycle lifecycle() const noexcept { return state_; }
  [[nodiscard]] const std::vector<InterfaceInfo>& state_interfaces() const noexcept { return spec_.states; }
  [[nodiscard]] const std::vector<InterfaceInfo>& command_interfaces() const noexcept { return spec_.commands; }
  [[nodiscard]] std::span<const double> states() const noexcept { return states_; }
  [[nodiscard]] std::span<double> commands() noexcept { return commands_; }
  [[nodiscard]] std::span<const double> safe_command() const noexcept { return spec_.safe_command; }
  /// Index of a state / command interface by name; npos when absent (not in the cycle: it compares strings).
  [[nodiscard]] std::size_t state_index(std::string_view name) const noexcept;
  [[nodiscard]] std::size_t command_index(std::string_view name) const noexcept;
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);

  /// The safe actions' side channel (types.hpp SafeAction; loop/safe_action.hpp): switches
  /// joint j's safety valve (a digital output, a flag in the command packet, the simulated
  /// plant's Plant::set_safety), effective with the next write. Returns false when the backend
  /// cannot do `a` (it holds: the valves at their neutral input). No allocation.
  virtual bool set_safety(std::size_t /*j*/, SafeAction a) noexcept { return a == SafeAction::Hold; }
  /// Whether the backend can do `a` at all (asked before the loop, for the warning).
  [[nodiscard]] virtual bool has_safety(SafeAction a) const noexcept { return a == SafeAction::Hold; }

  /// Simulated hardware only: the plant's true joint state and plant internals at the last read
  /// (like a simulator's ground truth), for the log's standard columns. Real hardware: false.
  virtual bool ground_truth(Measurement& /*truth*/, std::span<double> /*plant_internals*/) const noexcept {
    return false;
  }
  /// What went wrong in the last failed read or write, in words ("" when nothing did).
  [[nodiscard]] virtual std::string_view last_error() const noexcept { return {}; }
  /// The backend's counts for the report (called after the loop: may allocate).
  [[nodiscard]] virtual std::vector<Counter> counters() const { return {}; }

 protected:
  virtual CallbackReturn on_configure(InterfaceSpec& spec) = 0;
  virtual CallbackReturn on_activate() { return CallbackReturn::Success; }
  virtual CallbackReturn on_deactivate() { return CallbackReturn::Success; }
  virtual CallbackReturn on_error() noexcept { return CallbackReturn::Success; }
  virtual ReturnType on_read(double t, double period, std::span<double> states) noexcept = 0;
  virtual ReturnType on_write(double t, double period, std::span<const double> commands) noexcept = 0;

 private:
  Lifecycle state_ = Lifecycle::Unconfigured;
  InterfaceSpec spec_;
  std::vector<double> states_, commands_;
  double last_t_ = 0.0;
};

/// The interface names of joint j (0-based) for quantity q: "joint<j+1>/<q>".
[[nodiscard]] std::string joint_interface(std::size_t j, std::string_view q);

}  // namespace pamctl::hw
