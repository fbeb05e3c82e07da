// The per-sample cost of the plug-in route (docs/own-law-cpp.md "What it costs"): the example's
// terminal SMC (examples/cpp-plugin/tsmc.cpp) compiled into this executable and the same source
// dlopen()ed as a plug-in, their update() timed alternately on the same inputs, rounds of 20 000
// calls; the built-in smc beside them for scale. Prints the median and fastest round's ns per
// update of each and the plug-in/compiled-in ratios. Not a test (timing never is): run
//   build/tests/pamctl_plugin_bench [rounds]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "../../examples/cpp-plugin/tsmc.cpp"  // the law compiled in (its entry points too)
#include "pamctl/control/plugin_loader.hpp"

namespace {

using namespace pamctl;

// ns per update over `calls` samples of a smooth trajectory around the reference.
double time_updates(Controller& c, std::size_t calls) {
  Measurement m(2);
  ReferenceSample r(2);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
  VecRef ur(u);
  c.reset(m, r);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < calls; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    r.q << std::sin(t), std::cos(t);
    r.dq << std::cos(t), -std::sin(t);
    r.ddq << -std::sin(t), -std::cos(t);
    m.q = r.q.array() + 0.01 * std::sin(7.0 * t);
    m.dq = r.dq.array() + 0.02 * std::cos(7.0 * t);
    (void)c.update(t, 1e-3, m, r, ur);
    sink += u[0];
  }
  const auto t1 = std::chrono::steady_clock::now();
  if (!std::isfinite(sink)) std::printf("(non-finite)\n");
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(calls);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 101;
  std::vector<ControllerType> rows;
  pamctl_plugin_rows(&rows);  // this executable's own copy of the law
  const auto compiled_in = rows[0].make(rows[0].defaults("two-link"));
  (void)load_plugin(PAMCTL_PLUGIN_TSMC);
  const ControllerType& row = controller_type("tsmc");
  const auto plugged = row.make(row.defaults("two-link"));
  const auto smc = make_controller(default_controller_config("smc", "two-link", 2));
  // The loop's inputs without a law: what every number below includes.
  std::vector<double> a, b, s;
  for (int i = 0; i < rounds; ++i) {
    a.push_back(time_updates(*compiled_in, 20000));
    b.push_back(time_updates(*plugged, 20000));
    s.push_back(time_updates(*smc, 20000));
  }
  const auto lo = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  std::printf("ns per update over %d alternating rounds of 20000 calls (inputs built in the loop): median, fastest\n",
              rounds);
  std::printf("tsmc compiled in: %7.1f %7.1f\ntsmc plug-in:     %7.1f %7.1f\nsmc built-in:     %7.1f %7.1f\n",
              median(a), lo(a), median(b), lo(b), median(s), lo(s));
  std::vector<double> ratio;
  for (int i = 0; i < rounds; ++i) ratio.push_back(b[i] / a[i]);
  std::printf("plug-in / compiled in: fastest %.3f, median of the rounds' ratios %.3f (%.3f .. %.3f)\n", lo(b) / lo(a),
              median(ratio), lo(ratio), *std::max_element(ratio.begin(), ratio.end()));
  return 0;
}
