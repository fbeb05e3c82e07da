// A test plug-in built as if for another toolchain: its entry points are PAMCTL_PLUGIN's, but the
// descriptor says another pamctl version, the other std::string ABI and another sizeof(std::string).
// The loader must refuse it naming each field (tests/control/test_plugin.cpp, tests/cli/test_cli_plugin.cpp).
#include "pamctl/control/plugin.hpp"

namespace {
constexpr pamctl::PluginDescriptor mismatched() {
  pamctl::PluginDescriptor d = pamctl::plugin_descriptor();
  pamctl::plugin_detail::copy_text(d.pamctl_version, "0.0.9");
  d.cxx11_abi = d.cxx11_abi == 1 ? 0 : 1;
  d.sizes[0] = 8;  // std::string of the old ABI
  return d;
}
}  // namespace

extern "C" __attribute__((visibility("default"))) const pamctl::PluginDescriptor* pamctl_plugin_descriptor(
    void) noexcept {
  static constexpr pamctl::PluginDescriptor kDescriptor = mismatched();
  return &kDescriptor;
}
extern "C" __attribute__((visibility("default"))) void pamctl_plugin_rows(std::vector<pamctl::ControllerType>* rows) {
  rows->clear();  // never called: the descriptor is refused first
}
