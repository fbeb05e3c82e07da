#include "pamctl/hw/plant_server.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "pamctl/error.hpp"
#include "pamctl/hw/clock.hpp"
#include "pamctl/hw/rt_settings.hpp"
#include "pamctl/hw/sim_hardware.hpp"
#include "pamctl/hw/udp_hardware.hpp"
#include "pamctl/hw/udp_socket.hpp"
#include "pamctl/interrupt.hpp"

namespace pamctl::hw {

struct PlantServer::Impl {
  SimulationConfig sim;  // the sim backend's settings (it keeps a reference)
  PlantServerOptions opt;
  UdpConfig udp;
  std::unique_ptr<Plant> plant;
  std::unique_ptr<SimHardware> hw;
  UdpSocket sock;
  std::size_t n_states = 0, n_commands = 0, n_truth = 0;
  std::array<std::uint8_t, wire::kMaxPacketBytes> buf{}, out_buf{};
  wire::Packet in, out;
  std::vector<double> cmd;        // the command the plant holds
  std::vector<double> incoming;   // the newest command received
  std::vector<double> internals;  // ground truth scratch
  Measurement truth;
  PlantServerReport rep;
  LinkFaults faults_in, faults_out;
  bool have_cmd = false, bye = false;
  std::uint32_t last_cmd = 0;
  std::int64_t last_cmd_ns = 0;                          // CLOCK_REALTIME, as the arrival stamps
  std::int64_t arrival_ns = 0;                           // the datagram being handled
  std::uint64_t run = 0;                                 // periods since the last new command
  std::array<SafeAction, wire::kSafetyJoints> safety{};  // the safety valves as the commands last set them
  std::size_t n_joints = 0;

  Impl(std::unique_ptr<Plant> p, const SimulationConfig& sc, const UdpConfig& u, PlantServerOptions o)
      : sim(sc),
        opt(std::move(o)),
        udp(u),
        plant(std::move(p)),
        truth(plant->dof()),
        faults_in(udp.faults, 0),
        faults_out(udp.faults, 1) {
    SimHardwareOptions so;
    so.lockstep = true;  // every read after the first advances exactly one period
    hw = std::make_unique<SimHardware>(*plant, sim, so);
    if (hw->configure() != CallbackReturn::Success) throw std::runtime_error("plant-server: configure failed");
    n_states = hw->state_interfaces().size();  // the layout the udp backend declares too
    n_commands = hw->command_interfaces().size();
    n_truth = truth_values(*plant);
    n_joints = plant->dof();
    if (n_states + n_truth > wire::kMaxValues)
      throw InputError("plant-server: the plant has more values than a packet carries");
    internals.assign(plant->internal_names().size(), 0.0);
    const int port = opt.port >= 0 ? opt.port : udp.port;
    sock = UdpSocket::bound(opt.bind, port, "plant-server --bind/--port");
  }

  bool stopping() const noexcept {
    return interrupt_requested() || (opt.stop && opt.stop->load(std::memory_order_relaxed));
  }

  void send_raw(const wire::Packet& p) noexcept {
    const std::size_t len = wire::encode(p, out_buf);
    (void)sock.send({out_buf.data(), len});
  }

  // The plant's sample m into a state packet, through the outgoing faults.
  void send_state(std::uint64_t m, bool faults) noexcept {
    const auto st = hw->states();
    out.type = wire::PacketType::State;
    out.seq = static_cast<std::uint32_t>(m);
    out.ack = have_cmd ? last_cmd : wire::kNoAck;
    out.flags = wire::kStateTruth | (rep.safe_state ? wire::kStateSafe : 0u);
    const std::int64_t hold = have_cmd ? (realtime_ns() - last_cmd_ns) / 1000 : 0;
    out.hold_us = static_cast<std::uint32_t>(std::clamp<std::int64_t>(hold, 0, 0xFFFFFFFF));
    out.t = static_cast<double>(m) * sim.period;
    out.count = static_cast<std::uint16_t>(n_states + n_truth);
    std::copy(st.begin(), st.end(), out.values.begin());
    (void)hw->ground_truth(truth, internals);
    const std::size_t n = plant->dof();
    for (std::size_t j = 0; j < n; ++j) {
      out.values[n_states + j] = truth.q[idx(j)];
      out.values[n_states + n + j] = truth.dq[idx(j)];
    }
    std::copy(internals.begin(), internals.end(), out.values.begin() + static_cast<long>(n_states + 2 * n));
    ++rep.states_sent;
    const std::size_t len = wire::encode(out, out_buf);
    if (!faults) {
      (void)sock.send({out_buf.data(), len});
      return;
    }
    faults_out.submit({out_buf.data(), len}, m, [&](std::span<const std::uint8_t> b) { (void)sock.send(b); });
  }

