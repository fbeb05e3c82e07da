// The real-time loop (hw/rt_loop.hpp), the hardware interface (hw/hardware.hpp), the sim backend
// (hw/sim_hardware.hpp) and the log ring (spsc_rows.hpp). No timing number is ever asserted:
// only counts, orders and values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/analysis/metrics.hpp"
#include "pamctl/hw/hardware.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/hw/sim_hardware.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/sim/simulator.hpp"
#include "pamctl/spsc_rows.hpp"
#include "support/log_checks.hpp"
#include "support/process.hpp"
#include "support/rt_options.hpp"

// Last: glibc's <resolv.h>, which httplib includes, defines _res, a name Eigen's headers use.
#include <httplib.h>

using namespace pamctl;
using namespace pamctl::hw;

namespace {

Scenario scenario(const std::string& file_or_builtin, double duration) {
  Scenario s = file_or_builtin.find('/') == std::string::npos
                   ? builtin_scenario(file_or_builtin)
                   : load_scenario(std::string(PAMCTL_SOURCE_DIR) + "/" + file_or_builtin);
  const std::string d = std::to_string(duration);
  return with_settings(s, {{"simulation.duration", d}, {"metrics.from", "0"}, {"metrics.to", d}}, "test");
}

using pamctl::test::free_running;

// The sim backend with a window of counted allocations (reads 100 .. the safe command) and a
// record of the last write.
class CountingSimHardware : public SimHardware {
 public:
  using SimHardware::SimHardware;
  std::size_t allocations = 0, reads = 0, writes = 0;
  std::vector<double> last_write = std::vector<double>(8, 0.0);
  bool last_write_was_safe = false;

 protected:
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override {
    if (++reads == 100) counter_.emplace();
    return SimHardware::on_read(t, period, states);
  }
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override {
    ++writes;
    std::copy(commands.begin(), commands.end(), last_write.begin());
    last_write_was_safe = std::equal(commands.begin(), commands.end(), safe_command().begin());
    if (period == 0.0 && counter_) {  // write_safe_command: the loop's stop
      allocations = counter_->count();
      counter_.reset();
    }
    return SimHardware::on_write(t, period, commands);
  }

 private:
  std::optional<pamctl::testing::AllocationCounter> counter_;
};

// A small recording test double: two torque joints, constant readings, every write recorded.
class RecordingHardware : public HardwareInterface {
 public:
  std::vector<std::vector<double>> writes;
  std::vector<std::string> calls;
  double read_delay_s = 0.0;  // a deliberately slow read (overrun tests)

 protected:
  CallbackReturn on_configure(InterfaceSpec& spec) override {
    calls.push_back("configure");
    for (std::size_t j = 0; j < 2; ++j) {
      spec.states.push_back({joint_interface(j, "position"), "rad"});
      spec.states.push_back({joint_interface(j, "velocity"), "rad/s"});
      spec.commands.push_back({joint_interface(j, "effort"), "N m"});
      spec.safe_command.push_back(0.0);
    }
    writes.reserve(100000);
    return CallbackReturn::Success;
  }
  CallbackReturn on_activate() override {
    calls.push_back("activate");
    return CallbackReturn::Success;
  }
  CallbackReturn on_deactivate() override {
    calls.push_back("deactivate");
    return CallbackReturn::Success;
  }
  CallbackReturn on_error() noexcept override { return CallbackReturn::Success; }
  ReturnType on_read(double, double, std::span<double> states) noexcept override {
    if (read_delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(read_delay_s));
    std::fill(states.begin(), states.end(), 0.0);
    return ReturnType::Ok;
  }
  ReturnType on_write(double, double, std::span<const double> c) noexcept override {
    writes.emplace_back(c.begin(), c.end());
    return ReturnType::Ok;
  }
};

std::size_t count_cycle_allocations(const std::string& scenario_name, double duration) {
  const Scenario s = scenario(scenario_name, duration);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingSimHardware hw(*plant, s.simulation, SimHardwareOptions{true});
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, free_running());
  EXPECT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_GE(r.steps, 10000u);
  EXPECT_GT(hw.reads, 10000u);
  return hw.allocations;
}

}  // namespace

