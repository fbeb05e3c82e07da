#include "pamctl/loop/loop_parts.hpp"

#include "pamctl/model/plant.hpp"

namespace pamctl {

namespace {

Eigen::VectorXd log_lambda(const LoopConfig& cfg, std::size_t n) {
  return cfg.surface_lambda.size() == idx(n) ? cfg.surface_lambda : Eigen::VectorXd::Constant(idx(n), 2.0);
}

std::unique_ptr<fdi::FaultDiagnoser> make_diagnoser(const Plant& plant, const LoopConfig& cfg) {
  if (!cfg.fdi.enabled) return nullptr;
  fdi::FdiSensing s;
  s.pressures = cfg.sensors.pressure;
  s.angle_resolution = cfg.sensors.resolution();
  s.angle_noise = cfg.sensors.noise_std;
  s.pressure_noise = cfg.sensors.pressure_noise_std;
  s.delay = cfg.sensors.delay;
  return std::make_unique<fdi::FaultDiagnoser>(plant, cfg.fdi, s, cfg.period);
}

Measurement sized_measurement(std::size_t n, std::size_t np) {
  Measurement m(n);
  if (np) m.p = Eigen::VectorXd::Zero(idx(np));
  return m;
}

}  // namespace

LoopParts::LoopParts(const Plant& plant, const Controller& ctrl, const LoopConfig& cfg)
    : n(plant.dof()),
      np(cfg.sensors.pressure ? plant.pressure_count() : 0),
      meas(sized_measurement(n, np)),
      truth(n),
      r(n),
      u(Eigen::VectorXd::Zero(idx(n))),
      u_act(Eigen::VectorXd::Zero(idx(n))),
      actuation(ActuationChain::for_plant(plant, cfg.actuator, cfg.faults)),
      sensing_noise(measure_sensing_noise(cfg.sensors, n, cfg.period)),
      supervisor(cfg.supervisor, cfg.period, actuation.neutral(), cfg.sensors.resolution(), cfg.sensors.noise_std),
      diagnoser(make_diagnoser(plant, cfg)),
      columns(log_columns(plant, cfg)),
      row(plant, ctrl, columns),
      safety(n),
      safe_action_(cfg.safe_action),
      own_surface_(ctrl.has_surface()),
      log_lambda_(log_lambda(cfg, n)),
      log_s_(Eigen::VectorXd::Zero(idx(n))),
      scratch_(n) {}

void LoopParts::reset(Controller& ctrl, const Measurement& fallback) {
  supervisor.reset(meas, r);
  safety.reset();
  const Measurement& m0 = reset_measurement(meas, fallback, scratch_);
  ctrl.set_sensing_noise(sensing_noise);
  ctrl.reset(m0, r);
  if (diagnoser) diagnoser->reset(m0);
  if (!own_surface_) loop_surface(m0);
}

void LoopParts::fill_row(double t, const Controller& ctrl, bool frozen) noexcept {
  row.fill(t, truth, r, own_surface_ ? ctrl.surface() : log_s_, u_act, meas, u, frozen, supervisor.safe());
  if (diagnoser) diagnoser->write(row.fdi_columns());
}

void LoopParts::loop_surface(const Measurement& m) noexcept {
  log_s_ = (m.dq - r.dq) + log_lambda_.cwiseProduct(m.q - r.q);
}

}  // namespace pamctl
