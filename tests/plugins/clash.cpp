// A test plug-in whose row is named like a built-in (smc): the loader must refuse it naming both
// (tests/cli/test_cli_plugin.cpp).
#include "pamctl/control/plugin.hpp"
#include "pamctl/params.hpp"

namespace {
using namespace pamctl;
struct ClashConfig {
  Eigen::VectorXd K = Eigen::Vector2d(1.0, 1.0);
};
void visit_params(ParamVisitor& v, ClashConfig& c) { v.joint_vector({"K", "N m", "gain", Range::any()}, c.K); }
ClashConfig clash_defaults(std::string_view /*plant*/) { return {}; }
class Clash final : public PluginLaw<Clash> {
 public:
  explicit Clash(const ClashConfig& c) : PluginLaw(c.K) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "smc"; }
  void on_reset(const Measurement&, const ReferenceSample&) {}
  ControlStatus on_update(double, double, const Measurement&, const ReferenceSample&, VecRef u) {
    u.setZero();
    return ControlStatus::Ok;
  }
};
}  // namespace

PAMCTL_PLUGIN(plugin_row<Clash, ClashConfig>("smc", {.summary = "a clash", .defaults = clash_defaults}));