// (a) The cycle allocates nothing: 10 000 cycles of the PAM rig with EAFSMC (pressures,
// difference velocity, 12-bit D/A) and of the two-link arm, counted from the 100th read to the
// loop's safe command.
TEST(RtLoop, NoAllocationInTheCyclePamRigEafsmc) {
  EXPECT_EQ(count_cycle_allocations("scenarios/robustness/nominal.yaml", 10.1), 0u);
}

TEST(RtLoop, NoAllocationInTheCycleTwoLinkArm) { EXPECT_EQ(count_cycle_allocations("paper-steps", 10.1), 0u); }

// (a'') Through a safe state that switches the safety valves (the diagnosis names valve 1 of the
// stuck-valve scenario; vent): the sim backend's plant vents joint 1 only, the cycle allocates
// nothing, and the run's words say what was done; lockstep: the same as simulate().
TEST(RtLoop, NoAllocationInTheCycleThroughAVentingSafeAction) {
  Scenario s = scenario("scenarios/faults/valve-stuck.yaml", 7.0);
  s.simulation.safe_action.valve = SafeAction::Vent;
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingSimHardware hw(*plant, s.simulation, SimHardwareOptions{true});
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, free_running());
  EXPECT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  ASSERT_TRUE(r.safe_state);
  EXPECT_NE(r.fault_reason.find("; safe action: vent on joint 1"), std::string::npos) << r.fault_reason;
  EXPECT_EQ(plant->safety(0), SafeAction::Vent);
  EXPECT_EQ(plant->safety(1), SafeAction::Hold);
  EXPECT_EQ(hw.allocations, 0u);
  auto plant2 = make_plant(s);
  auto ctrl2 = make_controller(s);
  const SimulationResult sim = simulate(*plant2, *ref, *ctrl2, s.simulation);
  EXPECT_EQ(sim.safe_state_time, r.safe_state_time);
  EXPECT_EQ(sim.fault_reason, r.fault_reason);
  const std::size_t q1 = 1;  // t, q1, ...
  ASSERT_EQ(sim.log.names()[q1], "q1");
  EXPECT_EQ(sim.log.at(sim.log.rows() - 1, q1), r.log.at(r.log.rows() - 1, q1));
}

// A backend without safety outputs holds instead, and says so before the loop.
TEST(RtLoop, ABackendWithoutSafetyOutputsHoldsAndWarns) {
  Scenario s = scenario("scenarios/faults/valve-stuck.yaml", 6.5);
  s.simulation.safe_action.valve = SafeAction::Vent;
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  struct NoSafety : CountingSimHardware {
    using CountingSimHardware::CountingSimHardware;
    bool set_safety(std::size_t, SafeAction a) noexcept override { return a == SafeAction::Hold; }
    [[nodiscard]] bool has_safety(SafeAction a) const noexcept override { return a == SafeAction::Hold; }
  } hw(*plant, s.simulation, SimHardwareOptions{true});
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, free_running());
  ASSERT_TRUE(r.safe_state);
  EXPECT_EQ(plant->safety(0), SafeAction::Hold);
  EXPECT_NE(r.fault_reason.find("vent on joint 1 (not available here: held instead)"), std::string::npos)
      << r.fault_reason;
  bool warned = false;
  for (const auto& w : r.timing.warnings) warned = warned || w.find("safe action 'vent' is not available") == 0;
  EXPECT_TRUE(warned);
}

