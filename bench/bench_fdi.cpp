// The fault diagnosis' cost per sample (issue 34, docs/performance.md "Fault diagnosis"), beside
// what a sample costs anyway, in one run so that the ratios come from the same machine state:
//   BM_FdiUpdate/pressures      FaultDiagnoser::update, chamber pressures sensed (sensors.pressure)
//   BM_FdiUpdate/no_pressures   the same without them (no chamber residuals: the chamber predictor
//                               runs open loop for τ̂; recorded with EAFSMC's observer drive)
//   BM_FdiWrite                 FaultDiagnoser::write, the sample's fdi.* log columns (pressures)
//   BM_EafsmcControlSample      one EAFSMC control update on the rig (the rig's default set)
//   BM_RigModelStep             one control period of the rig model (rig default: RK4, retaken where stiff)
// Each replays 10 s of a recorded healthy closed-loop run on the PAM rig: the soak's reference
// (0.6 rad sinusoids at 0.1 / 0.13 Hz) and sensing (angle noise 5e-4 rad, pressure noise 1 kPa,
// seed 2026), EAFSMC, recorded once with the loop's own sensing chain and integrator. A replay
// that reaches the record's end starts it again (reset untimed). Run:
//   build/bench/pamctl_bench --benchmark_filter='Fdi|EafsmcControlSample|RigModelStep'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "../src/sim/plant_integrator.hpp"
#include "pamctl/fdi/diagnoser.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/loop/sensing.hpp"

using namespace pamctl;

namespace {

constexpr double kRecordSeconds = 10.0;

// Without pressure sensors EAFSMC drives the rig through its chamber observer (its default
// actuator inverse needs the pressures): the recording's law differs, the diagnosis does not.
Scenario rig_scenario(bool pressures) {
  return parse_scenario(std::string(R"(
plant: {type: pam-rig}
reference: {type: sinusoid, offset: [0, 0], amplitude: [0.6, 0.6], frequency: [0.1, 0.13], phase: [1.5708, 0]}
fdi: {enabled: true, act: false}
)") + (pressures ? "sensors: {noise_std: 5.0e-4, pressure_noise_std: 1000, noise_seed: 2026, pressure: true}\n"
                   "controller: {type: eafsmc}\n"
                 : "sensors: {noise_std: 5.0e-4, noise_seed: 2026, pressure: false}\n"
                   "controller: {type: eafsmc, drive: observer}\n"),
                        "<bench fdi rig>");
}

/// One healthy closed-loop run, sample by sample: the plant state at the sample, what the
/// controller and the diagnosis saw, and the input held over the period before it.
struct Record {
  Scenario s;
  std::unique_ptr<Plant> plant;
  std::vector<std::vector<double>> x;
  std::vector<Measurement> m;
  std::vector<ReferenceSample> r;
  std::vector<Eigen::VectorXd> u_held, u;  ///< u_held[k]: the input over [t_{k-1}, t_k]; u[k]: computed at t_k
};

Record record(bool pressures) {
  Record rec{rig_scenario(pressures), nullptr, {}, {}, {}, {}, {}};
  const Scenario& s = rec.s;
  rec.plant = make_plant(s);
  const Plant& plant = *rec.plant;
  const auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const std::size_t n = plant.dof(), np = s.simulation.sensors.pressure ? plant.pressure_count() : 0;
  const double Ts = s.simulation.period;
  SensingChain sensing(s.simulation.sensors, {}, n, np, Ts);
  std::vector<double> x(plant.state_size()), p_true(plant.pressure_count());
  plant.initial_state(x);
  Measurement truth(n), m(n);
  if (np) m.p = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(np));
  ReferenceSample r(n);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n)), held = u;
  for (std::size_t i = 0; i < n; ++i)
    u[static_cast<Eigen::Index>(i)] = held[static_cast<Eigen::Index>(i)] = plant.neutral_input(i);
  integration_detail::PlantIntegrator integrator(plant, s.simulation, u);
  ctrl->set_sensing_noise(measure_sensing_noise(s.simulation.sensors, n, Ts));
  const auto samples = static_cast<std::size_t>(kRecordSeconds / Ts);
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * Ts;
    plant.joints(x, truth);
    plant.sense_pressures(x, p_true.data());
    sensing.measure(t, truth, p_true, m);
    ref->sample(t, r);
    if (k == 0) ctrl->reset(m, r);
    held = u;
    ctrl->update(t, Ts, m, r, u);
    for (std::size_t i = 0; i < n; ++i) {
      auto& v = u[static_cast<Eigen::Index>(i)];
      v = std::clamp(v, plant.input_min(i), plant.input_max(i));
    }
    rec.x.push_back(x);
    rec.m.push_back(m);
    rec.r.push_back(r);
    rec.u_held.push_back(held);
    rec.u.push_back(u);
    if (const std::string e = integrator.advance(x, t); !e.empty()) throw std::runtime_error(e);
  }
  return rec;
}

