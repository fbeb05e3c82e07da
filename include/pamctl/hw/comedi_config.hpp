#pragma once
/// @file comedi_config.hpp
/// The scenario's `hardware.comedi` section: which comedi devices, subdevices and channels the
/// `comedi` backend (comedi_hardware.hpp) drives, and how it scales them. docs/rig-comedi.md
/// documents every key.
///
///   hardware:
///     comedi:
///       device: /dev/comedi0        # the D/A card (PCI-1720, driver adv_pci1720)
///       ao_subdevice: -1            # -1: the first analog-output subdevice
///       ao_channels: [0, 1]         # joint j's valve on this AO channel (one per joint)
///       ao_range: -1                # -1: the channel's 0..10 V range, found at configure
///       volt_limits: [0, 10]        # every command is clamped into these [V]
///       safe_volts: 5               # valves centred: the safe state [V]
///       encoder_device: /dev/comedi0   # default: the same node as `device`
///       counter_subdevice: -1       # -1: the first counter subdevice
///       counter_channels: [0, 1]    # joint j's encoder on this counter channel
///       counts_per_rev: 14400       # counts per joint revolution, as the counter counts them
///       sign: [1, 1]                # +1 or -1 per joint: counting direction → joint angle direction
///       zero_offset: [0, 0]         # the joint angle at count 0 [rad]
///       counter_bits: 32            # counter width: readings wrap modulo 2^bits and are unwrapped
///       vent_channels: [0, 1]       # optional: joint j's vent (dump) valve on this digital output
///       equalise_channels: [2, 3]   # optional: joint j's equalise valve on this digital output
///       dio_device: /dev/comedi0    # default: the same node as `device` (only with the channels)
///       dio_subdevice: -1           # -1: the first digital-output or digital-I/O subdevice
///       dio_active_low: false       # true: a line at 0 energises its valve (SSR racks that sink)
///
/// The per-joint lists all have the joint count's length (that of ao_channels); the defaults of
/// the other lists follow it. Without vent_channels and equalise_channels the backend has no
/// safety outputs (hold only, as before); with them, the safety (dump) valves are assumed
/// normally closed: output off = closed = hold, on = venting / equalising (docs/realtime.md).

#include <cstddef>
#include <string>
#include <vector>

namespace pamctl::hw {

struct ComediConfig {
  std::string device = "/dev/comedi0";  ///< device node of the analog-output card
  int ao_subdevice = -1;                ///< -1: find by type (COMEDI_SUBD_AO)
  std::vector<int> ao_channels{0, 1};   ///< one AO channel per joint (valve j)
  int ao_range = -1;                    ///< range index; -1: the 0..10 V range, found at configure
  double volt_min = 0.0;                ///< commands are clamped to [volt_min, volt_max] [V]
  double volt_max = 10.0;
  double safe_volts = 5.0;                      ///< the valves' centre: the safe command [V]
  std::string encoder_device = "/dev/comedi0";  ///< device node of the encoder counters
  int counter_subdevice = -1;                   ///< -1: find by type (COMEDI_SUBD_COUNTER)
  std::vector<int> counter_channels{0, 1};      ///< one counter channel per joint
  long counts_per_rev = 14400;                  ///< counts per joint revolution
  std::vector<int> sign{1, 1};                  ///< +1 / -1 per joint
  std::vector<double> zero_offset{0.0, 0.0};    ///< joint angle at count 0 [rad]
  int counter_bits = 32;                        ///< counter width for the wrap-around unwrapping (2..32)
  // The joints' safety valves (optional: both lists empty = no safety outputs, hold only).
  std::vector<int> vent_channels;      ///< one digital output per joint: its vent valve (empty: none)
  std::vector<int> equalise_channels;  ///< one digital output per joint: its equalise valve (empty: none)
  std::string dio_device;              ///< device node of the digital outputs ("": `device`)
  int dio_subdevice = -1;              ///< -1: find by type (COMEDI_SUBD_DO or COMEDI_SUBD_DIO)
  bool dio_active_low = false;         ///< a line at 0 energises its valve

  [[nodiscard]] bool has_safety_outputs() const noexcept {
    return !vent_channels.empty() || !equalise_channels.empty();
  }
  /// The node the digital outputs are on.
  [[nodiscard]] const std::string& dio_node() const noexcept { return dio_device.empty() ? device : dio_device; }

  [[nodiscard]] std::size_t joints() const noexcept { return ao_channels.size(); }
};

}  // namespace pamctl::hw
