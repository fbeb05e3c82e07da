// Software in the loop: the wire format (hw/protocol.hpp), the seeded link faults
// (hw/link_faults.hpp), the plant server (hw/plant_server.hpp) and the udp backend
// (hw/udp_hardware.hpp) in the real-time loop. The server runs on a thread of this process on
// an ephemeral loopback port, or as `pamctl plant-server` for the kill and SIGINT tests. No
// timing number is asserted: counts, flags and values only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "alloc_counter.hpp"
#include "pamctl/analysis/metrics.hpp"
#include "pamctl/error.hpp"
#include "pamctl/hw/link_faults.hpp"
#include "pamctl/hw/protocol.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/hw/udp_hardware.hpp"
#include "pamctl/hw/udp_socket.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/rig/plant_server.hpp"
#include "pamctl/sim/simulator.hpp"
#include "support/log_checks.hpp"
#include "support/process.hpp"
#include "support/rt_options.hpp"

using namespace pamctl;
using namespace pamctl::hw;

namespace {

Scenario scenario(const std::string& file_or_builtin, double duration,
                  std::vector<std::pair<std::string, std::string>> extra = {}) {
  Scenario s = file_or_builtin.find('/') == std::string::npos
                   ? builtin_scenario(file_or_builtin)
                   : load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/" + file_or_builtin);
  const std::string d = std::to_string(duration);
  extra.insert(extra.begin(), {{"simulation.duration", d}, {"metrics.from", "0"}, {"metrics.to", d}});
  return with_settings(s, extra, "test");
}

using pamctl::test::free_running;

// A plant server on a thread, on an ephemeral loopback port.
struct ServerThread {
  rig::PlantServer server;
  std::atomic<bool> stop{false};
  PlantServerReport report;
  std::thread thread;
  ServerThread(const Scenario& s, bool lockstep, double idle_timeout = 2.0)
      : server(s, [&] {
          PlantServerOptions o;
          o.port = 0;
          o.lockstep = lockstep;
          o.idle_timeout = idle_timeout;
          o.hello_timeout = 10.0;
          o.priority = 0;  // a test thread: no real-time privileges asked for
          o.lock_memory = false;
          o.stop = &stop;
          return o;
        }()) {
    thread = std::thread([this] { report = server.serve(); });
  }
  ~ServerThread() { join(); }
  void join() {
    if (thread.joinable()) thread.join();
  }
  int port() const { return server.port(); }
};

struct SilRun {
  RtResult rt;
  PlantServerReport server;
  UdpHardware::Stats link;
};

// `server_side`: the plant server's scenario when it differs from the loop's (faults injected on
// the server's side only); null: the loop's.
SilRun run_sil(const Scenario& s, bool lockstep, const Scenario* server_side = nullptr) {
  ServerThread srv(server_side ? *server_side : s, lockstep);
  UdpConfig u = s.hardware.udp;
  u.port = srv.port();
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  UdpHardware hw(*plant, s.simulation, u, {lockstep, 100000});
  SilRun r;
  r.rt = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, free_running());
  r.link = hw.stats();
  srv.join();
  r.server = srv.report;
  return r;
}

}  // namespace

// ---- the wire format ------------------------------------------------------------------------

