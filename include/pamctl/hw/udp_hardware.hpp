#pragma once
/// @file udp_hardware.hpp
/// The `udp` backend: the loop's side of the software-in-the-loop link to `pamctl plant-server`
/// (plant_server.hpp) over the wire format of protocol.hpp. It declares the interfaces of the
/// scenario's plant exactly as the `sim` backend does (positions, velocities, pressures when
/// sensors.pressure; valves or efforts), so the same scenario runs on either.
///
///   activate:  hello → welcome (the layouts must agree) → state 0          (2 s, else it fails)
///   read(t):   wall clock: every datagram waiting (never blocks); lockstep: waits for the
///              state of sample k = round(t / Ts), at most hardware.udp.lockstep_timeout.
///              The newest state not used before is the reading. None: the reading is missing
///              (NaN, the supervisor's missing reading); link_timeout missing readings in a
///              row: the link is lost (ReturnType::Error, last_error()). A state flagged with
///              the server's watchdog safe state is an Error too: the plant no longer follows.
///   write(t):  one command packet, seq k, ack = the state it was computed from.
///   deactivate / report_error: the base class sends the safe command, then bye.
///
/// Detected and counted (counters()): missing readings, stale readings (older than k),
/// duplicates, late or reordered packets (older than one used), corrupt datagrams, the
/// server's safe-state flag, and the round trip command → acknowledging state minus the
/// server's hold time (percentiles). read and write allocate nothing and throw nothing.

#include <cstdint>
#include <string>
#include <vector>

#include "pamctl/hw/hardware.hpp"
#include "pamctl/hw/hardware_config.hpp"
#include "pamctl/hw/protocol.hpp"
#include "pamctl/hw/udp_socket.hpp"
#include "pamctl/loop/loop_config.hpp"
#include "pamctl/model/plant.hpp"

namespace pamctl::hw {

/// The interfaces a simulated plant exports (SimHardware, UdpHardware and the plant server
/// share them): states, commands, safe command.
void declare_plant_interfaces(const Plant& plant, const LoopConfig& cfg, InterfaceSpec& spec);
/// How many ground-truth values a state packet of this plant carries: q, q̇, internals.
[[nodiscard]] std::size_t truth_values(const Plant& plant) noexcept;

struct UdpHardwareOptions {
  bool lockstep = false;
  std::size_t expected_cycles = 0;  ///< RTT samples to keep (the run's cycle count)
};

class UdpHardware : public HardwareInterface {
 public:
  /// `plant`, `cfg` must outlive the backend.
  UdpHardware(const Plant& plant, const LoopConfig& cfg, const UdpConfig& udp, UdpHardwareOptions opt = {});

  bool ground_truth(Measurement& truth, std::span<double> plant_internals) const noexcept override;
  [[nodiscard]] std::string_view last_error() const noexcept override { return error_; }
  [[nodiscard]] std::vector<Counter> counters() const override;
  /// Carried in every following command's flags (wire::safety_flag); the plant server applies it.
  bool set_safety(std::size_t j, SafeAction a) noexcept override;
  [[nodiscard]] bool has_safety(SafeAction a) const noexcept override { return plant_.has_safety(a); }

  struct Stats {
    std::size_t states = 0, missing = 0, stale = 0, duplicates = 0, late = 0, corrupt = 0, max_missing_run = 0;
    std::size_t commands = 0, send_failures = 0;
    std::array<std::size_t, 9> corrupt_by{};  ///< by wire::DecodeStatus; [8]: a state of another layout
    bool server_safe = false;
    double server_safe_time = 0.0;
  };
  [[nodiscard]] const Stats& stats() const noexcept { return st_; }
  /// Round trips measured so far [s] (command sent → its acknowledging state, minus hold).
  [[nodiscard]] std::vector<double> round_trips() const {
    return {rtt_.begin(), rtt_.begin() + static_cast<long>(n_rtt_)};
  }

 protected:
  CallbackReturn on_configure(InterfaceSpec& spec) override;
  CallbackReturn on_activate() override;
  CallbackReturn on_deactivate() override;
  CallbackReturn on_error() noexcept override;
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override;
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override;

 private:
  bool take(const wire::Packet& p, std::int64_t now) noexcept;  // a state datagram: true when it is a new reading
  long receive_one(long timeout_us) noexcept;                   // -1 none, else decoded into in_
  void send_bye() noexcept;

  const Plant& plant_;
  const LoopConfig& cfg_;
  UdpConfig udp_;
  UdpHardwareOptions opt_;
  std::size_t n_, n_states_, n_commands_, n_truth_;
  UdpSocket sock_;
  std::array<std::uint8_t, wire::kMaxPacketBytes> buf_{};
  wire::Packet in_, out_, reading_;
  bool have_reading_ = false, fresh_ = false;
  std::uint32_t used_seq_ = 0, last_sent_ = 0;
  std::uint32_t safety_flags_ = 0;  // the safety valves' bits of every command
  std::size_t missing_run_ = 0;
  std::int64_t arrival_ns_ = 0;  // the last datagram's kernel arrival time (CLOCK_REALTIME)
  std::vector<double> truth_;    // q, q̇, internals of the last reading
  std::vector<std::int64_t> sent_ns_;
  std::vector<double> rtt_;
  std::size_t n_rtt_ = 0;
  Stats st_;
  std::string error_;
};

}  // namespace pamctl::hw
