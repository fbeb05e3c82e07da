// The recipe "how to add a controller" (issue 33), done for a toy law: a PD on the sliding
// surface, τ = −K s with s = ė + λ e. What a newcomer writes for a real law is what this file
// holds, split in two places:
//   1. the law's header and source (include/pamctl/control/<law>.hpp, src/control/<law>.cpp):
//      its Config, `visit_params` (every parameter declared once: key, unit, help, range), the
//      defaults per plant type, and the law (a Controller: name, reset, update), whose
//      constructor checks the declared ranges with check_declared (params.hpp);
//   2. one row in src/control/registry.cpp's rows():
//        ControllerType::of<ToyPd, ToyPdConfig>("toy-pd", {.summary = "...", .defaults = toy_pd_defaults})
// A law outside the library (this test) registers the same row with register_controller_type().
// The scenario reader, `pamctl controllers` and the tests that go over every row then know it.
#include <gtest/gtest.h>

#include <string>
#include <string_view>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/run.hpp"

namespace toy {

using namespace pamctl;

// ---- 1. the Config, its declaration and its defaults ---------------------------------------------

struct ToyPdConfig {
  Eigen::VectorXd lambda = Eigen::Vector2d(5.0, 5.0);  ///< λ [1/s]
  Eigen::VectorXd K = Eigen::Vector2d(40.0, 20.0);     ///< surface gain [N m s/rad]
};

void visit_params(ParamVisitor& v, ToyPdConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e", Range::positive()}, c.lambda);
  v.joint_vector({"K", "N m s/rad", "surface feedback: tau = -K s", Range::non_negative()}, c.K);
}

ToyPdConfig toy_pd_defaults(std::string_view /*plant*/) { return {}; }

// ---- 1. the law ------------------------------------------------------------------------------------

class ToyPd final : public Controller {
 public:
  explicit ToyPd(const ToyPdConfig& c)
      : Controller(c.lambda), K_(c.K), e_(Eigen::VectorXd::Zero(c.lambda.size())), de_(e_) {
    check_declared(c, "toy-pd", dof());  // the declared sizes and ranges, as the reader checks them
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "toy-pd"; }
  void reset(const Measurement& m, const ReferenceSample& r) override { compute_surface(m, r, e_, de_); }
  ControlStatus update(double /*t*/, double /*dt*/, const Measurement& m, const ReferenceSample& r,
                       VecRef u) noexcept override {
    compute_surface(m, r, e_, de_);
    u = -K_.cwiseProduct(s_);
    return u.allFinite() ? ControlStatus::Ok : ControlStatus::NonFinite;
  }

 private:
  Eigen::VectorXd K_, e_, de_;
};

// ---- 2. the row ------------------------------------------------------------------------------------

ControllerType toy_row() {
  return ControllerType::of<ToyPd, ToyPdConfig>(
      "toy-pd", {.summary = "toy PD on the sliding surface (the recipe's example)", .defaults = toy_pd_defaults});
}

}  // namespace toy

namespace {

using namespace pamctl;

class RecipeController : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { register_controller_type(toy::toy_row()); }
  static void TearDownTestSuite() { unregister_controller_type("toy-pd"); }
};

TEST_F(RecipeController, TheRowIsListedWithItsParameters) {
  const ControllerType& row = controller_type("toy-pd");
  EXPECT_EQ(row.summary, "toy PD on the sliding surface (the recipe's example)");
  EXPECT_FALSE(row.needs_two_link_model);  // built from its Config alone: every plant
  EXPECT_TRUE(row.tracks);
  EXPECT_FALSE(row.warm_start);
  EXPECT_NE(controller_type_list().find("toy-pd"), std::string::npos);
  // What `pamctl controllers toy-pd` prints, row by row.
  const auto params = controller_parameters("toy-pd");
  ASSERT_EQ(params.size(), 2u);
  EXPECT_EQ(params[0].key, "lambda");
  EXPECT_EQ(params[0].kind, "per joint");
  EXPECT_EQ(params[0].value, "[5, 5]");
  EXPECT_EQ(params[0].unit, "1/s");
  EXPECT_EQ(params[0].allowed, "a number > 0 per joint");
  EXPECT_EQ(params[1].key, "K");
  EXPECT_EQ(params[1].value, "[40, 20]");
  EXPECT_EQ(params[1].allowed, "a number >= 0 per joint");
  EXPECT_EQ(params[1].help, "surface feedback: tau = -K s");
  // A law without study hooks reports nothing (introspection.hpp's defaults).
  const auto c = make_controller(default_controller_config("toy-pd", "two-link", 2));
  EXPECT_EQ(c->introspection(), nullptr);
  EXPECT_EQ(introspect(*c).rule_count(), 0u);
  EXPECT_EQ(introspect(*c).adapts(), "nothing (fixed gains)");
}

// Built from a scenario's `controller: {type: toy-pd, ...}` section, it tracks paper-steps (the
// SMC's scenario: 20 s of filtered steps of 1 rad on the two-link arm) within a stated bound:
// after the first 2 s (the metrics window) an RMSE below 0.03 rad and a largest |e| below 0.15 rad
// per joint (measured: 0.0202 / 0.0182 rad and 0.090 / 0.080 rad; a PD has no model term, so the
// error follows the reference's acceleration, where the SMC's is far smaller).
TEST_F(RecipeController, BuildsFromAScenarioAndTracksPaperSteps) {
  const Scenario s = with_controller_section(builtin_scenario("paper-steps"), "{type: toy-pd, K: [40, 20]}");
  EXPECT_NE(s.effective_yaml.find("type: toy-pd"), std::string::npos) << s.effective_yaml;
  EXPECT_EQ(make_controller(s)->name(), "toy-pd");
  const RunOutcome r = simulate_scenario(s);
  ASSERT_FALSE(r.sim.aborted) << r.sim.abort_reason;
  EXPECT_EQ(r.controller, "toy-pd");
  ASSERT_EQ(r.metrics.joints.size(), 2u);
  for (const auto& j : r.metrics.joints) {
    EXPECT_LT(j.rmse, 0.03);
    EXPECT_LT(j.max_abs_e, 0.15);
  }
}

// The constructor checks what visit_params declares (check_declared), with the reader's ranges;
// the reader refuses the same values first, naming the scenario key.
TEST_F(RecipeController, TheDeclaredRangesAreChecked) {
  toy::ToyPdConfig bad;
  bad.K = Eigen::Vector2d(-1.0, 1.0);
  try {
    toy::ToyPd law(bad);
    FAIL() << "accepted K = [-1, 1]";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "K");
    EXPECT_STREQ(e.what(), "toy-pd: K must be >= 0");
  }
  bad.K = Eigen::Vector3d(1.0, 1.0, 1.0);
  try {
    toy::ToyPd law(bad);
    FAIL() << "accepted three entries of K for two joints";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "K");
    EXPECT_STREQ(e.what(), "toy-pd: K needs one entry per joint (2)");
  }
  try {
    (void)parse_scenario("controller: {type: toy-pd, K: [-1, 1]}\n", "toy.yaml");
    FAIL() << "the reader accepted K = [-1, 1]";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.K"), std::string::npos) << e.what();
  }
}

}  // namespace