TEST(SilProtocol, Crc32IsTheIsoHdlcCheckValue) {
  const std::string check = "123456789";  // the catalogue's check input
  EXPECT_EQ(wire::crc32({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0xCBF43926u);
}

TEST(SilProtocol, EncodeDecodeRoundTripsEveryFieldBitwise) {
  wire::Packet p;
  p.type = wire::PacketType::State;
  p.seq = 123456789;
  p.ack = 42;
  p.flags = wire::kStateSafe | wire::kStateTruth;
  p.hold_us = 777;
  p.t = 1.0 / 3.0;
  p.count = 5;
  const double v[5] = {-0.0, 1e-310, -2.5, 6.02214076e23, std::nan("")};
  std::copy(v, v + 5, p.values.begin());
  std::array<std::uint8_t, wire::kMaxPacketBytes> b{};
  const std::size_t n = wire::encode(p, b);
  ASSERT_EQ(n, wire::packet_bytes(5));
  EXPECT_EQ(n, 32u + 40u + 4u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "PMCL");
  EXPECT_EQ(b[4], 1);                 // version
  EXPECT_EQ(b[5], 4);                 // state
  EXPECT_EQ(b[8], 123456789 & 0xFF);  // little-endian seq
  wire::Packet q;
  ASSERT_EQ(wire::decode({b.data(), n}, q), wire::DecodeStatus::Ok);
  EXPECT_EQ(q.type, p.type);
  EXPECT_EQ(q.seq, p.seq);
  EXPECT_EQ(q.ack, p.ack);
  EXPECT_EQ(q.flags, p.flags);
  EXPECT_EQ(q.hold_us, p.hold_us);
  EXPECT_EQ(q.t, p.t);
  ASSERT_EQ(q.count, 5);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(q.values[static_cast<std::size_t>(i)]), std::bit_cast<std::uint64_t>(v[i]));
}

TEST(SilProtocol, DecodeNamesEveryKindOfBadDatagram) {
  wire::Packet p;
  p.type = wire::PacketType::Command;
  p.count = 2;
  std::array<std::uint8_t, wire::kMaxPacketBytes> good{};
  const std::size_t n = wire::encode(p, good);
  wire::Packet q;
  const auto status = [&](std::vector<std::uint8_t> bytes) { return wire::decode(bytes, q); };
  std::vector<std::uint8_t> g(good.begin(), good.begin() + static_cast<long>(n));
  EXPECT_EQ(status(g), wire::DecodeStatus::Ok);
  EXPECT_EQ(status({g.begin(), g.begin() + 20}), wire::DecodeStatus::TooShort);
  auto bad = g;
  bad[0] = 'X';
  EXPECT_EQ(status(bad), wire::DecodeStatus::BadMagic);
  bad = g;
  bad[4] = 2;
  EXPECT_EQ(status(bad), wire::DecodeStatus::BadVersion);
  bad = g;
  bad[5] = 9;
  EXPECT_EQ(status(bad), wire::DecodeStatus::BadType);
  bad = g;
  bad[6] = 0xFF;
  bad[7] = 0xFF;
  EXPECT_EQ(status(bad), wire::DecodeStatus::BadCount);
  bad = g;
  bad.push_back(0);
  EXPECT_EQ(status(bad), wire::DecodeStatus::BadLength);
  for (std::size_t i = 8; i < g.size(); ++i) {  // every single bit flip past the checked header bytes
    bad = g;
    bad[i] ^= 0x10;
    EXPECT_EQ(status(bad), wire::DecodeStatus::BadChecksum) << "byte " << i;
  }
  p.count = wire::kMaxValues + 1;
  EXPECT_EQ(wire::encode(p, good), 0u);
}

// ---- seeded link faults -----------------------------------------------------------------------

TEST(SilLinkFaults, LossRateAndSeedAreReproducible) {
  LinkFaultConfig c;
  c.loss = 0.1;
  c.seed = 7;
  const auto delivered = [&](std::uint64_t direction) {
    LinkFaults f(c, direction);
    std::vector<int> got;
    std::array<std::uint8_t, 1> b{};
    for (int i = 0; i < 20000; ++i) {
      b[0] = static_cast<std::uint8_t>(i);
      f.submit(b, static_cast<std::uint64_t>(i), [&](std::span<const std::uint8_t>) { got.push_back(i); });
    }
    EXPECT_EQ(f.counts().lost + got.size(), 20000u);
    return got;
  };
  const auto a = delivered(0), b = delivered(0), other = delivered(1);
  EXPECT_EQ(a, b);      // the same seed: the same packets lost
  EXPECT_NE(a, other);  // the other direction: its own stream
  EXPECT_NEAR(1.0 - static_cast<double>(a.size()) / 20000.0, 0.1, 0.01);
}

TEST(SilLinkFaults, DuplicateReorderAndDelayDeliverAsDescribed) {
  std::array<std::uint8_t, 1> b{};
  std::vector<int> got;
  const auto rec = [&](std::span<const std::uint8_t> x) { got.push_back(x[0]); };
  LinkFaultConfig dup;
  dup.duplicate = 1.0;
  LinkFaults d(dup, 0);
  b[0] = 1;
  d.submit(b, 0, rec);
  EXPECT_EQ(got, (std::vector<int>{1, 1}));
  EXPECT_EQ(d.counts().duplicated, 1u);

  got.clear();
  LinkFaultConfig re;
  re.reorder = 1.0;  // every packet that can be held is held: 1 held, 2 goes first, then 1; 3 held ...
  LinkFaults r(re, 0);
  for (int i = 1; i <= 4; ++i) {
    b[0] = static_cast<std::uint8_t>(i);
    r.submit(b, static_cast<std::uint64_t>(i), rec);
  }
  EXPECT_EQ(got, (std::vector<int>{2, 1, 4, 3}));
  EXPECT_EQ(r.counts().reordered, 2u);

  got.clear();
  LinkFaultConfig de;
  de.delay = 1.0;
  de.delay_periods = 3;
  LinkFaults l(de, 0);
  b[0] = 9;
  l.submit(b, 10, rec);
  for (std::uint64_t t = 10; t < 13; ++t) l.release(t, rec);
  EXPECT_TRUE(got.empty());
  l.release(13, rec);
  EXPECT_EQ(got, (std::vector<int>{9}));
}

// ---- the plant server and the udp backend ------------------------------------------------------

// Lockstep software in the loop is the offline simulation: every logged value of every sample
// is bitwise equal (the Done-when asks for 1e-12).
void expect_sil_equals_simulate(const std::string& name, double duration) {
  SCOPED_TRACE(name);
  const Scenario s = scenario(name, duration);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *ctrl, s.simulation);
  ASSERT_FALSE(sim.aborted) << sim.abort_reason;
  const SilRun sil = run_sil(s, true);
  ASSERT_EQ(sil.rt.stop, RtStop::Completed) << sil.rt.stop_reason;
  ASSERT_TRUE(pamctl::testing::log_starts_with(sil.rt.log, sim.log, /*nan_equal=*/true));
  EXPECT_EQ(sil.link.missing, 0u);
  EXPECT_EQ(sil.link.corrupt, 0u);
  EXPECT_EQ(sil.server.end, "bye");
  EXPECT_FALSE(sil.server.safe_state);
  EXPECT_TRUE(sil.server.last_command_safe);  // the loop's stop: the safe command went out last
  EXPECT_EQ(sil.server.missed_periods, 0u);
  EXPECT_EQ(sil.rt.safe_state, sim.safe_state);
}

