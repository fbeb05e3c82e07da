#include "pamctl/hw/comedi_hardware.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "pamctl/error.hpp"
#include "pamctl/params.hpp"

namespace pamctl::hw {

bool comedi_built() noexcept {
#ifdef PAMCTL_HAVE_COMEDI
  return true;
#else
  return false;
#endif
}

#ifndef PAMCTL_HAVE_COMEDI
std::unique_ptr<ComediLink> make_comedilib_link() { return nullptr; }
#endif

std::unique_ptr<HardwareInterface> make_comedi_hardware(const Plant& model, const LoopConfig& loop,
                                                        const ComediConfig& cfg) {
  if (!comedi_built())
    throw InputError(
        "--hardware comedi: this build has no comedi backend (comedilib was not found when it was configured: "
        "install libcomedi-dev and re-run cmake)");
  auto hw = std::make_unique<ComediHardware>(model, loop, cfg, make_comedilib_link());
  if (hw->configure() != CallbackReturn::Success) throw InputError("--hardware comedi: " + hw->problem());
  return hw;
}

namespace {

constexpr const char* kKey = "hardware.comedi.";

std::string key(const char* k) { return std::string(kKey) + k; }

std::string volts_text(double v) { return number_text(v) + " V"; }

// Signed value of a `bits`-wide two's-complement count held in the low bits of v.
std::int64_t signed_count(std::uint32_t v, std::uint32_t mask) noexcept {
  const std::uint64_t modulus = static_cast<std::uint64_t>(mask) + 1;
  const std::uint64_t u = v & mask;
  return u >= modulus / 2 ? static_cast<std::int64_t>(u) - static_cast<std::int64_t>(modulus)
                          : static_cast<std::int64_t>(u);
}

}  // namespace

ComediHardware::ComediHardware(const Plant& model, const LoopConfig& loop, const ComediConfig& cfg,
                               std::unique_ptr<ComediLink> link)
    : model_(model), loop_(loop), cfg_(cfg), link_(std::move(link)) {
  trouble_.reserve(256);
}

ComediHardware::~ComediHardware() {
  if (lifecycle() == Lifecycle::Active) (void)write_safe_command(0.0);
  close_devices();
}

void ComediHardware::close_devices() noexcept {
  if (!link_) return;
  if (dio_dev_ != ComediLink::kNoDevice && dio_dev_ != ao_dev_ && dio_dev_ != enc_dev_) link_->close(dio_dev_);
  if (enc_dev_ != ComediLink::kNoDevice && enc_dev_ != ao_dev_) link_->close(enc_dev_);
  if (ao_dev_ != ComediLink::kNoDevice) link_->close(ao_dev_);
  dio_dev_ = enc_dev_ = ao_dev_ = ComediLink::kNoDevice;
}

CallbackReturn ComediHardware::refuse(const std::string& why) {
  problem_ = why;
  close_devices();
  return CallbackReturn::Failure;
}

std::uint32_t ComediHardware::volts_to_raw(std::size_t j, double volts) const noexcept {
  const Output& o = out_[j];
  const double v = std::isfinite(volts) ? std::clamp(volts, cfg_.volt_min, cfg_.volt_max) : cfg_.safe_volts;
  const double code = std::round((v - o.min) / (o.max - o.min) * static_cast<double>(o.maxdata));
  return static_cast<std::uint32_t>(std::clamp(code, 0.0, static_cast<double>(o.maxdata)));
}

bool ComediHardware::configure_outputs() {
  ComediLink& L = *link_;
  ao_dev_ = L.open(cfg_.device);
  if (ao_dev_ == ComediLink::kNoDevice) {
    problem_ = key("device") + ": cannot open '" + cfg_.device + "': " + L.error() +
               " (is the driver loaded, e.g. modprobe adv_pci1720, and may this user open the node? "
               "docs/rig-comedi.md)";
    return false;
  }
  if (cfg_.ao_subdevice < 0) {
    const int s = L.find_subdevice_by_type(ao_dev_, ComediSubdeviceType::AnalogOutput, 0);
    if (s < 0) {
      problem_ = key("ao_subdevice") + ": '" + cfg_.device + "' has no analog-output subdevice";
      return false;
    }
    ao_subd_ = static_cast<unsigned>(s);
  } else {
    ao_subd_ = static_cast<unsigned>(cfg_.ao_subdevice);
    if (L.find_subdevice_by_type(ao_dev_, ComediSubdeviceType::AnalogOutput, ao_subd_) != cfg_.ao_subdevice) {
      problem_ = key("ao_subdevice") + ": subdevice " + std::to_string(cfg_.ao_subdevice) + " of '" + cfg_.device +
                 "' is not an analog-output subdevice";
      return false;
    }
  }
  const int nch = L.n_channels(ao_dev_, ao_subd_);
  if (nch < 0) {
    problem_ = key("ao_subdevice") + ": channel count of subdevice " + std::to_string(ao_subd_) + ": " + L.error();
    return false;
  }
  out_.clear();
  for (std::size_t j = 0; j < cfg_.ao_channels.size(); ++j)
    if (!configure_output(j, nch)) return false;
  return true;
}

// Joint j's analog output (channel, maxdata, range) into out_; false with problem_ set.
bool ComediHardware::configure_output(std::size_t j, int nch) {
  ComediLink& L = *link_;
  const int ch = cfg_.ao_channels[j];
  const std::string joint = "joint " + std::to_string(j + 1);
  if (ch >= nch) {
    problem_ = key("ao_channels") + ": " + joint + " on channel " + std::to_string(ch) + ", but analog-output " +
               "subdevice " + std::to_string(ao_subd_) + " of '" + cfg_.device + "' has " + std::to_string(nch) +
               " channel" + (nch == 1 ? "" : "s") + " (0.." + std::to_string(nch - 1) + ")";
    return false;
  }
  Output o;
  o.channel = static_cast<unsigned>(ch);
  o.maxdata = L.maxdata(ao_dev_, ao_subd_, o.channel);
  if (o.maxdata == 0) {
    problem_ = key("ao_channels") + ": maxdata of channel " + std::to_string(ch) + ": " + L.error();
    return false;
  }
  const int nr = L.n_ranges(ao_dev_, ao_subd_, o.channel);
  if (nr <= 0) {
    problem_ = key("ao_range") + ": range count of channel " + std::to_string(ch) + ": " + L.error();
    return false;
  }
  std::vector<ComediRange> ranges(static_cast<std::size_t>(nr));
  std::string listed;
  for (int r = 0; r < nr; ++r) {
    if (!L.range(ao_dev_, ao_subd_, o.channel, static_cast<unsigned>(r), ranges[static_cast<std::size_t>(r)])) {
      problem_ =
          key("ao_range") + ": range " + std::to_string(r) + " of channel " + std::to_string(ch) + ": " + L.error();
      return false;
    }
    const ComediRange& g = ranges[static_cast<std::size_t>(r)];
    listed += (r ? ", " : "") + std::to_string(r) + ": [" + number_text(g.min) + ", " + number_text(g.max) + "]" +
              (g.unit == ComediUnit::Volt          ? " V"
               : g.unit == ComediUnit::MilliAmpere ? " mA"
                                                   : "");
  }
  int pick = cfg_.ao_range;
  if (pick < 0) {
    for (int r = 0; r < nr && pick < 0; ++r) {
      const ComediRange& g = ranges[static_cast<std::size_t>(r)];
      if (g.unit == ComediUnit::Volt && std::abs(g.min) < 1e-6 && std::abs(g.max - 10.0) < 1e-6) pick = r;
    }
    if (pick < 0) {
      problem_ = key("ao_range") + ": channel " + std::to_string(ch) + " (" + joint +
                 ") has no 0..10 V range (its ranges: " + listed +
                 "); the valves take 0..10 V: check the card's jumpers / driver options, or name a range "
                 "that holds volt_limits";
      return false;
    }
  } else if (pick >= nr) {
    problem_ = key("ao_range") + ": range " + std::to_string(pick) + ", but channel " + std::to_string(ch) + " has " +
               std::to_string(nr) + " (" + listed + ")";
    return false;
  }
  const ComediRange& g = ranges[static_cast<std::size_t>(pick)];
  if (g.unit != ComediUnit::Volt || !(g.max > g.min) || g.min > cfg_.volt_min + 1e-9 || g.max < cfg_.volt_max - 1e-9) {
    problem_ = key("ao_range") + ": range " + std::to_string(pick) + " of channel " + std::to_string(ch) + " is [" +
               number_text(g.min) + ", " + number_text(g.max) + "]" + (g.unit == ComediUnit::Volt ? " V" : "") +
               ", which does not hold volt_limits [" + volts_text(cfg_.volt_min) + ", " + volts_text(cfg_.volt_max) +
               "] (its ranges: " + listed + ")";
    return false;
  }
  o.range = static_cast<unsigned>(pick);
  o.min = g.min;
  o.max = g.max;
  out_.push_back(o);
  return true;
}

bool ComediHardware::configure_counters() {
  ComediLink& L = *link_;
  if (cfg_.encoder_device == cfg_.device) {
    enc_dev_ = ao_dev_;
  } else {
    enc_dev_ = L.open(cfg_.encoder_device);
    if (enc_dev_ == ComediLink::kNoDevice) {
      problem_ = key("encoder_device") + ": cannot open '" + cfg_.encoder_device + "': " + L.error();
      return false;
    }
  }
  if (cfg_.counter_subdevice < 0) {
    const int s = L.find_subdevice_by_type(enc_dev_, ComediSubdeviceType::Counter, 0);
    if (s < 0) {
      problem_ = key("counter_subdevice") + ": '" + cfg_.encoder_device +
                 "' has no counter subdevice (the PCI-1720 has none: set encoder_device to the counter card's "
                 "node)";
      return false;
    }
    counter_subd_ = static_cast<unsigned>(s);
  } else {
    counter_subd_ = static_cast<unsigned>(cfg_.counter_subdevice);
    if (L.find_subdevice_by_type(enc_dev_, ComediSubdeviceType::Counter, counter_subd_) != cfg_.counter_subdevice) {
      problem_ = key("counter_subdevice") + ": subdevice " + std::to_string(cfg_.counter_subdevice) + " of '" +
                 cfg_.encoder_device + "' is not a counter subdevice";
      return false;
    }
  }
  const int nch = L.n_channels(enc_dev_, counter_subd_);
  if (nch < 0) {
    problem_ =
        key("counter_subdevice") + ": channel count of subdevice " + std::to_string(counter_subd_) + ": " + L.error();
    return false;
  }
  counter_mask_ = cfg_.counter_bits >= 32 ? 0xFFFFFFFFu : (std::uint32_t{1} << cfg_.counter_bits) - 1u;
  for (std::size_t j = 0; j < cfg_.counter_channels.size(); ++j) {
    const int ch = cfg_.counter_channels[j];
    if (ch >= nch) {
      problem_ = key("counter_channels") + ": joint " + std::to_string(j + 1) + " on channel " + std::to_string(ch) +
                 ", but counter subdevice " + std::to_string(counter_subd_) + " of '" + cfg_.encoder_device + "' has " +
                 std::to_string(nch) + " channel" + (nch == 1 ? "" : "s");
      return false;
    }
    const std::uint32_t md = L.maxdata(enc_dev_, counter_subd_, static_cast<unsigned>(ch));
    if (md == 0) {
      problem_ = key("counter_channels") + ": maxdata of counter channel " + std::to_string(ch) + ": " + L.error();
      return false;
    }
    if (md < counter_mask_) {
      problem_ = key("counter_bits") + ": " + std::to_string(cfg_.counter_bits) + " bits, but counter channel " +
                 std::to_string(ch) + " counts to " + std::to_string(md) + " only (set counter_bits to its width)";
      return false;
    }
  }
  return true;
}

CallbackReturn ComediHardware::on_configure(InterfaceSpec& spec) {
  problem_.clear();
  const std::size_t n = model_.dof();
  if (model_.input_name() != "u")
    return refuse(
        "the comedi backend drives proportional valves (plant type pam-rig, inputs 'u' [V]); this "
        "plant's inputs are '" +
        model_.input_name() + "' (torques): use --hardware sim or udp");
  if (model_.input_size() != n)
    return refuse("the comedi backend drives one valve per joint; the plant has " + std::to_string(n) + " joints and " +
                  std::to_string(model_.input_size()) + " inputs");
  if (loop_.sensors.pressure)
    return refuse(
        "sensors.pressure: the comedi backend reads no pressure sensors (encoders and valves only); set "
        "sensors.pressure: false");
  if (cfg_.ao_channels.size() != n)
    return refuse(key("ao_channels") + ": " + std::to_string(cfg_.ao_channels.size()) + " channel" +
                  (cfg_.ao_channels.size() == 1 ? "" : "s") + " for a plant with " + std::to_string(n) +
                  " joints (one valve channel per joint)");
  if (cfg_.counter_channels.size() != n || cfg_.sign.size() != n || cfg_.zero_offset.size() != n)
    return refuse(key("counter_channels") + ": " + std::to_string(cfg_.counter_channels.size()) +
                  " encoder channels (sign, zero_offset: " + std::to_string(cfg_.sign.size()) + ", " +
                  std::to_string(cfg_.zero_offset.size()) + ") for a plant with " + std::to_string(n) + " joints");
  if (!(cfg_.volt_min <= cfg_.safe_volts && cfg_.safe_volts <= cfg_.volt_max) || !(cfg_.volt_min < cfg_.volt_max))
    return refuse(key("safe_volts") + ": " + volts_text(cfg_.safe_volts) + " is outside volt_limits");
  if (cfg_.counts_per_rev <= 0 || cfg_.counter_bits < 2 || cfg_.counter_bits > 32)
    return refuse(key("counts_per_rev") + " / counter_bits out of range");
  if (!link_) return refuse("no comedi link (this build has no comedilib)");
  if (!configure_outputs() || !configure_counters() || !configure_safety()) {
    close_devices();
    return CallbackReturn::Failure;
  }
  last_raw_.assign(n, 0);
  count_.assign(n, 0);
  unwrap_started_ = false;
  for (std::size_t j = 0; j < n; ++j) spec.states.push_back({joint_interface(j, "position"), "rad"});
  for (std::size_t j = 0; j < n; ++j) {
    spec.commands.push_back({joint_interface(j, "valve"), "V"});
    spec.safe_command.push_back(cfg_.safe_volts);
  }
  // The card holds whatever it was last given (0 V is a valve fully open one way): centre now.
  if (!write_safe_volts()) {
    problem_ = key("ao_channels") + ": writing the safe " + volts_text(cfg_.safe_volts) + " failed: " + trouble_;
    close_devices();
    return CallbackReturn::Failure;
  }
  // The safety valves closed (hold): whatever a previous run left them at.
  if (dio_mask_ != 0 && !write_safety()) {
    note("digital-output write", dio_first_);
    problem_ = key(cfg_.vent_channels.empty() ? "equalise_channels" : "vent_channels") +
               ": writing the safety outputs (hold: all off) failed: " + trouble_;
    close_devices();
    return CallbackReturn::Failure;
  }
  return CallbackReturn::Success;
}

CallbackReturn ComediHardware::on_activate() {
  unwrap_started_ = false;
  std::fill(count_.begin(), count_.end(), 0);
  if (!write_safe_volts()) {
    problem_ = "activate: writing the safe " + volts_text(cfg_.safe_volts) + " failed: " + trouble_;
    return CallbackReturn::Failure;
  }
  dio_bits_ = 0;  // a new run starts with the safety valves closed (hold)
  if (dio_mask_ != 0 && !write_safety()) {
    note("digital-output write", dio_first_);
    problem_ = "activate: writing the safety outputs (hold: all off) failed: " + trouble_;
    return CallbackReturn::Failure;
  }
  return CallbackReturn::Success;
}

CallbackReturn ComediHardware::on_error() noexcept {
  // report_error() has already tried the safe command through on_write; try each channel once
  // more (a transient failure, or one channel failing must not leave the others driven), and
  // the safety outputs as they were last commanded (a vent stays a vent).
  const bool volts = write_safe_volts();
  const bool lines = dio_mask_ == 0 || write_safety();
  if (volts && !lines) note("safe-state digital-output write", dio_first_);
  return volts && lines ? CallbackReturn::Success : CallbackReturn::Error;
}

bool ComediHardware::write_safe_volts() noexcept {
  bool ok = true;
  for (std::size_t j = 0; j < out_.size(); ++j) {
    const Output& o = out_[j];
    if (!link_->data_write(ao_dev_, ao_subd_, o.channel, o.range, volts_to_raw(j, cfg_.safe_volts))) {
      if (ok) note("safe-state write", o.channel);
      ok = false;
    }
  }
  return ok;
}

void ComediHardware::note(const char* what, unsigned channel) noexcept {
  // Into the reserved capacity: no allocation.
  char buf[256];
  const char* err = link_ ? link_->error() : "";
  const int len = std::snprintf(buf, sizeof buf, "%s on channel %u failed: %s", what, channel, err ? err : "");
  trouble_.assign(buf, std::min<std::size_t>(len > 0 ? static_cast<std::size_t>(len) : 0,
                                             std::min(sizeof buf - 1, trouble_.capacity())));
}

ReturnType ComediHardware::on_write(double /*t*/, double /*period*/, std::span<const double> commands) noexcept {
  bool ok = true;
  const std::size_t n = std::min(commands.size(), out_.size());
  for (std::size_t j = 0; j < n; ++j) {
    const Output& o = out_[j];
    if (!std::isfinite(commands[j])) {  // the loop stops such a command first; never send it
      if (ok) note("non-finite command (safe volts written)", o.channel);
      ok = false;
    }
    if (!link_->data_write(ao_dev_, ao_subd_, o.channel, o.range, volts_to_raw(j, commands[j]))) {
      if (ok) note("analog-output write", o.channel);
      ok = false;
    }
  }
  // The safety lines as latched by set_safety, after the D/A values (also when one failed).
  if (dio_mask_ != 0 && !write_safety()) {
    if (ok) note("digital-output write", dio_first_);
    ok = false;
  }
  return ok ? ReturnType::Ok : ReturnType::Error;
}

ReturnType ComediHardware::on_read(double /*t*/, double /*period*/, std::span<double> states) noexcept {
  const std::size_t n = count_.size();
  constexpr double two_pi = 2.0 * std::numbers::pi;
  for (std::size_t j = 0; j < n; ++j) {
    const auto ch = static_cast<unsigned>(cfg_.counter_channels[j]);
    std::uint32_t raw = 0;
    if (!link_->data_read(enc_dev_, counter_subd_, ch, 0, raw)) {
      note("counter read", ch);
      return ReturnType::Error;
    }
    raw &= counter_mask_;
    if (!unwrap_started_)
      count_[j] = signed_count(raw, counter_mask_);
    else
      count_[j] += signed_count(raw - last_raw_[j], counter_mask_);  // the shortest step modulo 2^bits
    last_raw_[j] = raw;
    states[j] = cfg_.zero_offset[j] + static_cast<double>(cfg_.sign[j]) * two_pi * static_cast<double>(count_[j]) /
                                          static_cast<double>(cfg_.counts_per_rev);
  }
  unwrap_started_ = true;
  return ReturnType::Ok;
}

}  // namespace pamctl::hw
