// The plant integrator's RK4 (src/sim/plant_integrator.hpp, issue 35): written out so that a step
// can look at its stages, it must stay odeint's runge_kutta4 bit for bit (every non-rig result
// depends on that), its stiffness estimate must read |hλ| off the stages, and the retaken periods
// (simulation.max_substeps) must keep a stiff plant stable where one RK4 step per period is not.
#include <gtest/gtest.h>

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "../src/sim/plant_integrator.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;
using integration_detail::PlantIntegrator;
using integration_detail::Rk4;
using integration_detail::State;

namespace {

// ẋ_i = λ_i (x_i − g_i): one joint (x0 its angle, x1 its velocity, fed by x1 = λ1 (x1 − 0)) and
// extra first-order states; the stiffness is known exactly.
class LinearPlant final : public Plant {
 public:
  explicit LinearPlant(std::vector<double> lambda) : lambda_(std::move(lambda)) {}
  [[nodiscard]] std::size_t dof() const noexcept override { return 1; }
  [[nodiscard]] std::size_t state_size() const noexcept override { return lambda_.size(); }
  [[nodiscard]] std::size_t input_size() const noexcept override { return 1; }
  void initial_state(std::span<double> x) const override {
    for (double& v : x) v = 1.0;
  }
  void derivative(double /*t*/, std::span<const double> x, std::span<const double> u,
                  std::span<double> dx) const noexcept override {
    for (std::size_t i = 0; i < x.size(); ++i) dx[i] = lambda_[i] * (x[i] - (i == 0 ? u[0] : 0.0));
  }
  void joints(std::span<const double> x, Measurement& m) const noexcept override {
    m.q[0] = x[0];
    m.dq[0] = x.size() > 1 ? x[1] : 0.0;
  }

