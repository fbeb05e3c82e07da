#include <algorithm>
#include <cmath>

#include "sections.hpp"

namespace pamctl::io {

namespace {

// A list of channel numbers: integers in [0, 255], no channel twice.
std::vector<int> read_channels(ConfigSection& sec, const std::string& key, const std::vector<int>& def,
                               std::size_t size) {
  const std::vector<double> d(def.begin(), def.end());
  const std::vector<double> v = sec.vector(key, d, size, Range::closed(0.0, 255.0));
  std::vector<int> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] != std::floor(v[i]))
      sec.fail(key, "entry " + std::to_string(i + 1) + ": expected a channel number, an integer in [0, 255] (got " +
                        number_text(v[i]) + ")");
    const int c = static_cast<int>(v[i]);
    if (std::find(out.begin(), out.end(), c) != out.end())
      sec.fail(key, "entry " + std::to_string(i + 1) + ": channel " + std::to_string(c) +
                        " is given twice (one channel per joint)");
    out.push_back(c);
  }
  return out;
}

// The safety valves' digital outputs: read (and recorded) only when the file names a line, so a
// section without them is read as before.
void read_safety_outputs(ConfigSection& sec, hw::ComediConfig& c, std::size_t n) {
  const char* dio_keys[] = {"dio_device", "dio_subdevice", "dio_active_low"};
  if (!sec.has("vent_channels") && !sec.has("equalise_channels")) {
    for (const char* k : dio_keys)
      if (sec.has(k)) sec.fail(k, "needs vent_channels or equalise_channels (the safety valves' digital outputs)");
    for (const char* k : dio_keys) sec.allow(k);
    sec.allow("vent_channels");
    sec.allow("equalise_channels");
    return;
  }
  if (sec.has("vent_channels"))
    c.vent_channels = read_channels(sec, "vent_channels", c.vent_channels, n);
  else
    sec.allow("vent_channels");
  if (sec.has("equalise_channels")) {
    c.equalise_channels = read_channels(sec, "equalise_channels", c.equalise_channels, n);
    for (std::size_t j = 0; j < c.equalise_channels.size(); ++j) {
      const auto v = std::find(c.vent_channels.begin(), c.vent_channels.end(), c.equalise_channels[j]);
      if (v != c.vent_channels.end())
        sec.fail("equalise_channels", "entry " + std::to_string(j + 1) + ": channel " +
                                          std::to_string(c.equalise_channels[j]) + " is also joint " +
                                          std::to_string(v - c.vent_channels.begin() + 1) +
                                          "'s vent channel (one safety valve per line)");
    }
  } else {
    sec.allow("equalise_channels");
  }
  c.dio_device = sec.text("dio_device", c.dio_node());
  if (c.dio_device.empty()) sec.fail("dio_device", "expected a device node such as /dev/comedi1 (got '')");
  c.dio_subdevice = static_cast<int>(sec.integer("dio_subdevice", c.dio_subdevice, -1, 255));
  c.dio_active_low = sec.boolean("dio_active_low", c.dio_active_low);
}

}  // namespace

void read_comedi(ConfigSection sec, hw::ComediConfig& c) {
  c.device = sec.text("device", c.device);
  if (c.device.empty()) sec.fail("device", "expected a device node such as /dev/comedi0 (got '')");
  c.ao_subdevice = static_cast<int>(sec.integer("ao_subdevice", c.ao_subdevice, -1, 255));
  c.ao_channels = read_channels(sec, "ao_channels", c.ao_channels, 0);
  const std::size_t n = c.ao_channels.size();
  c.ao_range = static_cast<int>(sec.integer("ao_range", c.ao_range, -1, 255));

  const std::vector<double> lim = sec.list("volt_limits", {c.volt_min, c.volt_max}, 2, Range::closed(0.0, 10.0));
  if (!(lim[0] < lim[1]))
    sec.fail("volt_limits",
             "expected [min, max] with min < max (got [" + number_text(lim[0]) + ", " + number_text(lim[1]) + "])");
  c.volt_min = lim[0];
  c.volt_max = lim[1];
  const Range in_limits = Range::closed(c.volt_min, c.volt_max);
  c.safe_volts = sec.number("safe_volts", c.safe_volts, in_limits);
  if (!in_limits.contains(c.safe_volts))  // the default 5 V outside narrowed limits
    sec.fail("safe_volts", "required: " + in_limits.describe() + " (volt_limits), the default " +
                               number_text(c.safe_volts) + " V is outside");

  c.encoder_device = sec.text("encoder_device", c.device);
  if (c.encoder_device.empty()) sec.fail("encoder_device", "expected a device node such as /dev/comedi1 (got '')");
  c.counter_subdevice = static_cast<int>(sec.integer("counter_subdevice", c.counter_subdevice, -1, 255));
  std::vector<int> counters(n);
  for (std::size_t j = 0; j < n; ++j) counters[j] = static_cast<int>(j);
  if (c.counter_channels.size() == n) counters = c.counter_channels;
  c.counter_channels = read_channels(sec, "counter_channels", counters, n);
  c.counts_per_rev = sec.integer("counts_per_rev", c.counts_per_rev, 1, 1L << 30);

  std::vector<double> sign(n, 1.0);
  if (c.sign.size() == n) sign.assign(c.sign.begin(), c.sign.end());
  sign = sec.vector("sign", sign, n, Range::closed(-1.0, 1.0));
  c.sign.clear();
  for (std::size_t j = 0; j < n; ++j) {
    if (sign[j] != 1.0 && sign[j] != -1.0)
      sec.fail("sign", "entry " + std::to_string(j + 1) + ": expected 1 or -1 (got " + number_text(sign[j]) + ")");
    c.sign.push_back(static_cast<int>(sign[j]));
  }
  std::vector<double> offset(n, 0.0);
  if (c.zero_offset.size() == n) offset = c.zero_offset;
  c.zero_offset = sec.vector("zero_offset", offset, n, Range::closed(-1.0e3, 1.0e3));
  c.counter_bits = static_cast<int>(sec.integer("counter_bits", c.counter_bits, 2, 32));
  read_safety_outputs(sec, c, n);
  sec.finish();
}

}  // namespace pamctl::io
