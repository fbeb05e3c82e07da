// The comedilib link (comedi_link.hpp): each method is one comedilib call. Built only when
// pkg-config finds comedilib (CMakeLists.txt defines PAMCTL_HAVE_COMEDI then).
#include <comedilib.h>

#include <vector>

#include "pamctl/hw/comedi_link.hpp"

namespace pamctl::hw {

namespace {

class ComedilibLink final : public ComediLink {
 public:
  ComedilibLink() {
    // comedilib prints every failed call to stderr by default (COMEDILIB_LOGLEVEL 1); the
    // backend reports them itself, and the cycle must do no I/O.
    comedi_loglevel(0);
  }
  ~ComedilibLink() override {
    for (Device d = 0; d < static_cast<Device>(devices_.size()); ++d) close(d);
  }
  ComedilibLink(const ComedilibLink&) = delete;
  ComedilibLink& operator=(const ComedilibLink&) = delete;

  Device open(const std::string& node) override {
    comedi_t* it = comedi_open(node.c_str());
    if (it == nullptr) return kNoDevice;
    devices_.push_back(it);
    return static_cast<Device>(devices_.size() - 1);
  }
  void close(Device dev) noexcept override {
    if (comedi_t* it = get(dev)) {
      comedi_close(it);
      devices_[static_cast<std::size_t>(dev)] = nullptr;
    }
  }
  int find_subdevice_by_type(Device dev, ComediSubdeviceType type, unsigned start) override {
    comedi_t* it = get(dev);
    if (it == nullptr) return -1;
    const int t = type == ComediSubdeviceType::AnalogOutput    ? COMEDI_SUBD_AO
                  : type == ComediSubdeviceType::Counter       ? COMEDI_SUBD_COUNTER
                  : type == ComediSubdeviceType::DigitalOutput ? COMEDI_SUBD_DO
                                                               : COMEDI_SUBD_DIO;
    return comedi_find_subdevice_by_type(it, t, start);
  }
  int n_channels(Device dev, unsigned subdevice) override {
    comedi_t* it = get(dev);
    return it ? comedi_get_n_channels(it, subdevice) : -1;
  }
  std::uint32_t maxdata(Device dev, unsigned subdevice, unsigned channel) override {
    comedi_t* it = get(dev);
    return it ? comedi_get_maxdata(it, subdevice, channel) : 0u;
  }
  int n_ranges(Device dev, unsigned subdevice, unsigned channel) override {
    comedi_t* it = get(dev);
    return it ? comedi_get_n_ranges(it, subdevice, channel) : -1;
  }
  bool range(Device dev, unsigned subdevice, unsigned channel, unsigned range, ComediRange& out) override {
    comedi_t* it = get(dev);
    const comedi_range* r = it ? comedi_get_range(it, subdevice, channel, range) : nullptr;
    if (r == nullptr) return false;
    out.min = r->min;
    out.max = r->max;
    out.unit = r->unit == UNIT_volt ? ComediUnit::Volt
               : r->unit == UNIT_mA ? ComediUnit::MilliAmpere
                                    : ComediUnit::None;
    return true;
  }
  bool data_write(Device dev, unsigned subdevice, unsigned channel, unsigned range,
                  std::uint32_t raw) noexcept override {
    comedi_t* it = get(dev);
    return it && comedi_data_write(it, subdevice, channel, range, AREF_GROUND, raw) >= 0;
  }
  bool data_read(Device dev, unsigned subdevice, unsigned channel, unsigned range,
                 std::uint32_t& raw) noexcept override {
    comedi_t* it = get(dev);
    lsampl_t v = 0;
    if (!it || comedi_data_read(it, subdevice, channel, range, AREF_GROUND, &v) < 0) return false;
    raw = v;
    return true;
  }
  bool dio_config_output(Device dev, unsigned subdevice, unsigned channel) override {
    comedi_t* it = get(dev);
    return it && comedi_dio_config(it, subdevice, channel, COMEDI_OUTPUT) >= 0;
  }
  bool dio_bitfield(Device dev, unsigned subdevice, std::uint32_t write_mask, std::uint32_t bits,
                    unsigned base_channel) noexcept override {
    comedi_t* it = get(dev);
    unsigned int b = bits;  // in: the bits to write; out: the lines read back (unused)
    return it && comedi_dio_bitfield2(it, subdevice, write_mask, &b, base_channel) >= 0;
  }
  const char* error() const noexcept override { return comedi_strerror(comedi_errno()); }

 private:
  comedi_t* get(Device dev) const noexcept {
    return dev >= 0 && static_cast<std::size_t>(dev) < devices_.size() ? devices_[static_cast<std::size_t>(dev)]
                                                                       : nullptr;
  }
  std::vector<comedi_t*> devices_;
};

}  // namespace

std::unique_ptr<ComediLink> make_comedilib_link() { return std::make_unique<ComedilibLink>(); }

}  // namespace pamctl::hw