TEST(Sil, LockstepReproducesSimulatePamRig) { expect_sil_equals_simulate("scenarios/robustness/nominal.yaml", 2.0); }
TEST(Sil, LockstepReproducesSimulateTwoLinkArm) { expect_sil_equals_simulate("paper-steps", 2.0); }
TEST(Sil, LockstepReproducesSimulateWithAnEncoderDropout) {
  expect_sil_equals_simulate("scenarios/faults/encoder-dropout.yaml", 4.0);
}

// A safe action over udp: the command packets carry the safety valves (protocol.hpp), the plant
// server switches its plant's, and lockstep stays bitwise the simulation through the vent.
TEST(Sil, LockstepReproducesSimulateThroughAVentingSafeAction) {
  Scenario s = scenario("scenarios/faults/muscle-burst.yaml", 6.5);
  s.simulation.safe_action.muscle = SafeAction::Vent;
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *ctrl, s.simulation);
  ASSERT_TRUE(sim.safe_state) << sim.abort_reason;
  ASSERT_NE(sim.fault_reason.find("; safe action: vent on joint 1"), std::string::npos) << sim.fault_reason;
  const SilRun sil = run_sil(s, true);
  ASSERT_EQ(sil.rt.stop, RtStop::Completed) << sil.rt.stop_reason;
  EXPECT_EQ(sil.rt.fault_reason, sim.fault_reason);
  ASSERT_TRUE(pamctl::testing::log_starts_with(sil.rt.log, sim.log, /*nan_equal=*/true));
}

