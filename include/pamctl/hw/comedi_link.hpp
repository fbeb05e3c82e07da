#pragma once
/// @file comedi_link.hpp
/// The seam between the `comedi` backend (comedi_hardware.hpp) and comedilib: exactly the
/// comedilib calls the backend makes, behind an abstract class, so the backend runs against a
/// test double (tests/hw/test_comedi.cpp: FakeComediLink, a modelled PCI-1720, a counter card
/// and a digital I/O card) as well as against a card. Nothing here includes comedilib.h.
///
/// ComedilibLink (src/hw/comedi/comedilib_link.cpp) is the real one, built only when
/// pkg-config finds comedilib (comedi_built()). Each call maps onto one comedilib function:
///
///   open / close                comedi_open / comedi_close
///   find_subdevice_by_type      comedi_find_subdevice_by_type (AO: COMEDI_SUBD_AO, counter: COMEDI_SUBD_COUNTER,
///                               digital output: COMEDI_SUBD_DO, digital I/O: COMEDI_SUBD_DIO)
///   n_channels                  comedi_get_n_channels
///   maxdata                     comedi_get_maxdata
///   n_ranges / range            comedi_get_n_ranges / comedi_get_range
///   data_write / data_read      comedi_data_write / comedi_data_read (aref AREF_GROUND)
///   dio_config_output           comedi_dio_config(…, COMEDI_OUTPUT) (a DIO subdevice's line)
///   dio_bitfield                comedi_dio_bitfield2 (the lines base..base+31 under a write mask)
///   error                       comedi_strerror(comedi_errno())
///   (constructor)               comedi_loglevel(0): failed calls are reported by the backend,
///                               not printed by comedilib (the cycle does no I/O)
///
/// data_write, data_read, dio_bitfield and error are called in the real-time cycle: they allocate nothing
/// and throw nothing. The configure-time calls may allocate.

#include <cstdint>
#include <memory>
#include <string>

namespace pamctl::hw {

enum class ComediSubdeviceType { AnalogOutput, Counter, DigitalOutput, DigitalIO };

/// comedi_range's unit (UNIT_volt, UNIT_mA, UNIT_none).
enum class ComediUnit { Volt, MilliAmpere, None };

struct ComediRange {
  double min = 0.0, max = 0.0;
  ComediUnit unit = ComediUnit::None;
};

class ComediLink {
 public:
  /// An open device; kNoDevice when opening failed.
  using Device = int;
  static constexpr Device kNoDevice = -1;

  virtual ~ComediLink() = default;

  /// Opens the device node ("/dev/comedi0"); kNoDevice on failure (error() says why).
  virtual Device open(const std::string& node) = 0;
  /// Closes a device open() returned. Idempotent per device.
  virtual void close(Device dev) noexcept = 0;
  /// The first subdevice of `type` with index ≥ start; -1 when there is none.
  virtual int find_subdevice_by_type(Device dev, ComediSubdeviceType type, unsigned start) = 0;
  /// The subdevice's channel count; -1 on error.
  virtual int n_channels(Device dev, unsigned subdevice) = 0;
  /// The channel's largest raw value (4095 for 12 bits); 0 on error.
  virtual std::uint32_t maxdata(Device dev, unsigned subdevice, unsigned channel) = 0;
  /// The channel's range count; -1 on error.
  virtual int n_ranges(Device dev, unsigned subdevice, unsigned channel) = 0;
  /// Range `range` of the channel into `out`; false on error.
  virtual bool range(Device dev, unsigned subdevice, unsigned channel, unsigned range, ComediRange& out) = 0;
  /// Writes one raw sample; false on error.
  virtual bool data_write(Device dev, unsigned subdevice, unsigned channel, unsigned range,
                          std::uint32_t raw) noexcept = 0;
  /// Reads one raw sample (a counter's count); false on error.
  virtual bool data_read(Device dev, unsigned subdevice, unsigned channel, unsigned range,
                         std::uint32_t& raw) noexcept = 0;
  /// Makes line `channel` of a digital-I/O subdevice an output; false on error. (On an 8255 the
  /// direction is per port and setting it clears the port's outputs: write the lines after.)
  virtual bool dio_config_output(Device dev, unsigned subdevice, unsigned channel) = 0;
  /// Writes the lines base_channel + i for every bit i of write_mask to bit i of `bits`, all in
  /// one call; false on error.
  virtual bool dio_bitfield(Device dev, unsigned subdevice, std::uint32_t write_mask, std::uint32_t bits,
                            unsigned base_channel) noexcept = 0;
  /// What the last failed call reported (static text: the cycle may keep the pointer).
  [[nodiscard]] virtual const char* error() const noexcept = 0;
};

/// The comedilib link; nullptr when this build has no comedilib (comedi_built() is false).
[[nodiscard]] std::unique_ptr<ComediLink> make_comedilib_link();

}  // namespace pamctl::hw
