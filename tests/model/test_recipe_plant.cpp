// The recipe "how to add a plant" (docs/architecture.md), done for a toy: a plant is a class
// that implements model/plant.hpp's Plant (dof, state_size, input_size, initial_state,
// derivative, joints; optional input limits, neutral input, pressures and internals), and the
// simulator (sim/simulator.hpp simulate) drives it with any controller whose joint count
// matches. Nothing else in the library is touched for that. A plant that a scenario file can
// name ("plant: {type: ...}") needs more: there is no plant registry, so the type is added in
// io/scenario.hpp (PlantConfig: its fields and dof()), io/plant_section.cpp (read_plant: the
// type's name in the choice and its keys) and io/scenario.cpp (make_plant: its construction;
// make_controller only for a plant with its own actuator drive, as pam-rig has).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <span>

#include "pamctl/control/baselines.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

namespace {

/// The toy: one joint, a mass m on a viscous damper c, driven by a force u (input "tau"):
/// m q̈ + c q̇ = u,  x = [q, q̇].
class DampedMass final : public Plant {
 public:
  DampedMass(double mass, double damping, double q0) : m_(mass), c_(damping), q0_(q0) {}

  [[nodiscard]] std::size_t dof() const noexcept override { return 1; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return 2; }
  [[nodiscard]] std::size_t input_size() const noexcept override { return 1; }
  void initial_state(std::span<double> x) const override {
    x[0] = q0_;
    x[1] = 0.0;
  }
  void derivative(double /*t*/, std::span<const double> x, std::span<const double> u,
                  std::span<double> dx) const noexcept override {
    dx[0] = x[1];
    dx[1] = (u[0] - c_ * x[1]) / m_;
  }
  void joints(std::span<const double> x, Measurement& m) const noexcept override {
    m.q[0] = x[0];
    m.dq[0] = x[1];
  }
  // The actuator saturates at ±50 N (the simulator clamps commands to this range).
  [[nodiscard]] double input_min(std::size_t) const noexcept override { return -50.0; }
  [[nodiscard]] double input_max(std::size_t) const noexcept override { return 50.0; }

 private:
  double m_, c_, q0_;
};

PidConfig one_joint_pid() {
  PidConfig c;
  c.Kp = Eigen::VectorXd::Constant(1, 400.0);
  c.Ki = Eigen::VectorXd::Constant(1, 200.0);
  c.Kd = Eigen::VectorXd::Constant(1, 60.0);
  c.u_max = Eigen::VectorXd::Constant(1, 50.0);
  return c;
}

}  // namespace

// The bound: after a 1 s transient, the PID on the toy tracks a 0.5 rad, 0.5 Hz sinusoid with
// the error the linear loop predicts, A |E/R(jω)| with E/R = (m s³ + c s²) / (m s³ + (c + Kd) s²
// + Kp s + Ki) = 0.0247 rad here, within 10 % (sampling and the transient's remains). A broken
// plant, a wrong sign or a state the simulator does not integrate misses it by far.
TEST(RecipePlant, AToyPlantIsDrivenByAControllerThroughTheSimulatorAndTracks) {
  const DampedMass plant(2.0, 0.5, 0.0);
  const SinusoidReference ref(SinusoidConfig{{0.0}, {0.5}, {0.5}, {0.0}});
  PidController ctrl(one_joint_pid());
  SimulationConfig cfg;
  cfg.duration = 5.0;
  cfg.period = 1e-3;
  const SimulationResult r = simulate(plant, ref, ctrl, cfg);
  ASSERT_FALSE(r.aborted) << r.abort_reason;
  ASSERT_EQ(r.steps, 5001u);
  const std::size_t t = r.log.index("t"), q = r.log.index("q1"), qd = r.log.index("qd1"), u = r.log.index("tau1");
  double worst = 0.0, largest_u = 0.0;
  for (std::size_t k = 0; k < r.log.rows(); ++k) {
    largest_u = std::max(largest_u, std::abs(r.log.at(k, u)));
    if (r.log.at(k, t) >= 1.0) worst = std::max(worst, std::abs(r.log.at(k, q) - r.log.at(k, qd)));
  }
  const double m = 2.0, c = 0.5, Kp = 400.0, Ki = 200.0, Kd = 60.0, A = 0.5;
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * 0.5);
  const double predicted = A * std::abs((m * s * s * s + c * s * s) / (m * s * s * s + (c + Kd) * s * s + Kp * s + Ki));
  EXPECT_NEAR(predicted, 0.0247, 5e-4);
  EXPECT_NEAR(worst, predicted, 0.1 * predicted);
  EXPECT_LE(largest_u, 50.0);  // the plant's input range is applied
  for (const auto& name : r.log.names()) EXPECT_NE(name.rfind("plant.", 0), 0u) << name;  // no internals declared
}

// A scenario cannot name the toy: plant types are a fixed choice in io/plant_section.cpp (no
// registry), so adding one to scenario files means the three io/ edits listed above.
TEST(RecipePlant, AScenarioKnowsOnlyTheBuiltInPlantTypes) {
  try {
    (void)parse_scenario("plant: {type: damped-mass}\n", "toy.yaml");
    FAIL() << "an unknown plant type was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("plant.type"), std::string::npos) << msg;
    EXPECT_NE(msg.find("pam-rig"), std::string::npos) << msg;
  }
}