// 10 % seeded loss each way: the loop survives; missing readings are counted and the supervisor
// reacts as configured: hold_missing 10 rides through them (in lockstep a lost command costs the
// loop its next reading too: ≈ 19 % of the readings are missing, runs of 4 and more occur), the
// default (0) enters the safe state at the first.
TEST(Sil, TenPercentPacketLossIsSurvivedAndCounted) {
  const std::vector<std::pair<std::string, std::string>> loss{{"hardware.udp.faults.loss", "0.1"},
                                                              {"hardware.udp.faults.seed", "11"},
                                                              {"hardware.udp.lockstep_timeout", "0.005"}};
  auto held = loss;
  held.push_back({"supervisor.hold_missing", "10"});
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 1.5, held);
  const SilRun r = run_sil(s, true);
  ASSERT_EQ(r.rt.stop, RtStop::Completed) << r.rt.stop_reason;
  EXPECT_FALSE(r.rt.safe_state) << r.rt.fault_reason;
  // In lockstep a lost command means no state for that sample either.
  EXPECT_GE(r.link.missing, r.server.faults_out.lost);
  EXPECT_GT(r.server.faults_out.lost, 60u);  // ≈ 150 of 1500
  EXPECT_GT(r.server.faults_in.lost, 60u);
  EXPECT_GT(r.rt.held_samples, 0u);
  EXPECT_LE(r.link.max_missing_run, 10u);  // the supervisor would have tripped otherwise
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const SimulationResult lossless = simulate(*plant, *ref, *ctrl, s.simulation);
  const Metrics m = compute_metrics(r.rt.log, s.metrics, "u");
  const Metrics m0 = compute_metrics(lossless.log, s.metrics, "u");
  for (std::size_t j = 0; j < m.joints.size(); ++j) EXPECT_LT(m.joints[j].rmse, 1.5 * m0.joints[j].rmse) << j;

  const Scenario strict = scenario("scenarios/robustness/nominal.yaml", 1.5, loss);
  const SilRun z = run_sil(strict, true);
  ASSERT_EQ(z.rt.stop, RtStop::Completed) << z.rt.stop_reason;
  EXPECT_TRUE(z.rt.safe_state);
  EXPECT_NE(z.rt.fault_reason.find("not finite"), std::string::npos) << z.rt.fault_reason;
}

TEST(Sil, DuplicatesReorderingAndDelaysAreDetectedAndCounted) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 1.0,
                              {{"hardware.udp.faults.duplicate", "0.05"},
                               {"hardware.udp.faults.reorder", "0.05"},
                               {"hardware.udp.faults.delay", "0.02"},
                               {"hardware.udp.faults.seed", "3"},
                               {"hardware.udp.lockstep_timeout", "0.005"},
                               {"supervisor.hold_missing", "5"}});
  const SilRun r = run_sil(s, true);
  ASSERT_EQ(r.rt.stop, RtStop::Completed) << r.rt.stop_reason;
  EXPECT_GT(r.server.faults_out.duplicated, 0u);
  EXPECT_GT(r.server.faults_out.reordered, 0u);
  EXPECT_GT(r.server.faults_out.delayed, 0u);
  EXPECT_GT(r.link.duplicates + r.link.late, 0u);  // the loop saw them
  EXPECT_GT(r.server.duplicate_commands, 0u);      // and the server saw the commands'
  EXPECT_GT(r.server.late_commands, 0u);
  EXPECT_EQ(r.link.corrupt, 0u);
}

