#include "pamctl/hw/udp_hardware.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pamctl/error.hpp"
#include "pamctl/hw/clock.hpp"
#include "pamctl/hw/rt_loop.hpp"

namespace pamctl::hw {

void declare_plant_interfaces(const Plant& plant, const LoopConfig& cfg, InterfaceSpec& spec) {
  const std::size_t n = plant.dof(), np = cfg.sensors.pressure ? plant.pressure_count() : 0;
  for (std::size_t j = 0; j < n; ++j) spec.states.push_back({joint_interface(j, "position"), "rad"});
  for (std::size_t j = 0; j < n; ++j) spec.states.push_back({joint_interface(j, "velocity"), "rad/s"});
  for (std::size_t i = 0; i < np; ++i)
    spec.states.push_back({joint_interface(i / 2, i % 2 == 0 ? "pressure_agonist" : "pressure_antagonist"), "Pa"});
  const bool valves = plant.input_name() == "u";
  for (std::size_t i = 0; i < plant.input_size(); ++i) {
    spec.commands.push_back({joint_interface(i, valves ? "valve" : "effort"), valves ? "V" : "N m"});
    spec.safe_command.push_back(plant.neutral_input(i));
  }
}

std::size_t truth_values(const Plant& plant) noexcept { return 2 * plant.dof() + plant.internal_names().size(); }

namespace {

constexpr std::size_t kSentRing = 4096;  // commands whose send time is kept for the RTT

}  // namespace

UdpHardware::UdpHardware(const Plant& plant, const LoopConfig& cfg, const UdpConfig& udp, UdpHardwareOptions opt)
    : plant_(plant),
      cfg_(cfg),
      udp_(udp),
      opt_(opt),
      n_(plant.dof()),
      n_states_(2 * n_ + (cfg.sensors.pressure ? plant.pressure_count() : 0)),
      n_commands_(plant.input_size()),
      n_truth_(truth_values(plant)),
      truth_(n_truth_, 0.0),
      sent_ns_(kSentRing, 0),
      rtt_(opt.expected_cycles + 16, 0.0) {
  if (n_states_ + n_truth_ > wire::kMaxValues || n_commands_ > wire::kMaxValues)
    throw InputError("hardware udp: the plant has more values than a packet carries (" +
                     std::to_string(wire::kMaxValues) + ")");
  error_.reserve(256);
}

CallbackReturn UdpHardware::on_configure(InterfaceSpec& spec) {
  declare_plant_interfaces(plant_, cfg_, spec);
  return CallbackReturn::Success;
}

long UdpHardware::receive_one(long timeout_us) noexcept {
  const long r = sock_.receive(buf_, timeout_us, &arrival_ns_);
  if (r < 0) return -1;
  const wire::DecodeStatus st = static_cast<std::size_t>(r) > buf_.size()
                                    ? wire::DecodeStatus::BadLength
                                    : wire::decode({buf_.data(), static_cast<std::size_t>(r)}, in_);
  if (st != wire::DecodeStatus::Ok) {
    ++st_.corrupt;
    ++st_.corrupt_by[static_cast<std::size_t>(st)];
    return 0;
  }
  return r;
}

CallbackReturn UdpHardware::on_activate() {
  const std::string where = udp_.host + ":" + std::to_string(udp_.port);
  sock_ = UdpSocket::connected(udp_.host, udp_.port, "hardware.udp");
  st_ = Stats{};
  n_rtt_ = 0;
  have_reading_ = fresh_ = false;
  missing_run_ = 0;
  safety_flags_ = 0;
  error_.clear();
  wire::Packet hello;
  hello.type = wire::PacketType::Hello;
  hello.count = 5;
  hello.values[0] = cfg_.period;
  hello.values[1] = static_cast<double>(n_);
  hello.values[2] = static_cast<double>(n_states_);
  hello.values[3] = static_cast<double>(n_commands_);
  hello.values[4] = opt_.lockstep ? 1.0 : 0.0;
  std::array<std::uint8_t, wire::kMaxPacketBytes> b{};
  const std::size_t len = wire::encode(hello, b);
  bool welcomed = false;
  const std::int64_t give_up = monotonic_ns() + 2000000000;
  std::int64_t next_hello = 0;
  while (monotonic_ns() < give_up) {
    if (!welcomed && monotonic_ns() >= next_hello) {
      (void)sock_.send({b.data(), len});
      next_hello = monotonic_ns() + 200000000;
    }
    if (receive_one(20000) <= 0) continue;
    if (in_.type == wire::PacketType::Refused) {
      const int why = in_.count > 0 ? static_cast<int>(in_.values[0]) : 0;
      throw InputError("hardware udp: the plant server at " + where + " refused the loop: " +
                       (why == static_cast<int>(wire::RefuseReason::Layout)
                            ? "its plant has other interfaces (not the same scenario?)"
                        : why == static_cast<int>(wire::RefuseReason::Period) ? "its control period differs"
                        : why == static_cast<int>(wire::RefuseReason::Mode)
                            ? "one side runs --lockstep, the other does not"
                            : "busy"));
    }
    if (in_.type == wire::PacketType::Welcome) {
      if (in_.count < 3 || in_.values[0] != static_cast<double>(n_states_) ||
          in_.values[1] != static_cast<double>(n_commands_) || in_.values[2] != static_cast<double>(n_truth_))
        throw InputError("hardware udp: the plant server at " + where + " exports another layout");
      welcomed = true;
    } else if (welcomed && in_.type == wire::PacketType::State && in_.seq == 0) {
      (void)take(in_, arrival_ns_);
      return CallbackReturn::Success;
    }
  }
  error_ = "no plant server answered at " + where + " within 2 s (start `pamctl plant-server SCENARIO --port " +
           std::to_string(udp_.port) + "` first)";
  throw InputError("hardware udp: " + error_);
}

bool UdpHardware::take(const wire::Packet& p, std::int64_t now) noexcept {
  if (p.type != wire::PacketType::State) return false;
  if (p.count != n_states_ + ((p.flags & wire::kStateTruth) ? n_truth_ : 0)) {
    ++st_.corrupt;
    ++st_.corrupt_by[8];
    return false;
  }
  if (p.flags & wire::kStateSafe && !st_.server_safe) {
    st_.server_safe = true;
    st_.server_safe_time = p.t;
  }
  if (p.ack != wire::kNoAck) {  // the round trip of the command it acknowledges (first acknowledgement only)
    std::int64_t& sent = sent_ns_[p.ack % kSentRing];
    if (sent > 0 && n_rtt_ < rtt_.size()) {
      rtt_[n_rtt_++] = static_cast<double>(now - sent) * 1e-9 - static_cast<double>(p.hold_us) * 1e-6;
      sent = 0;
    }
  }
  if (have_reading_ && p.seq == used_seq_) {
    ++st_.duplicates;
    return false;
  }
  if (have_reading_ && p.seq < used_seq_) {
    ++st_.late;
    return false;
  }
  reading_.seq = p.seq;
  reading_.t = p.t;
  reading_.flags = p.flags;
  reading_.count = p.count;
  std::copy(p.values.begin(), p.values.begin() + p.count, reading_.values.begin());
  if (p.flags & wire::kStateTruth)
    std::copy(p.values.begin() + static_cast<long>(n_states_), p.values.begin() + p.count, truth_.begin());
  used_seq_ = p.seq;
  have_reading_ = fresh_ = true;
  ++st_.states;
  return true;
}

ReturnType UdpHardware::on_read(double t, double /*period*/, std::span<double> states) noexcept {
  const auto k = static_cast<std::uint32_t>(std::llround(t / cfg_.period));
  if (opt_.lockstep) {  // wait for the state of sample k
    const std::int64_t give_up = monotonic_ns() + static_cast<std::int64_t>(udp_.lockstep_timeout * 1e9);
    while (!(fresh_ && used_seq_ >= k)) {
      const std::int64_t left = give_up - monotonic_ns();
      if (left <= 0) break;
      if (receive_one(std::max<long>(1, static_cast<long>(left / 1000))) > 0) (void)take(in_, arrival_ns_);
    }
  } else {
    for (long r; (r = receive_one(0)) >= 0;)
      if (r > 0) (void)take(in_, arrival_ns_);
  }
  if (!fresh_) {  // a missing reading
    ++st_.missing;
    st_.max_missing_run = std::max(st_.max_missing_run, ++missing_run_);
    std::fill(states.begin(), states.end(), std::numeric_limits<double>::quiet_NaN());
    if (missing_run_ >= static_cast<std::size_t>(udp_.link_timeout)) {
      error_.assign("link lost: no state packet for ");
      char num[32];
      const int len = std::snprintf(num, sizeof num, "%zu", missing_run_);
      error_.append(num, static_cast<std::size_t>(std::max(0, len)));
      error_.append(" periods (hardware.udp.link_timeout)");
      return ReturnType::Error;
    }
    return ReturnType::Ok;
  }
  if (reading_.seq < k) ++st_.stale;
  fresh_ = false;
  if (reading_.flags & wire::kStateSafe) {  // the plant no longer follows the commands: stop the loop
    std::copy(reading_.values.begin(), reading_.values.begin() + static_cast<long>(n_states_), states.begin());
    error_.assign(
        "the plant server applied its watchdog safe state (no command for hardware.udp.missed_commands periods)");
    return ReturnType::Error;
  }
  missing_run_ = 0;
  std::copy(reading_.values.begin(), reading_.values.begin() + static_cast<long>(n_states_), states.begin());
  return ReturnType::Ok;
}

ReturnType UdpHardware::on_write(double t, double /*period*/, std::span<const double> commands) noexcept {
  out_.type = wire::PacketType::Command;
  out_.seq = static_cast<std::uint32_t>(std::llround(t / cfg_.period));
  // A second command for a sample already sent (the safe command at the end) takes the next
  // seq, so the server applies it instead of discarding it as a duplicate.
  if (st_.commands > 0 && out_.seq <= last_sent_) out_.seq = last_sent_ + 1;
  last_sent_ = out_.seq;
  out_.ack = have_reading_ ? used_seq_ : wire::kNoAck;
  out_.t = t;
  out_.count = static_cast<std::uint16_t>(commands.size());
  const auto safe = safe_command();
  out_.flags = std::equal(commands.begin(), commands.end(), safe.begin(), safe.end()) ? wire::kCommandSafe : 0;
  out_.flags |= safety_flags_;
  std::copy(commands.begin(), commands.end(), out_.values.begin());
  const std::size_t len = wire::encode(out_, buf_);
  sent_ns_[out_.seq % kSentRing] = realtime_ns();  // the clock of the arrival stamps
  ++st_.commands;
  if (!sock_.send({buf_.data(), len})) ++st_.send_failures;  // UDP: a refused send is a lost packet
  return ReturnType::Ok;
}

bool UdpHardware::set_safety(std::size_t j, SafeAction a) noexcept {
  if (j >= wire::kSafetyJoints || j >= n_ || !plant_.has_safety(a)) return a == SafeAction::Hold;
  safety_flags_ = (safety_flags_ & ~wire::safety_flag(j, static_cast<SafeAction>(3))) | wire::safety_flag(j, a);
  return true;
}

void UdpHardware::send_bye() noexcept {
  wire::Packet bye;
  bye.type = wire::PacketType::Bye;
  bye.seq = used_seq_;
  const std::size_t len = wire::encode(bye, buf_);
  for (int i = 0; i < 3; ++i) (void)sock_.send({buf_.data(), len});
}

CallbackReturn UdpHardware::on_deactivate() {
  send_bye();
  return CallbackReturn::Success;
}

CallbackReturn UdpHardware::on_error() noexcept {
  send_bye();
  return CallbackReturn::Success;
}

bool UdpHardware::ground_truth(Measurement& truth, std::span<double> plant_internals) const noexcept {
  if (!have_reading_ || !(reading_.flags & wire::kStateTruth)) return false;
  for (std::size_t j = 0; j < n_; ++j) {
    truth.q[idx(j)] = truth_[j];
    truth.dq[idx(j)] = truth_[n_ + j];
  }
  for (std::size_t i = 0; i < plant_internals.size() && 2 * n_ + i < truth_.size(); ++i)
    plant_internals[i] = truth_[2 * n_ + i];
  return true;
}

std::vector<Counter> UdpHardware::counters() const {
  const Percentiles p = percentiles(round_trips());  // nearest rank, as the loop's timing
  std::vector<Counter> c{{"state_packets", static_cast<double>(st_.states)},
                         {"missing_readings", static_cast<double>(st_.missing)},
                         {"max_missing_run", static_cast<double>(st_.max_missing_run)},
                         {"stale_readings", static_cast<double>(st_.stale)},
                         {"duplicate_packets", static_cast<double>(st_.duplicates)},
                         {"late_packets", static_cast<double>(st_.late)},
                         {"corrupt_packets", static_cast<double>(st_.corrupt)},
                         {"command_packets", static_cast<double>(st_.commands)},
                         {"send_failures", static_cast<double>(st_.send_failures)},
                         {"server_safe_state", st_.server_safe ? 1.0 : 0.0},
                         {"round_trips", static_cast<double>(n_rtt_)},
                         {"rtt_p50_us", p.p50 * 1e6},
                         {"rtt_p99_us", p.p99 * 1e6},
                         {"rtt_p99_9_us", p.p999 * 1e6},
                         {"rtt_max_us", p.max * 1e6}};
  for (std::size_t i = 1; i < st_.corrupt_by.size(); ++i)  // what was wrong with the corrupt ones
    if (st_.corrupt_by[i] > 0)
      c.push_back({std::string("corrupt: ") + (i == 8 ? "value count is not this plant's layout"
                                                      : wire::to_string(static_cast<wire::DecodeStatus>(i))),
                   static_cast<double>(st_.corrupt_by[i])});
  return c;
}

}  // namespace pamctl::hw