  // One received datagram (after the incoming faults). Returns the command seq when it is a
  // new command (its values are then in `incoming`), else -1.
  long handle(std::span<const std::uint8_t> bytes) noexcept {
    if (const wire::DecodeStatus st = wire::decode(bytes, in); st != wire::DecodeStatus::Ok) {
      ++rep.corrupt_packets;
      ++rep.corrupt_by[static_cast<std::size_t>(st)];
      return -1;
    }
    if (in.type == wire::PacketType::Bye) {
      bye = true;
      return -1;
    }
    if (in.type != wire::PacketType::Command) return -1;
    if (in.count != n_commands) {
      ++rep.corrupt_packets;
      ++rep.corrupt_by[PlantServerReport::kWrongCount];
      return -1;
    }
    if (have_cmd && in.seq == last_cmd) {
      ++rep.duplicate_commands;
      return -1;
    }
    if (have_cmd && in.seq < last_cmd) {
      ++rep.late_commands;
      return -1;
    }
    have_cmd = true;
    last_cmd = in.seq;
    last_cmd_ns = arrival_ns;  // the kernel's arrival time of the datagram being handled
    ++rep.commands;
    rep.last_command_safe = (in.flags & wire::kCommandSafe) != 0;
    // The loop's safety valves (protocol.hpp: 0 from a loop that predates them), from the next step on.
    for (std::size_t j = 0; j < n_joints && j < wire::kSafetyJoints; ++j)
      if (const SafeAction a = wire::safety_of(in.flags, j); a != safety[j]) {
        safety[j] = a;
        (void)hw->set_safety(j, a);
      }
    std::copy(in.values.begin(), in.values.begin() + static_cast<long>(n_commands), incoming.begin());
    return static_cast<long>(in.seq);
  }

  void enter_safe(std::uint64_t m) noexcept {
    if (rep.safe_state) return;
    rep.safe_state = true;
    rep.safe_state_time = static_cast<double>(m) * sim.period;
    const auto safe = hw->safe_command();
    std::copy(safe.begin(), safe.end(), cmd.begin());
  }

  // Advances the plant one period under `cmd`: sample m. False on numerical trouble.
  bool step(std::uint64_t m) noexcept {
    auto c = hw->commands();
    std::copy(cmd.begin(), cmd.end(), c.begin());
    if (hw->write(static_cast<double>(m - 1) * sim.period, sim.period) != ReturnType::Ok) return false;
    if (hw->read(static_cast<double>(m) * sim.period, sim.period) != ReturnType::Ok) return false;
    rep.steps = m;
    return true;
  }

  void missed(std::uint64_t m) noexcept {
    ++rep.missed_periods;
    rep.max_missed_run = std::max(rep.max_missed_run, ++run);
    if (run >= static_cast<std::uint64_t>(udp.missed_commands)) enter_safe(m);
  }

