#pragma once
// A bare closed loop for tests that must watch each update() call (allocation counting, status
// checks) without the simulator around it: plant, reference and controller of a scenario, the
// controller called every period with (t, dt), the plant moved by explicit Euler substeps (enough
// to move the state; tracking tests use simulate()).
#include <gtest/gtest.h>

#include <cstddef>
#include <span>
#include <vector>

#include "../alloc_counter.hpp"
#include "pamctl/control/controller.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"

namespace pamctl::testing {

struct ClosedLoopCount {
  std::size_t allocations = 0;  ///< heap allocations inside update() after the warm-up
  std::size_t not_ok = 0;       ///< updates that returned another status than Ok
};

/// Runs `steps` periods of `dt`; allocations are counted from step `warmup` on.
inline ClosedLoopCount closed_loop(const Plant& plant, const Reference& ref, Controller& ctrl, std::size_t steps,
                                   double dt, std::size_t warmup = 100) {
  const std::size_t n = plant.dof();
  Measurement m(n);
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  std::vector<double> x(plant.state_size()), dx(plant.state_size());
  plant.initial_state(x);
  m.p = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(plant.pressure_count()));  // the rig's pressure sensors
  plant.joints(x, m);
  plant.sense_pressures(x, m.p.data());
  ref.sample(0.0, r);
  ctrl.reset(m, r);
  VecRef ur(u);
  ClosedLoopCount out;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    plant.joints(x, m);
    plant.sense_pressures(x, m.p.data());
    ref.sample(t, r);
    ControlStatus st;
    {
      AllocationCounter c;
      st = ctrl.update(t, dt, m, r, ur);
      if (k >= warmup) out.allocations += c.count();
    }
    if (st != ControlStatus::Ok) ++out.not_ok;
    for (int sub = 0; sub < 10; ++sub) {
      plant.derivative(t, x, std::span<const double>(u.data(), n), dx);
      for (std::size_t i = 0; i < x.size(); ++i) x[i] += 0.1 * dt * dx[i];
    }
  }
  return out;
}

}  // namespace pamctl::testing
