#pragma once
/// @file sim_hardware.hpp
/// The `sim` backend: the scenario's plant (rigid arm or PAM rig) advanced in-process behind the
/// hardware interface. Each read() integrates the plant from the last read to t with the last
/// written command held (zero-order hold, the simulator's PlantIntegrator: RK4 with the
/// scenario's step length, or dopri5), then reads it through SimulatedSensors (delay, noise,
/// encoder rounding, encoder faults) and, on the rig with sensors.pressure, the pressure
/// sensors. It exports "jointN/position", "jointN/velocity" (the sensors' delayed true
/// velocity: a tachometer; the loop's VelocityEstimator applies the scenario's velocity source),
/// the pressures, and "jointN/valve" [V] or "jointN/effort" [N m] commands.
///
/// Wall-clock mode (default): t is the loop's wall time since the start; the plant covers the
/// elapsed time however long the cycle took. Lockstep mode (tests, `pamctl rt --lockstep`): every
/// read after the first advances exactly one control period, whatever t says, so the run is
/// the offline simulation's sample for sample.

#include <memory>
#include <vector>

#include "pamctl/hw/hardware.hpp"
#include "pamctl/loop/sensing.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl::hw {

struct SimHardwareOptions {
  bool lockstep = false;
};

class SimHardware : public HardwareInterface {
 public:
  /// `plant` and `cfg` must outlive the backend. Throws std::invalid_argument on sensor settings
  /// out of range (SimulatedSensors).
  SimHardware(const Plant& plant, const SimulationConfig& cfg, SimHardwareOptions opt = {});
  ~SimHardware() override;
  SimHardware(const SimHardware&) = delete;
  SimHardware& operator=(const SimHardware&) = delete;

  bool ground_truth(Measurement& truth, std::span<double> plant_internals) const noexcept override;
  /// The plant's own side channel (Plant::set_safety), from the next read's integration on.
  bool set_safety(std::size_t j, SafeAction a) noexcept override { return plant_.set_safety(j, a); }
  [[nodiscard]] bool has_safety(SafeAction a) const noexcept override { return plant_.has_safety(a); }
  /// The command the plant holds now (what the last write delivered).
  [[nodiscard]] const Eigen::VectorXd& held_command() const noexcept { return u_; }
  /// Numerical trouble of the last failed read ("" when none).
  [[nodiscard]] const std::string& trouble() const noexcept { return trouble_; }
  [[nodiscard]] std::string_view last_error() const noexcept override { return trouble_; }

 protected:
  CallbackReturn on_configure(InterfaceSpec& spec) override;
  CallbackReturn on_activate() override;
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override;
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override;

 private:
  struct Integrator;
  const Plant& plant_;
  const SimulationConfig& cfg_;
  SimHardwareOptions opt_;
  std::size_t n_, np_;
  std::vector<double> x_, p_true_;
  Measurement truth_, reading_;
  Eigen::VectorXd u_;
  SimulatedSensors sensors_;
  std::unique_ptr<Integrator> integrator_;
  std::size_t reads_ = 0;
  double t_plant_ = 0.0;
  std::string trouble_;
};

}  // namespace pamctl::hw
