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
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/introspection.hpp"
#include "pamctl/control/pam_drive.hpp"
#include "pamctl/control/param_table.hpp"
#include "pamctl/model/rigid_arm.hpp"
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

/// A row as it is written (src/control/registry.cpp), with designated initialisers naming every
/// field: `ControllerType::of<Law, Config>("name", {.summary = "...", .defaults = law_defaults})`.
template <class Config>
struct ControllerRow {
  std::string summary;  ///< one line for `pamctl controllers`
  /// The Config with this plant type's defaults ("two-link", "serial", "pam-rig"), for two joints.
  Config (*defaults)(std::string_view plant) = nullptr;
  /// A feedback law that tracks the reference (false: an open-loop source, ControllerType::tracks).
  bool tracks = true;
  /// `controller.warm_start: DIR` (ControllerType::warm_start); null = the type has none.
  void (*warm_start)(Config& c, const std::filesystem::path& dir) = nullptr;
};

struct ControllerType {
  std::string name;     ///< controller.type in a scenario
  std::string summary;  ///< one line for `pamctl controllers`
  /// Uses an estimated two-link model (its equivalent control): two-link and PAM-rig plants only.
  bool needs_two_link_model = false;
  /// The Config with this plant type's defaults ("two-link", "serial", "pam-rig"), for two joints.
  std::function<std::any(std::string_view plant)> defaults;
  /// Visits the Config's parameters (params.hpp).
  std::function<void(ParamVisitor& v, std::any& params)> visit;
  /// Builds the controller; throws std::invalid_argument (ParamError naming a key) when the
  /// values do not fit together.
  std::function<std::unique_ptr<Controller>(const std::any& params)> make;
  /// A feedback law that tracks the reference. false for an open-loop source (excitation): the
  /// studies that compare tracking (noise robustness) skip it, and on the PAM rig its output is
  /// valve volts, never the torque inverse.
  bool tracks = true;
  /// `controller.warm_start: DIR`: initialises the Config's adaptive state from the fuzzy-system
  /// files of an earlier run (throws InputError naming the file); empty = the type has none.
  std::function<void(std::any& params, const std::filesystem::path& dir)> warm_start;

  /// The row of law `Law` with parameters `Config` (which has `visit_params(ParamVisitor&,
  /// Config&)`): the std::any of the scenario's section holds a Config. A Law constructed from
  /// (const Config&, std::unique_ptr<RigidArm>) gets a TwoLinkArm built from Config::estimate
  /// (its estimated model) and runs on the two-link plants only (needs_two_link_model); any
  /// other Law is constructed from the Config alone.
  template <class Law, class Config>
  [[nodiscard]] static ControllerType of(std::string name, ControllerRow<Config> row);
};

template <class Law, class Config>
ControllerType ControllerType::of(std::string name, ControllerRow<Config> row) {
  constexpr bool with_model = std::is_constructible_v<Law, const Config&, std::unique_ptr<RigidArm>>;
  ControllerType t;
  t.name = std::move(name);
  t.summary = std::move(row.summary);
  t.needs_two_link_model = with_model;
  t.defaults = [d = row.defaults](std::string_view plant) -> std::any { return d(plant); };
  t.visit = [](ParamVisitor& v, std::any& p) { visit_params(v, std::any_cast<Config&>(p)); };
  t.make = [](const std::any& p) -> std::unique_ptr<Controller> {
    const Config& c = std::any_cast<const Config&>(p);
    if constexpr (with_model)
      return std::make_unique<Law>(c, std::make_unique<TwoLinkArm>(c.estimate));
    else
      return std::make_unique<Law>(c);
  };
  t.tracks = row.tracks;
  if (row.warm_start)
    t.warm_start = [w = row.warm_start](std::any& p, const std::filesystem::path& dir) {
      w(std::any_cast<Config&>(p), dir);
    };
  return t;
}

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

/// Adds a row from outside the library (a plug-in, a test's toy law) at the end of the table;
/// throws std::invalid_argument when the name is taken. Not thread-safe: register at start-up,
/// before anything looks a type up (references into the table do not survive a registration).
void register_controller_type(ControllerType row);
/// Removes a row register_controller_type added (no effect for other names).
void unregister_controller_type(std::string_view name);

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