 private:
  std::vector<double> lambda_;
};

bool bitwise_equal(const State& a, const State& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

// Every state of the rig (hysteresis on, 30 states) over 2000 steps of random valve commands:
// the written-out RK4 and odeint's runge_kutta4 give the same bits.
TEST(PlantRk4, IsOdeintsRungeKutta4BitForBit) {
  const Scenario s = parse_scenario("plant: {type: pam-rig}\n", "<rk4 test>");
  const auto plant = make_plant(s);
  Eigen::VectorXd u(2);
  u << 5.0, 5.0;
  const auto f = [&](const State& x, State& dx, double t) {
    plant->derivative(t, x, std::span<const double>(u.data(), 2), dx);
  };
  State a(plant->state_size()), b(plant->state_size());
  plant->initial_state(a);
  b = a;
  const State start = a;
  Rk4 mine(a.size());
  boost::numeric::odeint::runge_kutta4<State> theirs;
  std::uint64_t seed = 12345;
  const double h = 1e-3 / 3.0;
  for (int k = 0; k < 2000; ++k) {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    u[k % 2] = 10.0 * static_cast<double>(seed >> 11) / 9007199254740992.0;
    const double t = k * h;
    mine.step(f, a, t, h);
    theirs.do_step(f, b, t, h);
    ASSERT_TRUE(bitwise_equal(a, b)) << "step " << k;
  }
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NE(a[i], start[i]) << "state " << i << " never moved";
}

// On ẋ = λ x the stages give k2 − k1 = (z/2) k1 and k3 − k2 = (z²/4) k1, z = hλ: the estimate is |z|.
TEST(PlantRk4, StiffnessEstimateIsHLambdaOnALinearSystem) {
  for (const double z : {-0.5, -2.0, -3.3, -6.5, -20.0}) {
    const double h = 1e-3, lambda = z / h;
    const auto f = [&](const State& x, State& dx, double) { dx[0] = lambda * x[0]; };
    Rk4 rk(1);
    const State x{2.0};
    rk.first_stages(f, x, 0.0, h);
    EXPECT_NEAR(rk.stiffness(x, h), std::abs(z), 1e-9 * std::abs(z)) << "z = " << z;
  }
}

// A state too small to matter, or one that only its neighbours move (k1 = 0), does not count.
TEST(PlantRk4, StiffnessLeavesOutNegligibleAndNeighbourDrivenStates) {
  const double h = 1e-3;
  {
    const auto f = [&](const State& x, State& dx, double) { dx[0] = -6000.0 * (x[0] - 3e5); };
    Rk4 rk(1);
    const State x{3e5 + 1e-3};  // 1 mPa off its equilibrium: a change of 1e-8 relative
    rk.first_stages(f, x, 0.0, h);
    EXPECT_EQ(rk.stiffness(x, h), 0.0);
  }
  {
    // x1 at rest, pushed by x0: k1_1 = 0, its rate grows from the coupling only.
    const auto f = [&](const State& x, State& dx, double) {
      dx[0] = -1.0 * x[0];
      dx[1] = 1e-6 * (1.0 - x[0]);
    };
    Rk4 rk(2);
    const State x{1.0, 0.0};
    rk.first_stages(f, x, 0.0, h);
    EXPECT_LT(rk.stiffness(x, h), 0.01);
  }
}

// hλ = −5 per 1 ms period: one RK4 step per period grows the error by |R(−5)| ≈ 13.7 a period;
// with max_substeps the stages see it and every period is retaken in 2 steps (hλ = −2.5), which
// follow the exact decay.
TEST(PlantRk4, StiffPeriodsAreRetakenInSubstepsThatStayStable) {
  const LinearPlant plant({-5000.0});
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  SimulationConfig cfg;
  cfg.period = 1e-3;
  cfg.substeps = 1;
  State fixed{1.0}, retaken{1.0};
  PlantIntegrator one(plant, cfg, u);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(one.advance(fixed, k * 1e-3).empty());
  EXPECT_GT(std::abs(fixed[0]), 1e4) << "one step per period is unstable here";
  EXPECT_EQ(one.stiff_periods(), 0u);

  cfg.max_substeps = 10;
  PlantIntegrator adaptive(plant, cfg, u);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(adaptive.advance(retaken, k * 1e-3).empty());
  EXPECT_EQ(adaptive.stiff_periods(), 5u);
  // RK4 at hλ = −2.5: R = 1 − 2.5 + 3.125 − 2.604 + 1.628 = 0.648 per half period.
  const double R = 1.0 - 2.5 + 3.125 - 2.5 * 2.5 * 2.5 / 6.0 + 2.5 * 2.5 * 2.5 * 2.5 / 24.0;
  EXPECT_NEAR(retaken[0], std::pow(R, 10), 1e-12);
  EXPECT_LT(std::abs(retaken[0]), 0.02);
}

// A mild plant (hλ = −0.5) is never retaken: the same bits as fixed steps.
TEST(PlantRk4, NonStiffPeriodsAreTheFixedStepsBitForBit) {
  const LinearPlant plant({-500.0, -100.0});
  Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.3);
  SimulationConfig cfg;
  cfg.period = 1e-3;
  cfg.substeps = 1;
  State a{1.0, 1.0}, b{1.0, 1.0};
  PlantIntegrator fixed(plant, cfg, u);
  cfg.max_substeps = 10;
  PlantIntegrator adaptive(plant, cfg, u);
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(fixed.advance(a, k * 1e-3).empty());
    ASSERT_TRUE(adaptive.advance(b, k * 1e-3).empty());
  }
  EXPECT_TRUE(bitwise_equal(a, b));
  EXPECT_EQ(adaptive.stiff_periods(), 0u);
}

// The key: read, written to the effective config, and its bounds.
TEST(PlantRk4, MaxSubstepsKeyIsReadAndTheRigDefaultsSetIt) {
  const Scenario rig = parse_scenario("plant: {type: pam-rig}\n", "<rig>");
  EXPECT_EQ(rig.simulation.substeps, 1);
  EXPECT_EQ(rig.simulation.max_substeps, 10);
  const Scenario arm = parse_scenario("simulation: {max_substeps: 8}\n", "<arm>");
  EXPECT_EQ(arm.simulation.max_substeps, 8);
  EXPECT_EQ(parse_scenario("{}\n", "<arm>").simulation.max_substeps, 0);
  try {
    (void)parse_scenario("simulation: {max_substeps: -1}\n", "<bad>");
    FAIL() << "max_substeps -1 accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("max_substeps"), std::string::npos) << e.what();
  }
}
