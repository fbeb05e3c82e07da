// The comedi backend's safety outputs (comedi_hardware.hpp, "Safety outputs"): the joints'
// safety (dump) valves on digital output lines, hardware.comedi.vent_channels /
// equalise_channels. Configured and checked here; written once per on_write
// (comedi_hardware.cpp) in one comedi_dio_bitfield2 call.
#include <algorithm>
#include <string>
#include <vector>

#include "pamctl/hw/comedi_hardware.hpp"

namespace pamctl::hw {

namespace {

std::string key(const char* k) { return std::string("hardware.comedi.") + k; }

// One comedi_dio_bitfield2 call writes 32 lines from a base channel.
constexpr int kLinesPerWrite = 32;

}  // namespace

bool ComediHardware::has_safety(SafeAction a) const noexcept {
  switch (a) {
    case SafeAction::Vent:
      return !cfg_.vent_channels.empty();
    case SafeAction::Equalise:
      return !cfg_.equalise_channels.empty();
    case SafeAction::Hold:
      break;
  }
  return true;
}

bool ComediHardware::set_safety(std::size_t j, SafeAction a) noexcept {
  if (j >= vent_bit_.size()) return a == SafeAction::Hold;
  const std::uint32_t want = a == SafeAction::Vent ? vent_bit_[j] : a == SafeAction::Equalise ? equalise_bit_[j] : 0u;
  dio_bits_ = (dio_bits_ & ~(vent_bit_[j] | equalise_bit_[j])) | want;
  return a == SafeAction::Hold || want != 0;
}

bool ComediHardware::write_safety() noexcept {
  const std::uint32_t wire = cfg_.dio_active_low ? (~dio_bits_ & dio_mask_) : dio_bits_;
  return link_->dio_bitfield(dio_dev_, dio_subd_, dio_mask_, wire, dio_base_);
}

// dio_subd_ and dio_is_io_ from dio_subdevice (-1: the first DO or DIO subdevice); false with problem_ set.
bool ComediHardware::find_dio_subdevice() {
  ComediLink& L = *link_;
  const std::string& node = cfg_.dio_node();
  if (cfg_.dio_subdevice < 0) {
    const int d_o = L.find_subdevice_by_type(dio_dev_, ComediSubdeviceType::DigitalOutput, 0);
    const int dio = L.find_subdevice_by_type(dio_dev_, ComediSubdeviceType::DigitalIO, 0);
    if (d_o < 0 && dio < 0) {
      problem_ = key("dio_subdevice") + ": '" + node +
                 "' has no digital-output or digital-I/O subdevice for the safety valves (the PCI-1720 has none: "
                 "set dio_device to the digital I/O card's node)";
      return false;
    }
    dio_is_io_ = d_o < 0 || (dio >= 0 && dio < d_o);
    dio_subd_ = static_cast<unsigned>(dio_is_io_ ? dio : d_o);
    return true;
  }
  dio_subd_ = static_cast<unsigned>(cfg_.dio_subdevice);
  if (L.find_subdevice_by_type(dio_dev_, ComediSubdeviceType::DigitalOutput, dio_subd_) == cfg_.dio_subdevice) {
    dio_is_io_ = false;
  } else if (L.find_subdevice_by_type(dio_dev_, ComediSubdeviceType::DigitalIO, dio_subd_) == cfg_.dio_subdevice) {
    dio_is_io_ = true;
  } else {
    problem_ = key("dio_subdevice") + ": subdevice " + std::to_string(cfg_.dio_subdevice) + " of '" + node +
               "' is not a digital-output or digital-I/O subdevice";
    return false;
  }
  return true;
}

// One list's lines: one per joint, on the subdevice (nch lines), none used twice nor in `taken`.
bool ComediHardware::check_safety_lines(const std::vector<int>& lines, const std::vector<int>& taken, const char* name,
                                        int nch) {
  const std::size_t n = model_.dof();
  if (lines.empty()) return true;
  if (lines.size() != n) {
    problem_ = key(name) + ": " + std::to_string(lines.size()) + " line" + (lines.size() == 1 ? "" : "s") +
               " for a plant with " + std::to_string(n) + " joints (one digital output per joint, or none)";
    return false;
  }
  std::vector<int> seen(taken);
  for (std::size_t j = 0; j < n; ++j) {
    const int ch = lines[j];
    if (ch < 0 || ch >= nch) {
      problem_ = key(name) + ": joint " + std::to_string(j + 1) + " on channel " + std::to_string(ch) +
                 ", but digital subdevice " + std::to_string(dio_subd_) + " of '" + cfg_.dio_node() + "' has " +
                 std::to_string(nch) + " channel" + (nch == 1 ? "" : "s") + " (0.." + std::to_string(nch - 1) + ")";
      return false;
    }
    if (std::find(seen.begin(), seen.end(), ch) != seen.end()) {
      problem_ = key(name) + ": joint " + std::to_string(j + 1) + " on channel " + std::to_string(ch) +
                 ", which is already in use (one safety valve per line: vent_channels and equalise_channels "
                 "must not share a channel)";
      return false;
    }
    seen.push_back(ch);
  }
  return true;
}

bool ComediHardware::configure_safety() {
  const std::size_t n = model_.dof();
  dio_mask_ = dio_bits_ = 0;
  vent_bit_.assign(n, 0u);
  equalise_bit_.assign(n, 0u);
  if (!cfg_.has_safety_outputs()) return true;
  ComediLink& L = *link_;
  const std::string& node = cfg_.dio_node();
  if (node == cfg_.device) {
    dio_dev_ = ao_dev_;
  } else if (node == cfg_.encoder_device) {
    dio_dev_ = enc_dev_;
  } else {
    dio_dev_ = L.open(node);
    if (dio_dev_ == ComediLink::kNoDevice) {
      problem_ = key("dio_device") + ": cannot open '" + node + "': " + L.error();
      return false;
    }
  }
  if (!find_dio_subdevice()) return false;
  const int nch = L.n_channels(dio_dev_, dio_subd_);
  if (nch < 0) {
    problem_ = key("dio_subdevice") + ": channel count of subdevice " + std::to_string(dio_subd_) + ": " + L.error();
    return false;
  }
  if (!check_safety_lines(cfg_.vent_channels, {}, "vent_channels", nch) ||
      !check_safety_lines(cfg_.equalise_channels, cfg_.vent_channels, "equalise_channels", nch))
    return false;
  std::vector<int> all(cfg_.vent_channels);
  all.insert(all.end(), cfg_.equalise_channels.begin(), cfg_.equalise_channels.end());
  const int lo = *std::min_element(all.begin(), all.end()), hi = *std::max_element(all.begin(), all.end());
  const int base = lo / kLinesPerWrite * kLinesPerWrite;
  if (hi - base >= kLinesPerWrite) {
    const bool in_vent =
        std::find(cfg_.vent_channels.begin(), cfg_.vent_channels.end(), hi) != cfg_.vent_channels.end();
    problem_ = key(in_vent ? "vent_channels" : "equalise_channels") + ": the safety lines span channels " +
               std::to_string(lo) + ".." + std::to_string(hi) +
               ", but one write covers 32 lines from a multiple of 32 (here " + std::to_string(base) + ".." +
               std::to_string(base + kLinesPerWrite - 1) + ")";
    return false;
  }
  dio_base_ = static_cast<unsigned>(base);
  dio_first_ = static_cast<unsigned>(lo);
  for (std::size_t j = 0; j < n; ++j) {
    if (!cfg_.vent_channels.empty()) vent_bit_[j] = std::uint32_t{1} << (cfg_.vent_channels[j] - base);
    if (!cfg_.equalise_channels.empty()) equalise_bit_[j] = std::uint32_t{1} << (cfg_.equalise_channels[j] - base);
    dio_mask_ |= vent_bit_[j] | equalise_bit_[j];
  }
  // A DIO subdevice's lines are inputs until configured (on an 8255 per port, and configuring
  // clears the port's outputs: on_configure writes hold right after).
  if (dio_is_io_)
    for (const int ch : all)
      if (!L.dio_config_output(dio_dev_, dio_subd_, static_cast<unsigned>(ch))) {
        problem_ = key("dio_subdevice") + ": making channel " + std::to_string(ch) + " of subdevice " +
                   std::to_string(dio_subd_) + " an output failed: " + L.error();
        return false;
      }
  return true;
}

}  // namespace pamctl::hw