  // Waits for the hello; false when none came (stop / hello_timeout).
  bool handshake() {
    const std::int64_t give_up =
        opt.hello_timeout > 0 ? monotonic_ns() + static_cast<std::int64_t>(opt.hello_timeout * 1e9) : 0;
    while (!stopping() && (give_up == 0 || monotonic_ns() < give_up)) {
      const long r = sock.receive(buf, 100000);
      if (r <= 0 || static_cast<std::size_t>(r) > buf.size()) continue;
      if (wire::decode({buf.data(), static_cast<std::size_t>(r)}, in) != wire::DecodeStatus::Ok ||
          in.type != wire::PacketType::Hello || in.count < 5)
        continue;
      wire::Packet reply;
      reply.type = wire::PacketType::Refused;
      reply.count = 1;
      const bool lockstep = in.values[4] != 0.0;
      if (in.values[2] != static_cast<double>(n_states) || in.values[3] != static_cast<double>(n_commands) ||
          in.values[1] != static_cast<double>(plant->dof()))
        reply.values[0] = static_cast<double>(wire::RefuseReason::Layout);
      else if (in.values[0] != sim.period)
        reply.values[0] = static_cast<double>(wire::RefuseReason::Period);
      else if (lockstep != opt.lockstep)
        reply.values[0] = static_cast<double>(wire::RefuseReason::Mode);
      else
        reply.type = wire::PacketType::Welcome;
      (void)sock.connect_to_last_peer();  // this session's peer only from here on
      if (reply.type == wire::PacketType::Refused) {
        send_raw(reply);
        rep.detail = "refused a loop whose " + std::string(reply.values[0] == 1.0   ? "interfaces differ"
                                                           : reply.values[0] == 2.0 ? "control period differs"
                                                                                    : "lockstep mode differs");
        return false;
      }
      reply.count = 4;
      reply.values[0] = static_cast<double>(n_states);
      reply.values[1] = static_cast<double>(n_commands);
      reply.values[2] = static_cast<double>(n_truth);
      reply.values[3] = udp.missed_commands;
      send_raw(reply);
      return true;
    }
    return false;
  }

  // Wall clock: tick m at t_w + (m − lead)·Ts (see the file comment). True on numerical trouble.
  bool serve_wall_clock(double Ts, std::uint64_t idle_periods) {
    const std::int64_t tw = monotonic_ns(), period_ns = std::llround(Ts * 1e9);
    for (std::uint64_t m = 1; !bye && !stopping(); ++m) {
      const std::int64_t tick =
          tw + static_cast<std::int64_t>(m) * period_ns - std::llround(udp.lead * static_cast<double>(period_ns));
      bool fresh = false;
      const auto deliver = [&](std::span<const std::uint8_t> b) {
        if (handle(b) < 0) return;
        fresh = true;
        if (!rep.safe_state) cmd = incoming;
      };
      // Until the tick: every datagram as it arrives (so a command's arrival time is known).
      for (std::int64_t left; (left = tick - monotonic_ns()) > 0 && !stopping();) {
        const long r = sock.receive(buf, std::max<long>(1, static_cast<long>(left / 1000)), &arrival_ns);
        if (r >= 0 && static_cast<std::size_t>(r) <= buf.size())
          faults_in.submit({buf.data(), static_cast<std::size_t>(r)}, m, deliver);
      }
      sleep_until_ns(tick);
      for (long r; (r = sock.receive(buf, 0, &arrival_ns)) >= 0;)
        if (static_cast<std::size_t>(r) <= buf.size())
          faults_in.submit({buf.data(), static_cast<std::size_t>(r)}, m, deliver);
      faults_in.release(m, deliver);
      if (bye) break;
      if (fresh)
        run = 0;
      else
        missed(m);
      if (!step(m)) return true;
      send_state(m, true);
      faults_out.release(m, [&](std::span<const std::uint8_t> b) { (void)sock.send(b); });
      if (run >= idle_periods) {
        rep.end = "client lost";
        break;
      }
    }
    return false;
  }

  // Lockstep: command k advances the plant to t_k, then over [t_k, t_{k+1}]. True on numerical trouble.
  bool serve_lockstep() {
    bool trouble = false;
    std::uint64_t m = 0;  // the plant's sample
    std::int64_t last_heard = monotonic_ns();
    while (!bye && !stopping()) {
      const long r = sock.receive(buf, 100000, &arrival_ns);
      if (r < 0) {
        if (static_cast<double>(monotonic_ns() - last_heard) * 1e-9 >= opt.idle_timeout) {
          rep.end = "client lost";
          break;
        }
        continue;
      }
      last_heard = monotonic_ns();
      const auto deliver = [&](std::span<const std::uint8_t> b) {
        const long k = handle(b);
        if (k < 0 || trouble) return;
        // Commands for the samples m .. k−1 never came: the plant holds the last one over them.
        for (; m < static_cast<std::uint64_t>(k) && !trouble; ++m) {
          missed(m + 1);
          trouble = !step(m + 1);
        }
        if (trouble) return;
        run = 0;
        if (!rep.safe_state) cmd = incoming;
        trouble = !step(++m);
        if (!trouble) send_state(m, true);
      };
      if (static_cast<std::size_t>(r) <= buf.size())
        faults_in.submit({buf.data(), static_cast<std::size_t>(r)}, m, deliver);
      faults_in.release(m, deliver);
      faults_out.release(m, [&](std::span<const std::uint8_t> b) { (void)sock.send(b); });
      if (trouble) break;
    }
    return trouble;
  }

