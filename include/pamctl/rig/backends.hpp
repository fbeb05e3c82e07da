#pragma once
/// @file backends.hpp
/// The hardware backends `pamctl rt --hardware NAME` can run on: one row per backend in
/// src/rig/backends.cpp (its name, whether this build has it, whether it runs in lockstep, and
/// how it is built from the scenario and the scenario's plant). Adding a backend: its
/// HardwareInterface (include/pamctl/hw/<name>_hardware.hpp, src/hw/<name>_hardware.cpp), a row
/// here, and, when it has settings, a `hardware.<name>:` section (hw/hardware_config.hpp,
/// src/io/hardware_section.cpp) — tests/hw/test_recipe_backend.cpp does the first step for a toy.

#include <memory>
#include <span>
#include <string>

#include "pamctl/hw/hardware.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::rig {

struct RtRunOptions;

struct Backend {
  const char* name;          ///< --hardware NAME
  bool (*built)() noexcept;  ///< whether this pamctl has it
  const char* missing;       ///< why not, when !built() (the error message's middle)
  bool lockstep;             ///< runs with --lockstep (simulated time)
  /// Builds it for the scenario's plant (which outlives it), configured or not (run_rt_loop
  /// configures an Unconfigured one).
  std::unique_ptr<hw::HardwareInterface> (*make)(const Scenario& s, const Plant& plant, const RtRunOptions& opt);
};

/// Every backend, in the order the messages list them.
[[nodiscard]] std::span<const Backend> hardware_backends() noexcept;

/// The backends `--hardware` accepts, and whether each is built.
[[nodiscard]] bool hardware_backend_known(const std::string& name) noexcept;
[[nodiscard]] bool hardware_backend_built(const std::string& name) noexcept;

/// The backend `name` for a run with or without --lockstep; throws InputError for an unknown
/// or unbuilt backend, or --lockstep with one that cannot.
const Backend& checked_backend(const std::string& name, bool lockstep);

}  // namespace pamctl::rig
