#pragma once
/// @file plant_server.hpp
/// The plant server: a plant (rigid arm or PAM rig, with its simulated sensors) as a separate
/// process behind the UDP wire format (protocol.hpp), for software-in-the-loop runs of
/// `pamctl rt SCENARIO --hardware udp`. `pamctl plant-server SCENARIO` builds it from a scenario
/// (rig/plant_server.hpp); this part takes the plant and its settings and reads no scenario.
/// It serves one session:
///
///   wait for a hello (layout, period and mode must match: else refused) → welcome, state 0
///   wall clock: tick m at t_w + (m − lead)·Ts (t_w: the welcome): the newest command not
///               applied before (seq > the last) drives the plant over [t_{m−1}, t_m] (zero-order
///               hold: a tick without one keeps the last), then state m goes out; the sample
///               leads the loop's deadline by lead·Ts so it is there when the loop wakes.
///   lockstep:   no clock: command k (k ≥ the plant's sample m) advances the plant to t_k
///               holding the last command, applies command k over [t_k, t_{k+1}], sends state k+1.
///   watchdog:   missed_commands periods without a new command: the server applies the safe
///               command (valves 5 V, torque 0) itself, flags every later state (kStateSafe)
///               and keeps it for the rest of the session.
///   end:        bye; idle_timeout without any command (the loop is gone); SIGINT / SIGTERM;
///               numerical trouble in the plant. The safe command is applied on every end.
///
/// hardware.udp.faults inject seeded loss, delay, reordering and duplication into both
/// directions (link_faults.hpp): the commands the server receives and the states it sends.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pamctl/hw/hardware_config.hpp"
#include "pamctl/hw/link_faults.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl::hw {

struct PlantServerOptions {
  std::string bind = "127.0.0.1";  ///< the address to listen on (loopback unless told otherwise)
  int port = -1;                   ///< -1: the UdpConfig's port (hardware.udp.port); 0: an ephemeral port (port())
  bool lockstep = false;
  double idle_timeout = 2.0;          ///< a session without any command this long ends ("client lost") [s]
  double hello_timeout = 0.0;         ///< waiting for the first hello at most this long (0: forever) [s]
  std::atomic<bool>* stop = nullptr;  ///< besides the interrupt flag
  int priority = 70;  ///< wall clock: SCHED_FIFO priority of the serving thread, below the loop's (0: normal scheduler)
  bool lock_memory = true;  ///< wall clock: mlockall
};

struct PlantServerReport {
  std::string end;  ///< "bye", "client lost", "interrupted", "no client", "plant error"
  std::string detail;
  std::uint64_t steps = 0;        ///< plant samples produced (state m)
  std::uint64_t states_sent = 0;  ///< state packets handed to the link (before its faults)
  std::uint64_t commands = 0;     ///< command packets accepted (new seq)
  std::uint64_t duplicate_commands = 0, late_commands = 0, corrupt_packets = 0;
  /// corrupt_packets by what was wrong: a wire::DecodeStatus (index), or kWrongCount (a
  /// command with another value count than the plant's inputs).
  std::array<std::uint64_t, 9> corrupt_by{};
  static constexpr std::size_t kWrongCount = 8;
  std::uint64_t missed_periods = 0;  ///< plant periods without a new command (held)
  std::uint64_t max_missed_run = 0;
  bool last_command_safe = false;  ///< the last command received was the loop's safe command
  bool safe_state = false;
  double safe_state_time = 0.0;  ///< plant time when the watchdog applied it [s]
  LinkFaultCounts faults_in, faults_out;
  double wall_time_s = 0.0;
  bool sched_fifo = false;            ///< SCHED_FIFO granted (wall clock)
  std::vector<std::string> warnings;  ///< real-time settings refused
};

class PlantServer {
 public:
  /// Serves `plant` (owned), advanced by the sim backend (sim_hardware.hpp) with the simulation's
  /// settings `sim` (period, integrator, sensors, faults; copied), on the link `udp` (port,
  /// lead, missed_commands, faults; copied); binds the socket (throws InputError naming the address).
  PlantServer(std::unique_ptr<Plant> plant, const SimulationConfig& sim, const UdpConfig& udp, PlantServerOptions opt);
  ~PlantServer();
  PlantServer(const PlantServer&) = delete;
  PlantServer& operator=(const PlantServer&) = delete;

  [[nodiscard]] int port() const noexcept;
  /// Serves one session and returns its account.
  PlantServerReport serve();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The report as JSON (the CLI's --summary file).
[[nodiscard]] std::string plant_server_json(const PlantServerReport& r);

}  // namespace pamctl::hw