  PlantServerReport serve() {
    rep = PlantServerReport{};
    const auto wall0 = std::chrono::steady_clock::now();
    cmd.assign(hw->safe_command().begin(), hw->safe_command().end());
    incoming = cmd;
    if (!handshake()) {
      rep.end = stopping() ? "interrupted" : "no client";
      return rep;
    }
    RtOptions ro;  // the server's thread as the loop's: SCHED_FIFO, mlockall (warnings when refused)
    ro.priority = opt.lockstep ? 0 : opt.priority;
    ro.lock_memory = !opt.lockstep && opt.lock_memory;
    RtTiming granted;
    RtSettings rt(ro, granted);
    rep.warnings = granted.warnings;
    rep.sched_fifo = granted.fifo_granted;
    if (hw->activate() != CallbackReturn::Success) throw std::runtime_error("plant-server: activate failed");
    safety.fill(SafeAction::Hold);  // activate() closed the plant's safety valves (initial_state)
    if (hw->read(0.0, sim.period) != ReturnType::Ok) throw std::runtime_error("plant-server: first read failed");
    send_state(0, false);
    const double Ts = sim.period;
    const auto idle_periods = static_cast<std::uint64_t>(std::ceil(opt.idle_timeout / Ts));
    const bool trouble = opt.lockstep ? serve_lockstep() : serve_wall_clock(Ts, idle_periods);
    if (trouble) {
      rep.end = "plant error";
      rep.detail = std::string(hw->last_error());
    } else if (rep.end.empty()) {
      rep.end = bye ? "bye" : "interrupted";
    }
    (void)hw->deactivate();  // every end: the safe command is what the actuators hold
    rep.faults_in = faults_in.counts();
    rep.faults_out = faults_out.counts();
    rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return rep;
  }
};

PlantServer::PlantServer(std::unique_ptr<Plant> plant, const SimulationConfig& sim, const UdpConfig& udp,
                         PlantServerOptions opt)
    : impl_(std::make_unique<Impl>(std::move(plant), sim, udp, std::move(opt))) {}
PlantServer::~PlantServer() = default;
int PlantServer::port() const noexcept { return impl_->sock.port(); }
PlantServerReport PlantServer::serve() { return impl_->serve(); }

std::string plant_server_json(const PlantServerReport& r) {
  const auto faults = [](const LinkFaultCounts& c) {
    return nlohmann::ordered_json{{"packets", c.packets},       {"lost", c.lost},
                                  {"delayed", c.delayed},       {"reordered", c.reordered},
                                  {"duplicated", c.duplicated}, {"overflow", c.overflow}};
  };
  nlohmann::ordered_json j;
  j["end"] = r.end;
  if (!r.detail.empty()) j["detail"] = r.detail;
  j["steps"] = r.steps;
  j["states_sent"] = r.states_sent;
  j["commands"] = r.commands;
  j["duplicate_commands"] = r.duplicate_commands;
  j["late_commands"] = r.late_commands;
  j["corrupt_packets"] = r.corrupt_packets;
  nlohmann::ordered_json why = nlohmann::ordered_json::object();  // the fields that were wrong
  for (std::size_t i = 1; i < r.corrupt_by.size(); ++i)
    if (r.corrupt_by[i] > 0)
      why[i == PlantServerReport::kWrongCount ? "value count is not the plant's input count"
                                              : wire::to_string(static_cast<wire::DecodeStatus>(i))] = r.corrupt_by[i];
  j["corrupt_packets_by_reason"] = why;
  j["missed_periods"] = r.missed_periods;
  j["max_missed_run"] = r.max_missed_run;
  j["last_command_safe"] = r.last_command_safe;
  j["watchdog_safe_state"] = r.safe_state;
  if (r.safe_state) j["safe_state_time_s"] = r.safe_state_time;
  j["injected_faults"] = {{"commands", faults(r.faults_in)}, {"states", faults(r.faults_out)}};
  j["sched_fifo_granted"] = r.sched_fifo;
  j["warnings"] = r.warnings;
  j["wall_time_s"] = r.wall_time_s;
  return j.dump(2) + "\n";
}

}  // namespace pamctl::hw
