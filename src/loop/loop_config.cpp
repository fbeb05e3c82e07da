#include "pamctl/loop/loop_config.hpp"

#include "pamctl/model/plant.hpp"

namespace pamctl {

namespace {

bool finite_range(const Plant& p) {
  for (std::size_t i = 0; i < p.input_size(); ++i)
    if (p.input_max(i) < 1e299 || p.input_min(i) > -1e299) return true;
  return false;
}

}  // namespace

LogColumns log_columns(const Plant& plant, const LoopConfig& cfg) {
  LogColumns x;
  x.meas = !cfg.sensors.ideal_joints() || !cfg.faults.empty();
  x.cmd = finite_range(plant) || cfg.actuator.torque_limit > 0.0 || cfg.actuator.dac_bits > 0 || !cfg.faults.empty();
  x.fdi = cfg.fdi.enabled;
  x.fdi_pressures = x.fdi && cfg.sensors.pressure && plant.pressure_count() > 0;
  x.loop = x.cmd || x.meas || x.fdi;
  return x;
}

}  // namespace pamctl