const Record& recorded(bool pressures) {
  static const Record with = record(true), without = record(false);
  return pressures ? with : without;
}

fdi::FaultDiagnoser make_diagnoser(const Record& rec) {
  const LoopConfig& c = rec.s.simulation;
  fdi::FdiSensing sense;  // as the loop builds it (src/loop/loop_parts.cpp)
  sense.pressures = c.sensors.pressure;
  sense.angle_resolution = c.sensors.resolution();
  sense.angle_noise = c.sensors.noise_std;
  sense.pressure_noise = c.sensors.pressure_noise_std;
  sense.delay = c.sensors.delay;
  return fdi::FaultDiagnoser(*rec.plant, c.fdi, sense, c.period);
}

void BM_FdiUpdate(benchmark::State& state, bool pressures) {
  const Record& rec = recorded(pressures);
  fdi::FaultDiagnoser d = make_diagnoser(rec);
  const double Ts = rec.s.simulation.period;
  d.reset(rec.m[0]);
  std::size_t k = 1, alarms = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(d.update(static_cast<double>(k) * Ts, rec.m[k], rec.u_held[k]));
    if (++k == rec.m.size()) {
      state.PauseTiming();
      alarms += d.summary().detected ? 1 : 0;
      d.reset(rec.m[0]);
      k = 1;
      state.ResumeTiming();
    }
  }
  state.counters["columns"] = static_cast<double>(d.signal_count());
  state.counters["false_alarm_replays"] = static_cast<double>(alarms + (d.summary().detected ? 1 : 0));
}

void BM_FdiWrite(benchmark::State& state) {
  const Record& rec = recorded(true);
  fdi::FaultDiagnoser d = make_diagnoser(rec);
  d.reset(rec.m[0]);
  for (std::size_t k = 1; k < 2000; ++k)
    d.update(static_cast<double>(k) * rec.s.simulation.period, rec.m[k], rec.u_held[k]);
  std::vector<double> out(d.signal_count());
  for (auto _ : state) {
    d.write(out.data());
    benchmark::DoNotOptimize(out.data());
  }
}

void BM_EafsmcControlSample(benchmark::State& state) {
  const Record& rec = recorded(true);
  auto ctrl = make_controller(rec.s);
  const double Ts = rec.s.simulation.period;
  ctrl->set_sensing_noise(measure_sensing_noise(rec.s.simulation.sensors, rec.plant->dof(), Ts));
  Eigen::VectorXd u(static_cast<Eigen::Index>(rec.plant->dof()));
  ctrl->reset(rec.m[0], rec.r[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctrl->update(static_cast<double>(k) * Ts, Ts, rec.m[k], rec.r[k], u));
    benchmark::DoNotOptimize(u.data());
    if (++k == rec.m.size()) {
      state.PauseTiming();
      ctrl->reset(rec.m[0], rec.r[0]);
      k = 0;
      state.ResumeTiming();
    }
  }
}

void BM_RigModelStep(benchmark::State& state) {
  const Record& rec = recorded(true);
  Eigen::VectorXd u = rec.u[0];
  integration_detail::PlantIntegrator integrator(*rec.plant, rec.s.simulation, u);
  std::vector<double> x = rec.x[0];
  std::size_t k = 0;
  for (auto _ : state) {
    std::copy(rec.x[k].begin(), rec.x[k].end(), x.begin());  // no allocation: the same size
    u = rec.u[k];
    benchmark::DoNotOptimize(integrator.advance(x, static_cast<double>(k) * rec.s.simulation.period));
    benchmark::DoNotOptimize(x.data());
    if (++k == rec.x.size()) k = 0;
  }
  state.counters["substeps"] = rec.s.simulation.substeps;
}

}  // namespace

BENCHMARK_CAPTURE(BM_FdiUpdate, pressures, true);
BENCHMARK_CAPTURE(BM_FdiUpdate, no_pressures, false);
BENCHMARK(BM_FdiWrite);
BENCHMARK(BM_EafsmcControlSample);
BENCHMARK(BM_RigModelStep);
