// The dt contract (controller.hpp) in the real-time loop: dt is the time since the previous
// update. Under `skip` the sample index jumps over the deadlines already passed; the controller
// and the hardware's write are then given the periods that passed, (k − k_prev)·Ts, and the
// skipped periods are counted (timing.skipped_periods, timing.json "skipped_periods"). Under
// `catch-up` every update gets Ts. No timing number is asserted, only counts and values.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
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

TEST(DtContract, SkipOverrunPassesTheElapsedPeriodsAndCountsTheSkippedOnes) {
  // Every 10th read stalls 1.5–5.5 periods (the sleep is at least 2.5 ms; a busy machine adds).
  const PacedRun run = run_paced(OverrunPolicy::Skip, 2.5e-3, 10);
  const RtResult& r = run.r;
  ASSERT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_GT(r.timing.overruns, 0u);
  EXPECT_GT(r.timing.skipped_periods, 0u);
  EXPECT_EQ(r.timing.cycles + r.timing.skipped_periods, 201u);  // every sample run or skipped once
  EXPECT_EQ(r.last_sample, 200u);
  // The controller ran once per cycle; each dt a whole number of periods, the one the hardware
  // was told, and together they cover the run: sample 0's period + 200 periods.
  ASSERT_EQ(run.dts.size(), r.timing.cycles);
  ASSERT_EQ(run.write_periods.size(), r.timing.cycles);
  double periods = 0.0;
  bool longer = false;
  for (std::size_t i = 0; i < run.dts.size(); ++i) {
    const double m = run.dts[i] / run.period;
    ASSERT_NEAR(m, std::round(m), 1e-9) << "update " << i;
    ASSERT_GE(std::round(m), 1.0);
    ASSERT_EQ(run.dts[i], run.write_periods[i]) << "update " << i;
    periods += std::round(m);
    longer = longer || m > 1.5;
  }
  EXPECT_TRUE(longer);
  EXPECT_EQ(periods, 201.0);
  EXPECT_EQ(static_cast<std::size_t>(periods) - r.timing.cycles, r.timing.skipped_periods);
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
