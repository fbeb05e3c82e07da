// The recipe "how to add a hardware backend" (issue 33 item 6; docs/architecture.md),
// done for a toy: an in-memory double-integrator "rig" (J q̈ = τ per joint, integrated exactly
// over each period with the last command held) behind the HardwareInterface, driven by the
// real-time loop (hw::run_rt_loop) free-running in lockstep (one period per cycle, no wall
// clock). A backend is one class: declare the interfaces in on_configure, fill the states in
// on_read, take the commands in on_write; the lifecycle, the safe command and the loop are the
// library's. Stated bound: PID (the registry's defaults) tracks paper-steps' filtered steps on
// the toy with |e| ≤ 0.02 rad once the first second is past, and RMSE ≤ 0.005 rad over the run
// (measured: 0.0098 and 0.0016 rad). To make such a backend `pamctl rt --hardware NAME`: the
// class in include/pamctl/hw/NAME_hardware.hpp + src/hw/NAME_hardware.cpp, one row in
// src/rig/backends.cpp's kBackends (name, built, why not, lockstep, factory), the `--hardware`
// help text in apps/pamctl, and, with settings of its own, a `hardware.NAME:` section
// (hw/hardware_config.hpp, src/io/hardware_section.cpp). There is no `hardware: {type: …}` key.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "pamctl/hw/hardware.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/io/scenario.hpp"

using namespace pamctl;
using namespace pamctl::hw;

namespace {

// Step 1 of the recipe: the backend. Two joints of inertia J [kg m²], torque-driven.
class DoubleIntegratorRig final : public HardwareInterface {
 public:
  explicit DoubleIntegratorRig(double inertia) : J_(inertia) {}

  // Optional: the true state for the log's standard columns (a simulated backend has it).
  bool ground_truth(Measurement& truth, std::span<double>) const noexcept override {
    for (std::size_t j = 0; j < kJoints; ++j) {
      truth.q[idx(j)] = q_[j];
      truth.dq[idx(j)] = dq_[j];
    }
    return true;
  }
  [[nodiscard]] std::vector<Counter> counters() const override { return {{"toy_reads", static_cast<double>(reads_)}}; }

 protected:
  // The interfaces the loop binds by name (hardware.hpp): position (required), velocity, effort.
  CallbackReturn on_configure(InterfaceSpec& spec) override {
    for (std::size_t j = 0; j < kJoints; ++j) {
      spec.states.push_back({joint_interface(j, "position"), "rad"});
      spec.states.push_back({joint_interface(j, "velocity"), "rad/s"});
      spec.commands.push_back({joint_interface(j, "effort"), "N m"});
      spec.safe_command.push_back(0.0);  // torque off
    }
    return CallbackReturn::Success;
  }
  // Lockstep: every read after the first advances exactly one period under the held torque.
  ReturnType on_read(double, double, std::span<double> states) noexcept override {
    if (reads_++ > 0)
      for (std::size_t j = 0; j < kJoints; ++j) {
        const double a = tau_[j] / J_;
        q_[j] += dq_[j] * kTs + 0.5 * a * kTs * kTs;
        dq_[j] += a * kTs;
      }
    for (std::size_t j = 0; j < kJoints; ++j) {
      states[2 * j] = q_[j];
      states[2 * j + 1] = dq_[j];
    }
    return ReturnType::Ok;
  }
  ReturnType on_write(double, double, std::span<const double> commands) noexcept override {
    std::copy(commands.begin(), commands.end(), tau_.begin());
    return ReturnType::Ok;
  }

 private:
  static constexpr std::size_t kJoints = 2;
  static constexpr double kTs = 1e-3;  // the scenario's simulation.period
  double J_;
  std::array<double, kJoints> q_{}, dq_{}, tau_{};
  std::size_t reads_ = 0;
};

}  // namespace

TEST(RecipeBackend, ToyDoubleIntegratorRigTracksInTheRealTimeLoop) {
  // Step 2: a scenario for the loop's settings, the reference, the controller and the plant
  // model the log is laid out for (two joints, torque input "tau").
  Scenario s = parse_scenario(
      "name: toy-rig\n"
      "plant: {type: two-link, initial_q: [0, 0]}\n"
      "controller: {type: pid}\n"
      "simulation: {duration: 10, period: 0.001}\n",
      "<toy-rig>");
  auto model = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  DoubleIntegratorRig rig(1.0);
  // Step 3: run_rt_loop, free-running (no SCHED_FIFO, no mlockall, no pacing: lockstep).
  RtOptions o;
  o.priority = 0;
  o.lock_memory = false;
  o.pace = false;
  const RtResult r = run_rt_loop(rig, *model, *ref, *ctrl, s.simulation, s.simulation.duration, o);
  ASSERT_EQ(r.stop, RtStop::Completed) << r.stop_reason;
  EXPECT_EQ(r.timing.cycles, 10001u);
  EXPECT_FALSE(r.safe_state) << r.fault_reason;
  ASSERT_EQ(r.log.rows(), 10001u);
  EXPECT_EQ(rig.lifecycle(), Lifecycle::Inactive);  // deactivated by the loop
  ASSERT_EQ(r.hardware.size(), 1u);
  EXPECT_EQ(r.hardware[0].name, "toy_reads");
  double sq = 0.0, late_max = 0.0;
  std::size_t count = 0;
  for (const char* e : {"e1", "e2"}) {
    const std::size_t c = r.log.index(e);
    for (std::size_t k = 0; k < r.log.rows(); ++k) {
      const double v = r.log.at(k, c);
      sq += v * v;
      ++count;
      if (r.log.at(k, 0) >= 1.0) late_max = std::max(late_max, std::abs(v));
    }
  }
  const double rmse = std::sqrt(sq / static_cast<double>(count));
  EXPECT_LE(late_max, 0.02);
  EXPECT_LE(rmse, 0.005);
  RecordProperty("rmse_rad", std::to_string(rmse));
  RecordProperty("max_abs_e_after_1s_rad", std::to_string(late_max));
}
