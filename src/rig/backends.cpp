#include "pamctl/rig/backends.hpp"

#include <cmath>
#include <vector>

#include "pamctl/error.hpp"
#include "pamctl/hw/comedi_hardware.hpp"
#include "pamctl/hw/sim_hardware.hpp"
#include "pamctl/hw/udp_hardware.hpp"
#include "pamctl/rig/rt_run.hpp"

namespace pamctl::rig {

namespace {

bool always() noexcept { return true; }

std::unique_ptr<hw::HardwareInterface> make_sim(const Scenario& s, const Plant& plant, const RtRunOptions& opt) {
  hw::SimHardwareOptions so;
  so.lockstep = opt.lockstep;
  return std::make_unique<hw::SimHardware>(plant, s.simulation, so);
}

std::unique_ptr<hw::HardwareInterface> make_udp(const Scenario& s, const Plant& plant, const RtRunOptions& opt) {
  hw::UdpConfig u = s.hardware.udp;
  if (opt.port >= 0) u.port = opt.port;
  if (!opt.host.empty()) u.host = opt.host;
  hw::UdpHardwareOptions uo;
  uo.lockstep = opt.lockstep;
  uo.expected_cycles = static_cast<std::size_t>(std::llround(s.simulation.duration / s.simulation.period)) + 1;
  return std::make_unique<hw::UdpHardware>(plant, s.simulation, u, uo);
}

std::unique_ptr<hw::HardwareInterface> make_comedi(const Scenario& s, const Plant& plant, const RtRunOptions&) {
  return hw::make_comedi_hardware(plant, s.simulation, s.hardware.comedi);
}

// One row per backend.
constexpr Backend kBackends[] = {
    {"sim", always, "", true, make_sim},
    {"udp", always, "", true, make_udp},
    {"comedi", hw::comedi_built, "this pamctl was built without comedilib (install libcomedi-dev and rebuild)", false,
     make_comedi},
};

const Backend* find(const std::string& name) noexcept {
  for (const Backend& b : kBackends)
    if (name == b.name) return &b;
  return nullptr;
}

// "a, b or c" of the backends that pass `keep`.
template <class Keep>
std::string or_list(Keep keep) {
  std::vector<std::string> names;
  for (const Backend& b : kBackends)
    if (keep(b)) names.emplace_back(b.name);
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return text;
}

}  // namespace

std::span<const Backend> hardware_backends() noexcept { return kBackends; }

bool hardware_backend_known(const std::string& name) noexcept { return find(name) != nullptr; }

bool hardware_backend_built(const std::string& name) noexcept {
  const Backend* b = find(name);
  return b && b->built();
}

const Backend& checked_backend(const std::string& name, bool lockstep) {
  const Backend* b = find(name);
  if (!b) {
    std::string all;
    for (const Backend& k : kBackends) all += (all.empty() ? "" : ", ") + std::string(k.name);
    throw InputError("--hardware '" + name + "': allowed values are " + all);
  }
  if (!b->built())
    throw InputError("--hardware " + name + ": " + b->missing + "; use --hardware " +
                     or_list([](const Backend& k) { return k.built(); }));
  if (lockstep && !b->lockstep)
    throw InputError("--lockstep: only with --hardware " + or_list([](const Backend& k) { return k.lockstep; }));
  return *b;
}

}  // namespace pamctl::rig
