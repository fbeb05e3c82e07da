// The dt contract (controller.hpp): a law's update() is given dt = the control period every
// call of a run. The real-time loop keeps it so after an overrun too: under `skip` the sample
// index jumps over the deadlines already passed, the controller still gets dt = Ts (its Euler
// steps were tuned at Ts), the hardware's read/write are told the time that passed, and the
// skipped periods are counted (timing.skipped_periods, timing.json "skipped_periods").
// No timing number is asserted, only counts and values.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/hw/hardware.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/io/scenario.hpp"

using namespace pamctl;
using namespace pamctl::hw;

namespace {

// The scenario's law, with every dt it is given recorded (preallocated: update stays allocation-free).
class DtRecorder final : public Controller {
 public:
  explicit DtRecorder(std::unique_ptr<Controller> inner) : Controller(inner->dof(), {}), inner_(std::move(inner)) {
    dts.reserve(100000);
  }
  std::vector<double> dts;
  [[nodiscard]] std::string_view name() const noexcept override { return "dt-recorder"; }
  void reset(const Measurement& m, const ReferenceSample& r) override { inner_->reset(m, r); }
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r,
                       VecRef u) noexcept override {
    if (dts.size() < dts.capacity()) dts.push_back(dt);
    return inner_->update(t, dt, m, r, u);
  }

 private:
  std::unique_ptr<Controller> inner_;
};

// Two torque joints at rest; every `slow_every`-th read takes `read_delay_s` (an overrun of a
// few periods at Ts = 1 ms); every write's period is recorded.
class SlowHardware : public HardwareInterface {
 public:
  double read_delay_s = 0.0;
  std::size_t slow_every = 1;
  std::vector<double> write_periods;

 protected:
  CallbackReturn on_configure(InterfaceSpec& spec) override {
    for (std::size_t j = 0; j < 2; ++j) {
      spec.states.push_back({joint_interface(j, "position"), "rad"});
      spec.states.push_back({joint_interface(j, "velocity"), "rad/s"});
      spec.commands.push_back({joint_interface(j, "effort"), "N m"});
      spec.safe_command.push_back(0.0);
    }
    write_periods.reserve(100000);
    return CallbackReturn::Success;
  }
  ReturnType on_read(double, double, std::span<double> states) noexcept override {
    if (read_delay_s > 0 && ++reads_ % slow_every == 0)
      std::this_thread::sleep_for(std::chrono::duration<double>(read_delay_s));
    std::fill(states.begin(), states.end(), 0.0);
    return ReturnType::Ok;
  }
  ReturnType on_write(double, double period, std::span<const double>) noexcept override {
    if (period > 0.0 && write_periods.size() < write_periods.capacity()) write_periods.push_back(period);
    return ReturnType::Ok;
  }

 private:
  std::size_t reads_ = 0;
};

struct PacedRun {
  RtResult r;
  std::vector<double> dts, write_periods;
  double period = 0.0;
};

// 0.2 s of paper-steps' SMC (201 samples) at Ts = 1 ms, paced, against the slow hardware.
PacedRun run_paced(OverrunPolicy policy, double read_delay_s, std::size_t slow_every) {
  const Scenario s =
      with_settings(builtin_scenario("paper-steps"),
                    {{"simulation.duration", "0.2"}, {"metrics.from", "0"}, {"metrics.to", "0.2"}}, "test");
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  DtRecorder ctrl(make_controller(s));
  SlowHardware hw;
  hw.read_delay_s = read_delay_s;
  hw.slow_every = slow_every;
  RtOptions o;
  o.priority = 0;
  o.lock_memory = false;
  o.pace = true;
  o.overrun = policy;
  PacedRun run;
  run.r = run_rt_loop(hw, *plant, *ref, ctrl, s.simulation, s.simulation.duration, o);
  run.dts = ctrl.dts;
  run.write_periods = hw.write_periods;
  run.period = s.simulation.period;
  return run;
}

}  // namespace

// (b) of issue 33: an overrun of 1–5 periods under `skip` passes dt = Ts and counts the skipped periods.
TEST(DtContract, SkipOverrunPassesThePeriodAndCountsTheSkippedPeriods) {
  // Every 10th read stalls 1.5–5.5 periods (the sleep is at least 2.5 ms; a busy machine adds).
  const PacedRun run = run_paced(OverrunPolicy::Skip, 2.5e-3, 10);
  const RtResult& r = run.r;
  ASSERT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_GT(r.timing.overruns, 0u);
  EXPECT_GT(r.timing.skipped_periods, 0u);
  EXPECT_EQ(r.timing.cycles + r.timing.skipped_periods, 201u);  // every sample run or skipped once
  EXPECT_EQ(r.last_sample, 200u);
  // The controller ran once per cycle, each time with dt = Ts exactly.
  ASSERT_EQ(run.dts.size(), r.timing.cycles);
  for (std::size_t i = 0; i < run.dts.size(); ++i) ASSERT_EQ(run.dts[i], run.period) << "update " << i;
  // The hardware was told the time that passed: the cycles after a skip wrote over 2 or more periods.
  double periods_written = 0.0;
  bool longer = false;
  for (const double p : run.write_periods) {
    periods_written += p / run.period;
    longer = longer || p > 1.5 * run.period;
  }
  EXPECT_TRUE(longer);
  // Sample 0 writes over one period, every later cycle over the periods since the previous one.
  EXPECT_NEAR(periods_written, 1.0 + 200.0, 1e-6);
}

TEST(DtContract, CatchUpPassesThePeriodAndSkipsNothing) {
  const PacedRun run = run_paced(OverrunPolicy::CatchUp, 2.5e-3, 10);
  ASSERT_EQ(run.r.stop, RtStop::Completed) << run.r.stop_reason;
  EXPECT_GT(run.r.timing.overruns, 0u);
  EXPECT_EQ(run.r.timing.skipped_periods, 0u);
  ASSERT_EQ(run.dts.size(), 201u);
  for (const double dt : run.dts) ASSERT_EQ(dt, run.period);
  for (const double p : run.write_periods) ASSERT_EQ(p, run.period);
}
