#pragma once
/// @file registry.hpp
/// Every controller type, one row each (src/control/registry.cpp), the way fuzzylite's
/// factories register by name. A row says what the type is called, what it does in one line,
/// which plants it runs on, its defaults per plant type, its parameter declaration (params.hpp)
/// and its factory. The scenario reader, `pamctl controllers`, `compare --controllers` and the
/// tests that go over every controller all read this table; nothing else lists the types.
///
/// Adding a controller: its header and source (the law, its Config, `visit_params`, the
/// defaults) and one row in src/control/registry.cpp (docs/architecture.md "Adding a
/// controller").

#include <any>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/params.hpp"

namespace pamctl {

/// A scenario's controller section: the type, its parameters (the row's Config struct) and,
/// on the PAM rig, how its output becomes valve volts.
struct ControllerConfig {
  std::string type;  ///< a registry row's name
  std::any params;   ///< the row's Config (SmcConfig, EafsmcConfig, ...)
  /// PAM rig only (pam_drive.hpp): "auto" = inverse (the actuator inverse, which needs
  /// sensors.pressure); "volts" reads the controller's output as volts around 5 V; "observer"
  /// is the inverse on pressures estimated from the sent volts and the angles (no pressure sensors).
  std::string drive = "auto";
  PamDriveConfig drive_config;

  /// The parameters as the row's Config type; throws std::bad_any_cast for another type.
  template <class Config>
  [[nodiscard]] Config& get() {
    return std::any_cast<Config&>(params);
  }
  template <class Config>
  [[nodiscard]] const Config& get() const {
    return std::any_cast<const Config&>(params);
  }
};

struct ControllerType {
  std::string name;     ///< controller.type in a scenario
  std::string summary;  ///< one line for `pamctl controllers`
  /// Uses an estimated two-link model (its equivalent control): two-link and PAM-rig plants only.
  bool needs_two_link_model = false;
  /// The Config with this plant type's defaults ("two-link", "serial", "pam-rig"), for two joints.
  std::any (*defaults)(std::string_view plant) = nullptr;
  /// Visits the Config's parameters (params.hpp).
  void (*visit)(ParamVisitor& v, std::any& params) = nullptr;
  /// Builds the controller; throws std::invalid_argument (ParamError naming a key) when the
  /// values do not fit together.
  std::unique_ptr<Controller> (*make)(const std::any& params) = nullptr;
  /// A feedback law that tracks the reference. false for an open-loop source (excitation): the
  /// studies that compare tracking (noise robustness) skip it, and on the PAM rig its output is
  /// valve volts, never the torque inverse.
  bool tracks = true;
  /// `controller.warm_start: DIR`: initialises the Config's adaptive state from the fuzzy-system
  /// files of an earlier run (throws InputError naming the file); null = the type has none.
  void (*warm_start)(std::any& params, const std::filesystem::path& dir) = nullptr;
};

/// Every row, in the order `pamctl controllers` lists them.
[[nodiscard]] const std::vector<ControllerType>& controller_registry();
/// The names of every row (controller.type, compare --controllers).
[[nodiscard]] const std::vector<std::string>& controller_types();
/// The row of a type; throws InputError naming the allowed types.
[[nodiscard]] const ControllerType& controller_type(std::string_view name);
/// "smc, eafsmc, ..." for messages.
[[nodiscard]] std::string controller_type_list();

/// A type's defaults on a plant type, sized for n joints (joint 1's values repeated).
[[nodiscard]] ControllerConfig default_controller_config(std::string_view type, std::string_view plant, std::size_t n);

/// The bare (torque-level) controller of a config.
[[nodiscard]] std::unique_ptr<Controller> make_controller(const ControllerConfig& c);

/// On the PAM rig: the controller wrapped in its PamDrive, which turns its output into valve
/// volts (c.drive "volts"; "auto" and "inverse" use the actuator inverse; "observer" the inverse on
/// estimated pressures).
[[nodiscard]] std::unique_ptr<Controller> make_rig_controller(const ControllerConfig& c, const PamRigConfig& rig);

/// The names of the rows that track (ControllerType::tracks), in registry order.
[[nodiscard]] std::vector<std::string> tracking_controller_types();

/// Every parameter of a type with its defaults on a plant type (for `pamctl controllers TYPE`).
[[nodiscard]] std::vector<ParamRow> controller_parameters(std::string_view type, std::string_view plant = "two-link");

}  // namespace pamctl