// (a') With a live scope (`rt --live`) and a browser reading its stream, the cycle still
// allocates nothing, also while the supervisor enters the safe state (its reason goes to the scope
// through a fixed buffer); the stream carries the safe state with the reason, then the end.
TEST(RtLoop, NoAllocationInTheCycleWithALiveScopeThroughTheSafeState) {
  Scenario s = scenario("scenarios/faults/encoder-stuck.yaml", 8.0);
  s.simulation.fdi.enabled = false;  // the supervisor's stale check (below) is this test's subject
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingSimHardware hw(*plant, s.simulation, SimHardwareOptions{true});
  live::ScopeMeta meta;
  meta.scenario = s.name;
  meta.controller = std::string(ctrl->name());
  meta.dof = plant->dof();
  meta.period = s.simulation.period;
  meta.signals = rt_log_names(*plant, *ctrl, s.simulation);
  live::ScopeOptions so;
  so.port = 0;
  so.rate_hz = 200;
  live::Scope scope(meta, so);
  std::string got;
  std::atomic<bool> connected{false};
  std::thread browser([&] {
    httplib::Client c("127.0.0.1", scope.port());
    c.set_read_timeout(10, 0);
    c.Get("/stream", [&](const char* d, std::size_t n) {
      connected = true;
      got.append(d, n);
      return got.find("event: end") == std::string::npos;
    });
  });
  while (!connected) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the history frame came
  RtOptions o = free_running();
  o.scope = &scope;
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, o);
  scope.finish("safe state");
  browser.join();
  EXPECT_TRUE(r.safe_state);
  EXPECT_GT(hw.reads, 7000u);
  EXPECT_EQ(hw.allocations, 0u);
  EXPECT_NE(got.find("\"safe\":true"), std::string::npos);
  EXPECT_NE(got.find("stale measurement: joint 2"), std::string::npos) << got.substr(0, 2000);
  EXPECT_NE(got.find("event: end"), std::string::npos);
  EXPECT_GT(scope.stats().rows_sent, 1000u);  // 8 s at 200 rows/s
}

// (b) Lockstep: the sim backend in the real-time loop is the offline simulation, sample for sample.
void expect_lockstep_equals_simulate(const std::string& name, double duration) {
  SCOPED_TRACE(name);
  const Scenario s = scenario(name, duration);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl_sim = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *ctrl_sim, s.simulation);
  ASSERT_FALSE(sim.aborted) << sim.abort_reason;
  auto ctrl_rt = make_controller(s);
  SimHardware hw(*plant, s.simulation, SimHardwareOptions{true});
  const RtResult rt = run_rt_loop(hw, *plant, *ref, *ctrl_rt, s.simulation, s.simulation.duration, free_running());
  ASSERT_EQ(rt.stop, RtStop::Completed) << rt.stop_reason;
  ASSERT_EQ(rt.log.rows(), sim.log.rows());
  ASSERT_EQ(rt.log.cols(), sim.log.cols() + rt_timing_names().size());
  ASSERT_TRUE(pamctl::testing::log_starts_with(rt.log, sim.log));  // exact
  const Metrics a = compute_metrics(sim.log, s.metrics, plant->input_name());
  const Metrics b = compute_metrics(rt.log, s.metrics, plant->input_name());
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    EXPECT_EQ(a.joints[j].rmse, b.joints[j].rmse);
    EXPECT_EQ(a.joints[j].max_abs_e, b.joints[j].max_abs_e);
    EXPECT_EQ(a.joints[j].energy, b.joints[j].energy);
    EXPECT_EQ(a.joints[j].total_variation, b.joints[j].total_variation);
  }
  EXPECT_EQ(rt.safe_state, sim.safe_state);
  EXPECT_EQ(rt.saturated_samples, sim.saturated_samples);
  EXPECT_EQ(rt.frozen_samples, sim.frozen_samples);
}

TEST(RtLoop, LockstepSimBackendReproducesSimulatePamRig) {
  expect_lockstep_equals_simulate("scenarios/robustness/nominal.yaml", 3.0);
}
TEST(RtLoop, LockstepSimBackendReproducesSimulateTwoLinkArm) { expect_lockstep_equals_simulate("paper-steps", 3.0); }
TEST(RtLoop, LockstepSimBackendReproducesSimulateWithAFault) {
  expect_lockstep_equals_simulate("scenarios/faults/encoder-dropout.yaml", 4.0);
}