// The server's watchdog: commands stop (lockstep: a gap of 30 samples), the server applies the
// safe command after missed_commands periods and flags every later state; the loop sees the flag.
TEST(Sil, ServerWatchdogAppliesTheSafeStateAfterMissedCommands) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 1.0, {{"hardware.udp.missed_commands", "10"}});
  ServerThread srv(s, true, 0.3);
  UdpSocket c = UdpSocket::connected("127.0.0.1", srv.port(), "test");
  std::array<std::uint8_t, wire::kMaxPacketBytes> b{};
  wire::Packet p;
  p.type = wire::PacketType::Hello;
  p.count = 5;
  p.values[0] = s.simulation.period;
  p.values[1] = 2;
  p.values[2] = 8;  // q, q̇, 4 pressures
  p.values[3] = 2;
  p.values[4] = 1;
  ASSERT_TRUE(c.send({b.data(), wire::encode(p, b)}));
  const auto next_state = [&](wire::Packet& st) {
    for (int i = 0; i < 100; ++i) {
      const long r = c.receive(b, 100000);
      if (r > 0 && wire::decode({b.data(), static_cast<std::size_t>(r)}, st) == wire::DecodeStatus::Ok &&
          st.type == wire::PacketType::State)
        return true;
    }
    return false;
  };
  wire::Packet st;
  ASSERT_TRUE(next_state(st));
  EXPECT_EQ(st.seq, 0u);
  wire::Packet cmd;
  cmd.type = wire::PacketType::Command;
  cmd.count = 2;
  cmd.values[0] = 6.0;
  cmd.values[1] = 4.0;
  for (std::uint32_t k = 0; k < 50; ++k) {
    cmd.seq = k;
    ASSERT_TRUE(c.send({b.data(), wire::encode(cmd, b)}));
    ASSERT_TRUE(next_state(st));
    EXPECT_EQ(st.seq, k + 1);
    EXPECT_EQ(st.flags & wire::kStateSafe, 0u);
  }
  {  // bad datagrams are counted by what was wrong with them, and change nothing
    std::size_t len = wire::encode(cmd, b);
    b[len - 1] ^= 0xFF;
    ASSERT_TRUE(c.send({b.data(), len}));
    wire::Packet three = cmd;
    three.count = 3;
    len = wire::encode(three, b);
    ASSERT_TRUE(c.send({b.data(), len}));
  }
  cmd.seq = 80;  // samples 50 .. 79 get no command
  ASSERT_TRUE(c.send({b.data(), wire::encode(cmd, b)}));
  ASSERT_TRUE(next_state(st));
  EXPECT_EQ(st.seq, 81u);
  EXPECT_NE(st.flags & wire::kStateSafe, 0u);
  srv.join();  // no more commands: "client lost" after the idle timeout
  EXPECT_EQ(srv.report.end, "client lost");
  EXPECT_TRUE(srv.report.safe_state);
  EXPECT_NEAR(srv.report.safe_state_time, 0.060, 1e-12);  // sample 50 + 10 missed periods
  EXPECT_EQ(srv.report.missed_periods, 30u);
  EXPECT_EQ(srv.report.corrupt_packets, 2u);
  EXPECT_EQ(srv.report.corrupt_by[static_cast<std::size_t>(wire::DecodeStatus::BadChecksum)], 1u);
  EXPECT_EQ(srv.report.corrupt_by[PlantServerReport::kWrongCount], 1u);
  const std::string json = plant_server_json(srv.report);
  EXPECT_NE(json.find("\"checksum mismatch\": 1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"value count is not the plant's input count\": 1"), std::string::npos) << json;
}

TEST(Sil, AServerOfAnotherScenarioRefusesTheLoop) {
  const Scenario rig = scenario("scenarios/robustness/nominal.yaml", 1.0);
  const Scenario arm = scenario("paper-steps", 1.0);
  ServerThread srv(arm, true);
  UdpConfig u;
  u.port = srv.port();
  auto plant = make_plant(rig);
  UdpHardware hw(*plant, rig.simulation, u, {true, 10});
  ASSERT_EQ(hw.configure(), CallbackReturn::Success);
  try {
    (void)hw.activate();
    ADD_FAILURE() << "activate should have thrown";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("refused"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("other interfaces"), std::string::npos) << e.what();
  }
  srv.join();
  EXPECT_EQ(srv.report.end, "no client");
}

// No allocation in the loop's cycle over the udp backend either: 10 000 lockstep cycles of the
// rig with EAFSMC, counted on the loop's thread from its 100th read to its safe command (the
// server's thread is not the loop's and is not counted).
namespace {
class CountingUdpHardware : public UdpHardware {
 public:
  using UdpHardware::UdpHardware;
  std::size_t allocations = 0, reads = 0;
  bool counted = false;

 protected:
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override {
    if (++reads == 100) counter_.emplace();
    return UdpHardware::on_read(t, period, states);
  }
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override {
    const ReturnType r = UdpHardware::on_write(t, period, commands);
    if (period == 0.0 && counter_) {  // write_safe_command: the loop's stop
      allocations = counter_->count();
      counted = true;
      counter_.reset();
    }
    return r;
  }

 private:
  std::optional<pamctl::testing::AllocationCounter> counter_;
};
}  // namespace

TEST(Sil, NoAllocationInTheCycleOverUdp) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 10.1);
  ServerThread srv(s, true);
  UdpConfig u = s.hardware.udp;
  u.port = srv.port();
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingUdpHardware hw(*plant, s.simulation, u, {true, 20000});
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, free_running());
  srv.join();
  ASSERT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_GE(r.steps, 10000u);
  ASSERT_TRUE(hw.counted);
  EXPECT_EQ(hw.allocations, 0u);
}

// ---- the command line ----------------------------------------------------------------------

namespace {
int free_udp_port() { return UdpSocket::bound("127.0.0.1", 0, "test").port(); }
std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag)
      : path(std::filesystem::temp_directory_path() / ("pamctl-sil-" + tag + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};
}  // namespace

// A plant server killed mid-run (SIGKILL, wall clock): the loop holds hold_missing readings, the
// supervisor then enters the safe state, the link counts as lost after link_timeout periods,
// `pamctl rt` exits 3 with a complete log that records all of it.
namespace {

// Shell text that waits (up to 60 s) until the rt run's staged log (the hidden sibling
// .out.tmp-*/log.csv, flushed every 2 ms) has more than `rows` lines. A fixed sleep was not enough:
// an ASan build on a machine running two other builds took more than 1.5 s to start its loop.
std::string wait_for_logged_rows(std::size_t rows) {
  return "for i in $(seq 600); do n=$(cat .out.tmp-*/log.csv 2>/dev/null | wc -l); [ \"$n\" -gt " +
         std::to_string(rows) + " ] && break; sleep 0.1; done; ";
}

}  // namespace

