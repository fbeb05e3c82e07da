// A user's own loop around a pamctl controller (issue 21, part 4): the built-in paper-steps
// scenario's plant, reference and EAFSMC, stepped by hand with the plant's derivative and a
// forward-Euler integrator of our own, 5 s at 1 ms (the first step level). Exits 0 when the controller tracks (max |e|
// over the last second of the level below 0.05 rad), 1 otherwise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <span>
#include <string>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"

int main() {
  try {
    const pamctl::Scenario s = pamctl::with_controller(pamctl::builtin_scenario("paper-steps"), "eafsmc");
    const auto plant = pamctl::make_plant(s);
    const auto ref = pamctl::make_reference(s);
    const auto ctrl = pamctl::make_controller(s);
    const std::size_t n = plant->dof();
    std::vector<double> x(plant->state_size()), dx(plant->state_size());
    plant->initial_state(x);
    pamctl::Measurement m(n);
    pamctl::ReferenceSample r(n);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    const double dt = 1e-3, h = dt / 20;
    double worst = 0;
    for (int k = 0; k <= 5000; ++k) {
      const double t = k * dt;
      plant->joints(x, m);
      ref->sample(t, r);
      if (k == 0) ctrl->reset(m, r);
      if (ctrl->update(t, dt, m, r, u) != pamctl::ControlStatus::Ok) {
        std::fprintf(stderr, "controller status not ok at t = %g\n", t);
        return 1;
      }
      if (t >= 4.0)
        for (std::size_t j = 0; j < n; ++j) worst = std::max(worst, std::abs(x[j] - r.q[static_cast<Eigen::Index>(j)]));
      for (int i = 0; i < 20; ++i) {  // our own integrator: 20 Euler steps per period
        plant->derivative(t + i * h, x, std::span<const double>(u.data(), n), dx);
        for (std::size_t e = 0; e < x.size(); ++e) x[e] += h * dx[e];
      }
    }
    std::printf("pamctl consumer: %s on %s, max |e| over 4-5 s = %.3g rad\n", std::string(ctrl->name()).c_str(),
                s.name.c_str(), worst);
    return worst < 0.05 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pamctl consumer: %s\n", e.what());
    return 1;
  }
}