// (c) An interrupt ends the paced loop at the next cycle: the safe command is the last write, the
// hardware is deactivated, log.csv is complete and readable.
TEST(RtLoop, InterruptWritesSafeCommandDeactivatesAndClosesTheLog) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 30.0);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingSimHardware hw(*plant, s.simulation);
  const auto dir = std::filesystem::temp_directory_path() / ("pamctl-rt-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  RtOptions o = free_running();
  o.pace = true;
  o.log_csv = dir / "log.csv";
  clear_interrupt();
  std::thread interrupter([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    request_interrupt();
  });
  const RtResult r = run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, o);
  interrupter.join();
  clear_interrupt();
  EXPECT_EQ(r.stop, RtStop::Interrupted);
  EXPECT_TRUE(hw.last_write_was_safe);
  for (std::size_t i = 0; i < plant->input_size(); ++i) EXPECT_EQ(hw.last_write[i], 5.0);
  EXPECT_EQ(hw.lifecycle(), Lifecycle::Inactive);
  EXPECT_GT(r.steps, 10u);
  EXPECT_LT(r.last_sample, 30000u);
  const SignalLog back = SignalLog::read_csv(o.log_csv);
  EXPECT_EQ(back.names(), r.log.names());
  ASSERT_EQ(back.rows(), r.log.rows());
  EXPECT_EQ(back.rows(), r.steps - r.timing.dropped_rows);
  EXPECT_EQ(back.at(back.rows() - 1, 0), r.log.at(r.log.rows() - 1, 0));
  std::filesystem::remove_all(dir);
}

// (d) The lifecycle: read/write refused unless active; deactivate and report_error write the safe command.
TEST(RtHardware, ReadAndWriteAreRefusedUnlessActive) {
  RecordingHardware hw;
  EXPECT_EQ(hw.read(0, 1e-3), ReturnType::Error);
  EXPECT_EQ(hw.write(0, 1e-3), ReturnType::Error);
  EXPECT_EQ(hw.activate(), CallbackReturn::Error);  // not configured
  ASSERT_EQ(hw.configure(), CallbackReturn::Success);
  EXPECT_EQ(hw.lifecycle(), Lifecycle::Inactive);
  EXPECT_EQ(hw.read(0, 1e-3), ReturnType::Error);
  EXPECT_EQ(hw.write(0, 1e-3), ReturnType::Error);
  EXPECT_TRUE(hw.writes.empty());
  ASSERT_EQ(hw.activate(), CallbackReturn::Success);
  EXPECT_EQ(hw.read(0, 1e-3), ReturnType::Ok);
  hw.commands()[0] = 3.0;
  EXPECT_EQ(hw.write(0, 1e-3), ReturnType::Ok);
  EXPECT_EQ(hw.state_index("joint2/velocity"), 3u);
  EXPECT_EQ(hw.command_index("joint2/effort"), 1u);
  EXPECT_EQ(hw.state_index("joint3/position"), HardwareInterface::npos);
}