TEST(SilCli, KilledPlantServerLeadsToTheSafeStateAndAFlaggedCompleteLog) {
  TempDir dir("kill");
  const std::string cli = PAMCTL_CLI;
  const std::string scen = dir.path.string() + "/s.yaml";
  {
    std::ofstream f(scen);
    f << slurp(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/robustness/nominal.yaml")
      << "\nhardware: {udp: {link_timeout: 400, missed_commands: 100000}}\nsupervisor: {hold_missing: 200}\n";
  }
  const std::string port = std::to_string(free_udp_port());
  const auto p =
      pamctl::testing::shell("cd " + dir.path.string() + " && { " + cli + " plant-server " + scen + " --port " + port +
                             " 2> server.log & spid=$!; sleep 0.3; " + cli + " rt " + scen + " --hardware udp --port " +
                             port + " --priority 0 --overrun catch-up --duration 30 -o out > rt.log 2>&1 & rpid=$!; " +
                             wait_for_logged_rows(700) + "kill -KILL $spid; wait $rpid; echo $?; }");
  EXPECT_EQ(p.out, "3\n") << slurp(dir.path / "rt.log");
  const std::string timing = slurp(dir.path / "out" / "timing.json");
  EXPECT_NE(timing.find("\"stop\": \"hardware error\""), std::string::npos) << timing;
  EXPECT_NE(timing.find("link lost"), std::string::npos) << timing;
  const SignalLog log = SignalLog::read_csv(dir.path / "out" / "log.csv");
  ASSERT_GT(log.rows(), 500u);
  // The last reading, the safe state, the end: in that order, within the configured periods.
  const std::size_t n = log.rows();
  std::size_t last_read = 0, first_safe = n;
  for (std::size_t k = 0; k < n; ++k) {
    if (log.at(k, log.index("rt.missing")) == 0.0) last_read = k;
    if (first_safe == n && log.at(k, log.index("loop.safe")) != 0.0) first_safe = k;
  }
  ASSERT_LT(first_safe, n) << "no safe state in the log";
  // catch-up runs every sample (one row each): hold_missing 200 readings held, the 201st missing
  // one is the supervisor's fault; the 400th missing read (link_timeout) stops the loop unlogged.
  // (The tolerances are this shared machine's: stalls of ~100 ms happen; the server's watchdog
  // is out of the way, its own test is below.)
  EXPECT_EQ(first_safe, last_read + 201);
  EXPECT_EQ(n - 1 - last_read, 399u);
  EXPECT_NE(slurp(dir.path / "out" / "metrics.json").find("aborted"), std::string::npos);
}

// SIGINT to `pamctl rt --hardware udp`: exit 130, the server's last command is the safe one and
// its session ends with the loop's bye.
TEST(SilCli, SigintSendsTheSafeCommandAndByeToThePlantServer) {
  TempDir dir("int");
  const std::string cli = PAMCTL_CLI;
  const std::string scen = dir.path.string() + "/s.yaml";
  {  // tolerant of this machine's stalls, so that only the SIGINT ends the run
    std::ofstream f(scen);
    f << slurp(std::string(PAMCTL_SOURCE_DIR) + "/scenarios/robustness/nominal.yaml")
      << "\nhardware: {udp: {link_timeout: 100000, missed_commands: 100000}}\nsupervisor: {hold_missing: 100000}\n";
  }
  const std::string port = std::to_string(free_udp_port());
  const auto p = pamctl::testing::shell(
      "cd " + dir.path.string() + " && { " + cli + " plant-server " + scen + " --port " + port +
      " --summary server.json 2> server.log & spid=$!; sleep 0.3; " + cli + " rt " + scen + " --hardware udp --port " +
      port + " --priority 0 --duration 30 -o out > rt.log 2>&1 & rpid=$!; " + wait_for_logged_rows(300) +
      "kill -INT $rpid; wait $rpid; echo $?; wait $spid; echo $?; }");
  EXPECT_EQ(p.out, "130\n0\n") << slurp(dir.path / "rt.log") << slurp(dir.path / "server.log");
  const std::string server = slurp(dir.path / "server.json");
  EXPECT_NE(server.find("\"end\": \"bye\""), std::string::npos) << server;
  EXPECT_NE(server.find("\"last_command_safe\": true"), std::string::npos) << server;
  const SignalLog log = SignalLog::read_csv(dir.path / "out" / "log.csv");
  EXPECT_GT(log.rows(), 100u);
}

TEST(SilCli, BadAddressesAndAMissingServerExitTwoWithoutOutput) {
  const std::string cli = PAMCTL_CLI;
  const auto bind = pamctl::testing::shell(cli + " plant-server paper-steps --bind example.org 2>&1");
  EXPECT_EQ(bind.rc, 2) << bind.out;
  EXPECT_NE(bind.out.find("--bind"), std::string::npos) << bind.out;
  EXPECT_NE(bind.out.find("IPv4"), std::string::npos) << bind.out;
  const auto port = pamctl::testing::shell(cli + " plant-server paper-steps --port 70000 2>&1");
  EXPECT_EQ(port.rc, 2) << port.out;
  EXPECT_NE(port.out.find("--port"), std::string::npos) << port.out;
  TempDir dir("none");
  const auto none =
      pamctl::testing::shell(cli + " rt paper-steps --hardware udp --priority 0 --port " +
                             std::to_string(free_udp_port()) + " -o " + (dir.path / "out").string() + " 2>&1");
  EXPECT_EQ(none.rc, 2) << none.out;
  EXPECT_NE(none.out.find("no plant server answered"), std::string::npos) << none.out;
  EXPECT_FALSE(std::filesystem::exists(dir.path / "out"));
}

// The other side of the format: fuzz/seeds/packet/ was written by Python's struct and zlib.crc32
// (an independent encoder and CRC); every seed decodes, and the state seed has the values given.
TEST(SilProtocol, PacketsWrittenByAnIndependentEncoderDecode) {
  const std::filesystem::path dir = std::filesystem::path(PAMCTL_SOURCE_DIR) / "fuzz" / "seeds" / "packet";
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".bin") continue;
    std::ifstream f(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    wire::Packet p;
    EXPECT_EQ(wire::decode(b, p), wire::DecodeStatus::Ok) << e.path();
    if (e.path().filename() == "state.bin") {
      EXPECT_EQ(p.type, wire::PacketType::State);
      EXPECT_EQ(p.seq, 18u);
      EXPECT_EQ(p.ack, 17u);
      EXPECT_EQ(p.hold_us, 512u);
      EXPECT_EQ(p.t, 0.018);
      ASSERT_EQ(p.count, 12);
      EXPECT_EQ(p.values[4], 3e5);
    }
    // A loop that predates the safety valves sends their bits as 0: hold.
    if (e.path().filename() == "command-safe.bin") {
      EXPECT_EQ(wire::safety_of(p.flags, 0), SafeAction::Hold);
      EXPECT_EQ(wire::safety_of(p.flags, 1), SafeAction::Hold);
    }
    if (e.path().filename() == "command-safety.bin") {
      EXPECT_EQ(p.flags & wire::kCommandSafe, wire::kCommandSafe);
      EXPECT_EQ(wire::safety_of(p.flags, 0), SafeAction::Vent);
      EXPECT_EQ(wire::safety_of(p.flags, 1), SafeAction::Equalise);
      EXPECT_EQ(wire::safety_of(p.flags, 2), SafeAction::Hold);
    }
    ++n;
  }
  EXPECT_GE(n, 8u);
}

