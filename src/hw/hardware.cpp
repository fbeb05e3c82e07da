#include "pamctl/hw/hardware.hpp"

#include <algorithm>
#include <cmath>

namespace pamctl::hw {

const char* to_string(Lifecycle s) noexcept {
  switch (s) {
    case Lifecycle::Unconfigured:
      return "unconfigured";
    case Lifecycle::Inactive:
      return "inactive";
    case Lifecycle::Active:
      return "active";
    case Lifecycle::Error:
      return "error";
  }
  return "?";
}

std::string joint_interface(std::size_t j, std::string_view q) {
  return "joint" + std::to_string(j + 1) + "/" + std::string(q);
}

CallbackReturn HardwareInterface::configure() {
  if (state_ != Lifecycle::Unconfigured) return CallbackReturn::Error;
  InterfaceSpec spec;
  const CallbackReturn r = on_configure(spec);
  if (r != CallbackReturn::Success) return r;
  if (spec.safe_command.size() != spec.commands.size()) return CallbackReturn::Error;
  spec_ = std::move(spec);
  states_.assign(spec_.states.size(), std::nan(""));
  commands_ = spec_.safe_command;
  state_ = Lifecycle::Inactive;
  return CallbackReturn::Success;
}

CallbackReturn HardwareInterface::activate() {
  if (state_ != Lifecycle::Inactive) return CallbackReturn::Error;
  const CallbackReturn r = on_activate();
  if (r == CallbackReturn::Success) state_ = Lifecycle::Active;
  return r;
}

CallbackReturn HardwareInterface::deactivate() {
  if (state_ != Lifecycle::Active) return CallbackReturn::Error;
  const bool safe_ok = write_safe_command(last_t_) == ReturnType::Ok;
  const CallbackReturn r = on_deactivate();
  state_ = Lifecycle::Inactive;
  return safe_ok ? r : CallbackReturn::Error;
}

CallbackReturn HardwareInterface::report_error() noexcept {
  if (state_ != Lifecycle::Unconfigured) (void)write_safe_command(last_t_);
  const CallbackReturn r = on_error();
  state_ = Lifecycle::Error;
  return r;
}

ReturnType HardwareInterface::read(double t, double period) noexcept {
  if (state_ != Lifecycle::Active) return ReturnType::Error;
  last_t_ = t;
  return on_read(t, period, states_);
}

ReturnType HardwareInterface::write(double t, double period) noexcept {
  if (state_ != Lifecycle::Active) return ReturnType::Error;
  last_t_ = t;
  return on_write(t, period, commands_);
}

ReturnType HardwareInterface::write_safe_command(double t) noexcept {
  if (state_ == Lifecycle::Unconfigured) return ReturnType::Error;
  std::copy(spec_.safe_command.begin(), spec_.safe_command.end(), commands_.begin());
  return on_write(t, 0.0, commands_);
}

namespace {
std::size_t find(const std::vector<InterfaceInfo>& v, std::string_view name) noexcept {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i].name == name) return i;
  return HardwareInterface::npos;
}
}  // namespace

std::size_t HardwareInterface::state_index(std::string_view name) const noexcept { return find(spec_.states, name); }
std::size_t HardwareInterface::command_index(std::string_view name) const noexcept {
  return find(spec_.commands, name);
}

}  // namespace pamctl::hw
