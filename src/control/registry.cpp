/// @file registry.cpp
/// The controller table: one row per type (registry.hpp). A new controller is one row here.

#include "pamctl/control/registry.hpp"

#include <stdexcept>

#include "pamctl/control/baselines.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/control/excitation.hpp"
#include "pamctl/control/fcmac_smc.hpp"
#include "pamctl/control/fsmc.hpp"
#include "pamctl/control/smc.hpp"
#include "pamctl/control/sta.hpp"
#include "pamctl/error.hpp"
#include "pamctl/text_hints.hpp"

namespace pamctl {

namespace {

// fsmc, sofsmc and asofsmc: one class, the mode set by each row's defaults.
FsmcConfig fsmc_static(std::string_view plant) { return fsmc_defaults(FsmcMode::Static, plant); }
FsmcConfig fsmc_self_organizing(std::string_view plant) { return fsmc_defaults(FsmcMode::SelfOrganizing, plant); }
FsmcConfig fsmc_adaptive(std::string_view plant) { return fsmc_defaults(FsmcMode::Adaptive, plant); }

std::vector<ControllerType> rows() {
  using T = ControllerType;
  return {
      T::of<SlidingModeController, SmcConfig>(
          "smc", {.summary = "classical sliding mode control: model-based equivalent term + switching (paper eq 7-19)",
                  .defaults = smc_defaults}),
      T::of<Eafsmc, EafsmcConfig>(
          "eafsmc", {.summary = "the paper's enhanced adaptive fuzzy SMC: F, B, H learnt online (eq 22-31; errata E3, "
                                "E4 and gap G1 of docs/paper.md)",
                     .defaults = eafsmc_defaults,
                     .warm_start = eafsmc_warm_start}),
      T::of<FuzzySlidingModeController, FsmcConfig>(
          "fsmc", {.summary = "fuzzy SMC with a fixed rule table (Chang's line; a reconstruction: docs/paper.md, "
                              "Comparators)",
                   .defaults = fsmc_static}),
      T::of<FuzzySlidingModeController, FsmcConfig>(
          "sofsmc", {.summary = "self-organising fuzzy SMC: the rule table learns (a reconstruction: docs/paper.md, "
                                "Comparators)",
                     .defaults = fsmc_self_organizing}),
      T::of<FuzzySlidingModeController, FsmcConfig>(
          "asofsmc",
          {.summary = "adaptive self-organising FSMC: table, learning rate and weighting adapt (a reconstruction)",
           .defaults = fsmc_adaptive}),
      T::of<FcmacSmc, FcmacSmcConfig>("fcmac-smc",
                                      {.summary = "fuzzy-CMAC + SMC hybrid (Shi & Shen's comparator; a reconstruction: "
                                                  "docs/paper.md, Comparators)",
                                       .defaults = fcmac_smc_defaults}),
      T::of<PidController, PidConfig>(
          "pid", {.summary = "PID with conditional-integration anti-windup (baseline)", .defaults = pid_defaults}),
      T::of<ComputedTorqueController, CtcConfig>(
          "ctc",
          {.summary = "computed-torque control with the SMC's estimated model (baseline)", .defaults = ctc_defaults}),
      T::of<SuperTwistingController, StaConfig>(
          "sta", {.summary = "super-twisting (second-order) sliding mode with the SMC's model term; not in the paper",
                  .defaults = sta_defaults}),
      T::of<ExcitationSource, ExcitationConfig>(
          "excitation",
          {.summary = "open-loop excitation for identification: multisine / chirp / steps, safe angle band (volts)",
           .defaults = excitation_defaults,
           .tracks = false}),
  };
}

/// The table: the rows above, then any register_controller_type added.
std::vector<ControllerType>& table() {
  static std::vector<ControllerType> t = rows();
  return t;
}

std::vector<std::string>& names() {
  static std::vector<std::string> n = [] {
    std::vector<std::string> out;
    for (const auto& r : table()) out.push_back(r.name);
    return out;
  }();
  return n;
}

}  // namespace

const std::vector<ControllerType>& controller_registry() { return table(); }

const std::vector<std::string>& controller_types() { return names(); }

void register_controller_type(ControllerType row) {
  for (const auto& r : table())
    if (r.name == row.name) throw std::invalid_argument("controller type '" + row.name + "' is registered already");
  names().push_back(row.name);
  table().push_back(std::move(row));
}

void unregister_controller_type(std::string_view name) {
  auto& t = table();
  for (auto it = t.begin(); it != t.end(); ++it)
    if (it->name == name) {
      t.erase(it);
      break;
    }
  auto& n = names();
  for (auto it = n.begin(); it != n.end(); ++it)
    if (*it == name) {
      n.erase(it);
      break;
    }
}

std::string controller_type_list() {
  std::string list;
  for (const auto& t : controller_types()) list += (list.empty() ? "" : ", ") + t;
  return list;
}

const ControllerType& controller_type(std::string_view name) {
  for (const auto& r : controller_registry())
    if (r.name == name) return r;
  throw InputError("unknown controller '" + std::string(name) + "' (available: " + controller_type_list() + ")" +
                   value_hint(std::string(name), controller_types()));
}

std::vector<std::string> tracking_controller_types() {
  std::vector<std::string> out;
  for (const auto& r : controller_registry())
    if (r.tracks) out.push_back(r.name);
  return out;
}

ControllerConfig default_controller_config(std::string_view type, std::string_view plant, std::size_t n) {
  const ControllerType& row = controller_type(type);
  ControllerConfig c;
  c.type = row.name;
  c.params = row.defaults(plant);
  // On the rig: k_tau = 1.2 V/(N m), a ≈ 30 Hz torque loop (docs/rig-volts.md "Controllers in volts").
  if (plant == "pam-rig") c.drive_config.torque_gain = Eigen::Vector2d(1.2, 1.2);
  JointBroadcast b(n);  // the defaults are written for two joints
  row.visit(b, c.params);
  visit_params(b, c.drive_config);
  return c;
}

std::unique_ptr<Controller> make_controller(const ControllerConfig& c) {
  return controller_type(c.type).make(c.params);
}

std::unique_ptr<Controller> make_rig_controller(const ControllerConfig& c, const PamRigConfig& rig) {
  PamDriveConfig d = c.drive_config;
  d.mode = c.drive == "volts" ? DriveMode::Volts : c.drive == "observer" ? DriveMode::Observer : DriveMode::Inverse;
  if (!controller_type(c.type).tracks) {  // excitation: volts around the valve centre, never the torque inverse
    if (c.drive == "inverse" || c.drive == "observer")
      throw InputError("controller type excitation outputs valve volts: controller.drive must be auto or volts");
    if ((d.volt_gain.array() != 1.0).any())
      throw InputError("controller type excitation outputs valve volts: controller.volt_gain must be 1");
    d.mode = DriveMode::Volts;
  }
  return std::make_unique<PamDrive>(make_controller(c), d, rig);
}

std::vector<ParamRow> controller_parameters(std::string_view type, std::string_view plant) {
  const ControllerType& row = controller_type(type);
  std::any p = row.defaults(plant);
  ParamTable t;
  row.visit(t, p);
  return t.rows();
}

}  // namespace pamctl
