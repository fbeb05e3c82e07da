#pragma once
/// @file comedi_hardware.hpp
/// The `comedi` backend: the PAM rig's proportional valves on a D/A card's analog outputs
/// (PCI-1720: 4 channels, 12 bits, 0..10 V) and its joint encoders on a counter subdevice (the
/// same or another card), through comedilib (comedi_link.hpp). docs/rig-comedi.md: setting up a
/// rig, the hardware.comedi keys (comedi_config.hpp), what the tests cover.
///
/// Interfaces: "jointN/position" [rad] states (no velocity: the loop's VelocityEstimator makes
/// one; no pressures), "jointN/valve" [V] commands, safe command safe_volts (5 V) on each.
///
///   on_configure  opens the device(s), finds / checks the subdevices, the channel counts, each
///                 AO channel's 0..10 V range and maxdata, the counters' width, and the joint
///                 count against the plant (valve plants only), then centres the valves
///   on_activate   centres the valves again and restarts the encoder unwrapping
///   on_write      clamp to volt_limits → raw = round((v − min)/(max − min)·maxdata) (half away
///                 from zero: 5 V on a 12-bit 0..10 V range → 2048), clamped to [0, maxdata];
///                 every channel is written even when one fails; a failure → ReturnType::Error
///   on_read       raw count (masked to counter_bits) → unwrapped count (the first reading
///                 after activate as a counter_bits two's-complement value, then the shortest
///                 step modulo 2^counter_bits) → angle = zero_offset + sign·2π·count/counts_per_rev
///   on_error      the safe volts once more on every channel, whatever failed before
///   destructor    the safe volts when still Active, then the devices are closed
///
/// on_read / on_write / on_error allocate nothing and throw nothing.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pamctl/hw/comedi_config.hpp"
#include "pamctl/hw/comedi_link.hpp"
#include "pamctl/hw/hardware.hpp"
#include "pamctl/loop/loop_config.hpp"
#include "pamctl/model/plant.hpp"

namespace pamctl::hw {

/// Whether this build has the comedilib backend.
[[nodiscard]] bool comedi_built() noexcept;

/// The backend on the card(s) the config names, for the scenario's plant, configured (so the
/// devices are open and checked and the valves centred): run_rt_loop() takes it from Inactive.
/// Throws InputError when the backend is not built, or with problem()'s message when the
/// configuration does not fit the card or the plant.
std::unique_ptr<HardwareInterface> make_comedi_hardware(const Plant& model, const LoopConfig& loop,
                                                        const ComediConfig& cfg);

class ComediHardware : public HardwareInterface {
 public:
  /// `model`, `loop` and `cfg` must outlive the backend. Opens nothing yet (configure does).
  ComediHardware(const Plant& model, const LoopConfig& loop, const ComediConfig& cfg, std::unique_ptr<ComediLink> link);
  ~ComediHardware() override;
  ComediHardware(const ComediHardware&) = delete;
  ComediHardware& operator=(const ComediHardware&) = delete;

  /// Why the last configure / activate failed ("" when none), naming the hardware.comedi key.
  [[nodiscard]] const std::string& problem() const noexcept { return problem_; }
  /// The last failed read / write in the cycle ("" when none): which call, channel, and the
  /// link's error text. Filled without allocating (truncated to its reserved capacity).
  [[nodiscard]] const std::string& trouble() const noexcept { return trouble_; }

  /// Per-joint scaling found at configure (tests, diagnostics).
  struct Output {
    unsigned channel = 0, range = 0;
    double min = 0.0, max = 0.0;  ///< the range's volts
    std::uint32_t maxdata = 0;
  };
  [[nodiscard]] const std::vector<Output>& outputs() const noexcept { return out_; }
  /// The raw D/A code for `volts` on joint j's channel (clamp, scale, round, clamp).
  [[nodiscard]] std::uint32_t volts_to_raw(std::size_t j, double volts) const noexcept;

 protected:
  CallbackReturn on_configure(InterfaceSpec& spec) override;
  CallbackReturn on_activate() override;
  CallbackReturn on_error() noexcept override;
  ReturnType on_read(double t, double period, std::span<double> states) noexcept override;
  ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override;

 private:
  CallbackReturn refuse(const std::string& why);
  bool configure_outputs();
  bool configure_output(std::size_t j, int nch);
  bool configure_counters();
  bool write_safe_volts() noexcept;
  void note(const char* what, unsigned channel) noexcept;
  void close_devices() noexcept;

  const Plant& model_;
  const LoopConfig& loop_;
  const ComediConfig& cfg_;
  std::unique_ptr<ComediLink> link_;
  ComediLink::Device ao_dev_ = ComediLink::kNoDevice, enc_dev_ = ComediLink::kNoDevice;
  unsigned ao_subd_ = 0, counter_subd_ = 0;
  std::vector<Output> out_;
  std::uint32_t counter_mask_ = 0;
  std::vector<std::uint32_t> last_raw_;
  std::vector<std::int64_t> count_;
  bool unwrap_started_ = false;
  std::string problem_, trouble_;
};

}  // namespace pamctl::hw