TEST(SilProtocol, SafetyValveBitsRoundTripAndIgnoreTheUnusedCode) {
  std::uint32_t f = wire::kCommandSafe;
  for (std::size_t j = 0; j < wire::kSafetyJoints; ++j)
    f |= wire::safety_flag(j, j % 3 == 0 ? SafeAction::Hold : j % 3 == 1 ? SafeAction::Vent : SafeAction::Equalise);
  for (std::size_t j = 0; j < wire::kSafetyJoints; ++j)
    EXPECT_EQ(wire::safety_of(f, j), j % 3 == 0   ? SafeAction::Hold
                                     : j % 3 == 1 ? SafeAction::Vent
                                                  : SafeAction::Equalise);
  EXPECT_EQ(f & 0xFFu, wire::kCommandSafe);  // bits 0-7 untouched
  EXPECT_EQ(wire::safety_flag(8, SafeAction::Vent), 0u);
  EXPECT_EQ(wire::safety_of(0xFFFFFFFFu, 8), SafeAction::Hold);
  EXPECT_EQ(wire::safety_of(3u << 8, 0), SafeAction::Hold);  // code 3: unused
}

// The loop stops when the server reports its watchdog safe state: the plant no longer follows
// the commands, so controlling (and adapting) on would be blind. Lockstep, 60 % command loss,
// the watchdog after 3 periods without a command.
TEST(Sil, TheLoopStopsWhenTheServerReportsItsWatchdogSafeState) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 2.0,
                              {{"hardware.udp.faults.loss", "0.6"},
                               {"hardware.udp.faults.seed", "5"},
                               {"hardware.udp.missed_commands", "3"},
                               {"hardware.udp.lockstep_timeout", "0.002"},
                               {"supervisor.hold_missing", "1000"}});
  const SilRun r = run_sil(s, true);
  ASSERT_EQ(r.rt.stop, RtStop::HardwareError) << r.rt.stop_reason;
  EXPECT_NE(r.rt.stop_reason.find("watchdog safe state"), std::string::npos) << r.rt.stop_reason;
  EXPECT_TRUE(r.server.safe_state);
  EXPECT_TRUE(r.link.server_safe);
  EXPECT_LT(r.rt.last_sample, 1999u);
}

