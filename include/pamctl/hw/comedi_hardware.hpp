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
///   on_error      the safe volts once more on every channel, whatever failed before (and the
///                 safety outputs as commanded)
///   destructor    the safe volts when still Active, then the devices are closed
///
/// Safety outputs (optional: hardware.comedi.vent_channels / equalise_channels): one digital
/// output per joint and action on a DO or DIO subdevice (src/hw/comedi_safety.cpp). configure
/// checks the subdevice and the lines, makes a DIO subdevice's lines outputs and writes hold (all
/// off); set_safety only latches the joint's bits (hold: both off, vent: the vent line on,
/// equalise: the equalise line on); every on_write sends the latched lines in one
/// comedi_dio_bitfield2 call after the D/A values (so they switch in the write of the sample the
/// safe state starts, and every later write, the safe-state ones included, repeats them);
/// activate writes hold again. Nothing turns them off at deactivate, on error or on close: the
/// lines stay as last commanded until the next configure / activate (or the card loses power).
/// Without the keys: hold only, no digital I/O at all (as before).
///
/// on_read / on_write / on_error / set_safety allocate nothing and throw nothing.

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

  /// Latches joint j's safety outputs for the next write (no I/O here). False when `a` has no
  /// line (no such key, or j out of range): the joint's lines are off then (hold).
  bool set_safety(std::size_t j, SafeAction a) noexcept override;
  /// Hold always; vent / equalise when vent_channels / equalise_channels are configured.
  [[nodiscard]] bool has_safety(SafeAction a) const noexcept override;
  /// The latched safety lines, bit i = line dio_base() + i energised (before dio_active_low
  /// inverts them on the wire); 0 without safety outputs.
  [[nodiscard]] std::uint32_t safety_bits() const noexcept { return dio_bits_; }
  [[nodiscard]] unsigned dio_base() const noexcept { return dio_base_; }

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
  bool configure_safety();
  bool find_dio_subdevice();
  bool check_safety_lines(const std::vector<int>& lines, const std::vector<int>& taken, const char* name, int nch);
  bool write_safe_volts() noexcept;
  bool write_safety() noexcept;
  void note(const char* what, unsigned channel) noexcept;
  void close_devices() noexcept;

  const Plant& model_;
  const LoopConfig& loop_;
  const ComediConfig& cfg_;
  std::unique_ptr<ComediLink> link_;
  ComediLink::Device ao_dev_ = ComediLink::kNoDevice, enc_dev_ = ComediLink::kNoDevice,
                     dio_dev_ = ComediLink::kNoDevice;
  unsigned ao_subd_ = 0, counter_subd_ = 0, dio_subd_ = 0, dio_base_ = 0, dio_first_ = 0;
  bool dio_is_io_ = false;                     // a DIO subdevice (its lines' direction configured), not a DO one
  std::uint32_t dio_mask_ = 0, dio_bits_ = 0;  // the safety lines (0: none), the latched ones
  std::vector<std::uint32_t> vent_bit_, equalise_bit_;  // per joint, relative to dio_base_ (0: none)
  std::vector<Output> out_;
  std::uint32_t counter_mask_ = 0;
  std::vector<std::uint32_t> last_raw_;
  std::vector<std::int64_t> count_;
  bool unwrap_started_ = false;
  std::string problem_, trouble_;
};

}  // namespace pamctl::hw