TEST(RtHardware, DeactivateAndErrorWriteTheSafeCommand) {
  RecordingHardware hw;
  ASSERT_EQ(hw.configure(), CallbackReturn::Success);
  ASSERT_EQ(hw.activate(), CallbackReturn::Success);
  hw.commands()[0] = 7.0;
  hw.commands()[1] = -2.0;
  ASSERT_EQ(hw.write(0.1, 1e-3), ReturnType::Ok);
  ASSERT_EQ(hw.deactivate(), CallbackReturn::Success);
  ASSERT_EQ(hw.writes.size(), 2u);
  EXPECT_EQ(hw.writes.back(), (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(hw.lifecycle(), Lifecycle::Inactive);
  EXPECT_EQ(hw.calls, (std::vector<std::string>{"configure", "activate", "deactivate"}));
  EXPECT_EQ(hw.write(0.2, 1e-3), ReturnType::Error);  // inactive again
  ASSERT_EQ(hw.activate(), CallbackReturn::Success);
  hw.commands()[1] = 4.0;
  ASSERT_EQ(hw.write(0.3, 1e-3), ReturnType::Ok);
  hw.report_error();
  EXPECT_EQ(hw.writes.back(), (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(hw.lifecycle(), Lifecycle::Error);
  EXPECT_EQ(hw.read(0.4, 1e-3), ReturnType::Error);
}

TEST(RtHardware, SimBackendDeclaresTheRigInterfaces) {
  const Scenario s = scenario("scenarios/robustness/nominal.yaml", 1.0);
  auto plant = make_plant(s);
  SimHardware hw(*plant, s.simulation);
  ASSERT_EQ(hw.configure(), CallbackReturn::Success);
  EXPECT_NE(hw.state_index("joint1/position"), HardwareInterface::npos);
  EXPECT_NE(hw.state_index("joint2/velocity"), HardwareInterface::npos);
  if (s.simulation.sensors.pressure) {
    EXPECT_NE(hw.state_index("joint1/pressure_agonist"), HardwareInterface::npos);
    EXPECT_NE(hw.state_index("joint2/pressure_antagonist"), HardwareInterface::npos);
  }
  ASSERT_EQ(hw.command_interfaces().size(), 2u);
  EXPECT_EQ(hw.command_interfaces()[0].name, "joint1/valve");
  EXPECT_EQ(hw.command_interfaces()[0].unit, "V");
  EXPECT_EQ(std::vector<double>(hw.safe_command().begin(), hw.safe_command().end()), (std::vector<double>{5.0, 5.0}));
}

// (e) Overruns with a deliberately slow hardware (every read takes 2.5 periods).
RtResult run_slow(OverrunPolicy policy, RecordingHardware& hw) {
  const Scenario s = scenario("paper-steps", 0.05);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  hw.read_delay_s = 2.5e-3;
  RtOptions o = free_running();
  o.pace = true;
  o.overrun = policy;
  return run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, o);
}

TEST(RtLoop, OverrunSkipDropsPassedDeadlines) {
  RecordingHardware hw;
  const RtResult r = run_slow(OverrunPolicy::Skip, hw);
  EXPECT_EQ(r.stop, RtStop::Completed);
  EXPECT_GT(r.timing.overruns, 0u);
  EXPECT_GT(r.timing.skipped_periods, 0u);
  EXPECT_LT(r.timing.cycles, 51u);
  EXPECT_EQ(r.timing.cycles + r.timing.skipped_periods, 51u);  // every sample run or skipped once
  EXPECT_EQ(r.last_sample, 50u);
  // The log's sample times jump over the skipped periods.
  bool gap = false;
  for (std::size_t k = 1; k < r.log.rows(); ++k) gap = gap || r.log.at(k, 0) - r.log.at(k - 1, 0) > 1.5e-3;
  EXPECT_TRUE(gap);
  EXPECT_EQ(hw.writes.back(), (std::vector<double>{0.0, 0.0}));
}

TEST(RtLoop, OverrunCatchUpKeepsEveryDeadline) {
  RecordingHardware hw;
  const RtResult r = run_slow(OverrunPolicy::CatchUp, hw);
  EXPECT_EQ(r.stop, RtStop::Completed);
  EXPECT_GT(r.timing.overruns, 0u);
  EXPECT_EQ(r.timing.skipped_periods, 0u);
  EXPECT_EQ(r.timing.cycles, 51u);
  ASSERT_EQ(r.log.rows(), 51u);
  for (std::size_t k = 0; k < r.log.rows(); ++k) EXPECT_NEAR(r.log.at(k, 0), 1e-3 * static_cast<double>(k), 1e-12);
  const std::size_t ov = r.log.index("rt.overrun");
  double flagged = 0;
  for (std::size_t k = 0; k < r.log.rows(); ++k) flagged += r.log.at(k, ov);
  EXPECT_EQ(static_cast<std::size_t>(flagged), r.timing.overruns);
}

// (f) The SPSC ring.
TEST(RtSpscRing, PreservesOrderAcrossThreads) {
  SpscRows ring(2, 64);
  constexpr std::size_t kRows = 200000;
  std::thread producer([&] {
    for (std::size_t i = 0; i < kRows; ++i) {
      const double row[2] = {static_cast<double>(i), -static_cast<double>(i)};
      while (!ring.try_push(row)) std::this_thread::yield();
    }
  });
  std::vector<double> out(2);
  std::size_t next = 0;
  bool in_order = true;
  while (next < kRows) {
    if (!ring.try_pop(out)) continue;
    in_order = in_order && out[0] == static_cast<double>(next) && out[1] == -static_cast<double>(next);
    ++next;
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_FALSE(ring.try_pop(out));
}

TEST(RtSpscRing, FullRingCountsDropsWithoutBlocking) {
  SpscRows ring(1, 4);
  for (int i = 0; i < 4; ++i) {
    const double v = i;
    EXPECT_TRUE(ring.try_push(std::span<const double>(&v, 1)));
  }
  std::size_t allocations = 0;
  {
    pamctl::testing::AllocationCounter c;
    for (int i = 0; i < 10; ++i) {
      const double v = 100 + i;
      EXPECT_FALSE(ring.try_push(std::span<const double>(&v, 1)));
    }
    allocations = c.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(ring.dropped(), 10u);
  std::vector<double> out(1);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out[0], i);  // the oldest rows were kept, the new ones dropped
  }
  EXPECT_FALSE(ring.try_pop(out));
}

// The command line: an unreachable backend and bad values exit 2 with a message naming the option;
// SIGINT ends `pamctl rt` with exit 130 and a complete, readable result (timing.json says so).
TEST(RtCli, UnreachableBackendsAndBadValuesExitTwo) {
  const std::string cli = PAMCTL_CLI;
  const auto udp =
      pamctl::testing::shell(cli + " rt paper-steps --hardware udp --priority 0 -o /tmp/pamctl-rt-never 2>&1");
  EXPECT_EQ(udp.rc, 2) << udp.out;  // no plant server on the default port
  EXPECT_NE(udp.out.find("no plant server answered at 127.0.0.1:47100"), std::string::npos) << udp.out;
  EXPECT_FALSE(std::filesystem::exists("/tmp/pamctl-rt-never"));
  const auto bad = pamctl::testing::shell(cli + " rt paper-steps --overrun never 2>&1");
  EXPECT_EQ(bad.rc, 2) << bad.out;
  EXPECT_NE(bad.out.find("--overrun"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("catch-up"), std::string::npos) << bad.out;
  const auto hw = pamctl::testing::shell(cli + " rt paper-steps --hardware serial 2>&1");
  EXPECT_EQ(hw.rc, 2) << hw.out;
  EXPECT_NE(hw.out.find("--hardware"), std::string::npos) << hw.out;
}

TEST(RtCli, SigintExits130WithSafeStopAndACompleteLog) {
  const auto dir = std::filesystem::temp_directory_path() / ("pamctl-rt-cli-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string scen = std::string(PAMCTL_SOURCE_DIR) + "/scenarios/robustness/nominal.yaml";
  const auto p = pamctl::testing::shell("cd " + dir.string() + " && { " + PAMCTL_CLI + " rt " + scen +
                                        " --duration 60 --priority 0 -o out > run.log 2>&1 & pid=$!; sleep 1.5; "
                                        "kill -INT $pid; wait $pid; echo $?; }");
  EXPECT_EQ(p.out, "130\n");
  std::ifstream t(dir / "out" / "timing.json");
  std::stringstream timing;
  timing << t.rdbuf();
  EXPECT_NE(timing.str().find("\"stop\": \"interrupted\""), std::string::npos) << timing.str();
  const SignalLog log = SignalLog::read_csv(dir / "out" / "log.csv");
  EXPECT_GT(log.rows(), 10u);
  EXPECT_TRUE(log.has("rt.latency"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "metrics.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "config.yaml"));
  std::filesystem::remove_all(dir);
}