// --summary FILE is checked before the session: an existing file is kept unless --force, a
// folder or a missing parent folder is refused; each names --summary and exits 2.
TEST(SilCli, SummaryFileIsNeverOverwrittenSilently) {
  TempDir dir("summary");
  const std::string cli = PAMCTL_CLI;
  const std::string file = (dir.path / "server.json").string();
  {
    std::ofstream f(file);
    f << "mine\n";
  }
  const auto exists = pamctl::testing::shell(cli + " plant-server paper-steps --summary " + file + " 2>&1");
  EXPECT_EQ(exists.rc, 2) << exists.out;
  EXPECT_NE(exists.out.find("--summary"), std::string::npos) << exists.out;
  EXPECT_NE(exists.out.find("--force"), std::string::npos) << exists.out;
  EXPECT_EQ(slurp(file), "mine\n");
  const auto folder =
      pamctl::testing::shell(cli + " plant-server paper-steps --summary " + dir.path.string() + " 2>&1");
  EXPECT_EQ(folder.rc, 2) << folder.out;
  EXPECT_NE(folder.out.find("is a folder"), std::string::npos) << folder.out;
  const auto parent =
      pamctl::testing::shell(cli + " plant-server paper-steps --summary " + dir.path.string() + "/no/such.json 2>&1");
  EXPECT_EQ(parent.rc, 2) << parent.out;
  EXPECT_NE(parent.out.find("does not exist"), std::string::npos) << parent.out;
  // --force passes the check (the run then fails on the next bad value, --bind, before any session)
  const auto forced =
      pamctl::testing::shell(cli + " plant-server paper-steps --summary " + file + " --force --bind example.org 2>&1");
  EXPECT_EQ(forced.rc, 2) << forced.out;
  EXPECT_EQ(forced.out.find("--summary"), std::string::npos) << forced.out;
  EXPECT_NE(forced.out.find("--bind"), std::string::npos) << forced.out;
  EXPECT_EQ(slurp(file), "mine\n");
}

namespace pamctl {
namespace {

// The fault diagnosis in `pamctl rt --hardware udp`: the valve clogs on the plant server's side
// (its scenario's faults); the loop's own configuration injects nothing and knows only what it
// sent and what it reads back, and names the valve within milliseconds of the onset.
TEST(Sil, TheDiagnosisOverUdpNamesAValveBlockedOnTheServersSide) {
  const Scenario faulty = scenario("scenarios/faults/valve-blockage.yaml", 6.5);
  Scenario clean = faulty;
  clean.simulation.faults.clear();
  ASSERT_TRUE(clean.simulation.fdi.enabled);
  const RtResult r = run_sil(clean, true, &faulty).rt;
  ASSERT_TRUE(r.safe_state) << r.fault_reason;
  EXPECT_NE(r.fault_reason.find("fault diagnosis: valve 1"), std::string::npos) << r.fault_reason;
  EXPECT_GE(r.fdi.detection_time, 6.0);
  EXPECT_LE(r.fdi.detection_time, 6.02);                             // 10 ms in simulate()
  EXPECT_LE(r.safe_state_time, r.fdi.detection_time + 0.05 + 1e-9);  // the isolation window at most
  EXPECT_TRUE(r.fdi.enabled);
  EXPECT_EQ(r.fdi.component, "valve");
}

}  // namespace
}  // namespace pamctl
