// A test plug-in (tests/CMakeLists.txt builds it; tests/control/test_plugin.cpp and
// tests/cli/test_cli_plugin.cpp load it): a PD on the sliding surface that fails on purpose in
// each of the ways the contract says a plug-in law may fail, one row each:
//   test-throw        throws std::runtime_error from update at t >= fail_at (an aborted run)
//   test-law-error    returns law_error("...") at t >= fail_at (an aborted run, no throw)
//   test-bad-status   returns NonFinite at t >= fail_at (an aborted run)
//   test-ctor-throws  its constructor throws (an error of the run: exit 2)
//   test-reset-throws its reset throws (an error of the run: exit 2)
#include <stdexcept>
#include <string>

#include "pamctl/control/plugin.hpp"
#include "pamctl/params.hpp"

namespace {

using namespace pamctl;

enum class Failure { Throw, LawError, BadStatus, Constructor, Reset };

struct FailingConfig {
  Eigen::VectorXd lambda = Eigen::Vector2d(5.0, 5.0);  ///< λ [1/s]
  Eigen::VectorXd K = Eigen::Vector2d(40.0, 20.0);     ///< [N m s/rad]
  double fail_at = 3.0;                                ///< [s]
};

void visit_params(ParamVisitor& v, FailingConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope", Range::positive()}, c.lambda);
  v.joint_vector({"K", "N m s/rad", "surface feedback -K s", Range::non_negative()}, c.K);
  v.number({"fail_at", "s", "the time from which update fails", Range::non_negative()}, c.fail_at);
}

FailingConfig failing_defaults(std::string_view /*plant*/) { return {}; }

template <Failure F>
class FailingLaw final : public PluginLaw<FailingLaw<F>> {
  using Base = PluginLaw<FailingLaw<F>>;

 public:
  explicit FailingLaw(const FailingConfig& c)
      : Base(c.lambda), c_(c), e_(Eigen::VectorXd::Zero(c.lambda.size())), de_(e_) {
    if (F == Failure::Constructor) throw std::runtime_error("the test law's constructor fails on purpose");
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "failing-test-law"; }
  void on_reset(const Measurement& m, const ReferenceSample& r) {
    if (F == Failure::Reset) throw std::logic_error("the test law's reset fails on purpose");
    this->compute_surface(m, r, e_, de_);
  }
  ControlStatus on_update(double t, double /*dt*/, const Measurement& m, const ReferenceSample& r, VecRef u) {
    this->compute_surface(m, r, e_, de_);
    u = -c_.K.cwiseProduct(this->s_);
    if (t >= c_.fail_at) {
      if (F == Failure::Throw) throw std::runtime_error("deliberate failure of the test law (std::runtime_error)");
      if (F == Failure::LawError) return this->law_error("the test law reports a failure without throwing");
      if (F == Failure::BadStatus) return ControlStatus::NonFinite;
    }
    return ControlStatus::Ok;
  }

 private:
  FailingConfig c_;
  Eigen::VectorXd e_, de_;
};

template <Failure F>
ControllerType row(const char* name, const char* summary) {
  return plugin_row<FailingLaw<F>, FailingConfig>(name, {.summary = summary, .defaults = failing_defaults});
}

}  // namespace

PAMCTL_PLUGIN(row<Failure::Throw>("test-throw", "test plug-in: throws in update from fail_at on"),
              row<Failure::LawError>("test-law-error", "test plug-in: law_error() from fail_at on"),
              row<Failure::BadStatus>("test-bad-status", "test plug-in: NonFinite from fail_at on"),
              row<Failure::Constructor>("test-ctor-throws", "test plug-in: its constructor throws"),
              row<Failure::Reset>("test-reset-throws", "test plug-in: its reset throws"));
