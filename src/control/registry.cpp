/// @file registry.cpp
/// The controller table: one row per type (registry.hpp). A new controller is one row here.

#include "pamctl/control/registry.hpp"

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

template <class Config>
void visit_any(ParamVisitor& v, std::any& p) {
  visit_params(v, std::any_cast<Config&>(p));
}

template <class Config>
const Config& as(const std::any& p) {
  return std::any_cast<const Config&>(p);
}

using Ptr = std::unique_ptr<Controller>;

// fsmc, sofsmc and asofsmc: one class, the mode set by each row's defaults.
Ptr make_fsmc(const std::any& a) { return std::make_unique<FuzzySlidingModeController>(as<FsmcConfig>(a)); }

std::vector<ControllerType> rows() {
  return {
      {"smc", "classical sliding mode control: model-based equivalent term + switching (paper eq 7-19)", true,
       [](std::string_view p) -> std::any { return smc_defaults(p); }, visit_any<SmcConfig>,
       [](const std::any& a) -> Ptr {
         return std::make_unique<SlidingModeController>(as<SmcConfig>(a),
                                                        std::make_unique<TwoLinkArm>(as<SmcConfig>(a).estimate));
       }},
      {"eafsmc",
       "the paper's enhanced adaptive fuzzy SMC: F, B, H learnt online (eq 22-31; errata E3, E4 and gap G1 of "
       "docs/paper.md)",
       false, [](std::string_view p) -> std::any { return eafsmc_defaults(p); }, visit_any<EafsmcConfig>,
       [](const std::any& a) -> Ptr { return std::make_unique<Eafsmc>(as<EafsmcConfig>(a)); }, true,
       [](std::any& a, const std::filesystem::path& dir) { eafsmc_warm_start(std::any_cast<EafsmcConfig&>(a), dir); }},
      {"fsmc", "fuzzy SMC with a fixed rule table (Chang's line; a reconstruction: docs/paper.md, Comparators)", false,
       [](std::string_view p) -> std::any { return fsmc_defaults(FsmcMode::Static, p); }, visit_any<FsmcConfig>,
       make_fsmc},
      {"sofsmc", "self-organising fuzzy SMC: the rule table learns (a reconstruction: docs/paper.md, Comparators)",
       false, [](std::string_view p) -> std::any { return fsmc_defaults(FsmcMode::SelfOrganizing, p); },
       visit_any<FsmcConfig>, make_fsmc},
      {"asofsmc", "adaptive self-organising FSMC: table, learning rate and weighting adapt (a reconstruction)", false,
       [](std::string_view p) -> std::any { return fsmc_defaults(FsmcMode::Adaptive, p); }, visit_any<FsmcConfig>,
       make_fsmc},
      {"fcmac-smc", "fuzzy-CMAC + SMC hybrid (Shi & Shen's comparator; a reconstruction: docs/paper.md, Comparators)",
       false, [](std::string_view p) -> std::any { return fcmac_smc_defaults(p); }, visit_any<FcmacSmcConfig>,
       [](const std::any& a) -> Ptr { return std::make_unique<FcmacSmc>(as<FcmacSmcConfig>(a)); }},
      {"pid", "PID with conditional-integration anti-windup (baseline)", false,
       [](std::string_view p) -> std::any { return pid_defaults(p); }, visit_any<PidConfig>,
       [](const std::any& a) -> Ptr { return std::make_unique<PidController>(as<PidConfig>(a)); }},
      {"ctc", "computed-torque control with the SMC's estimated model (baseline)", true,
       [](std::string_view p) -> std::any { return ctc_defaults(p); }, visit_any<CtcConfig>,
       [](const std::any& a) -> Ptr {
         return std::make_unique<ComputedTorqueController>(as<CtcConfig>(a),
                                                           std::make_unique<TwoLinkArm>(as<CtcConfig>(a).estimate));
       }},
      {"sta", "super-twisting (second-order) sliding mode with the SMC's model term; not in the paper", true,
       [](std::string_view p) -> std::any { return sta_defaults(p); }, visit_any<StaConfig>,
       [](const std::any& a) -> Ptr {
         return std::make_unique<SuperTwistingController>(as<StaConfig>(a),
                                                          std::make_unique<TwoLinkArm>(as<StaConfig>(a).estimate));
       }},
      {"excitation", "open-loop excitation for identification: multisine / chirp / steps, safe angle band (volts)",
       false, [](std::string_view p) -> std::any { return excitation_defaults(p); }, visit_any<ExcitationConfig>,
       [](const std::any& a) -> Ptr { return std::make_unique<ExcitationSource>(as<ExcitationConfig>(a)); }, false},
  };
}

}  // namespace

const std::vector<ControllerType>& controller_registry() {
  static const std::vector<ControllerType> table = rows();
  return table;
}

const std::vector<std::string>& controller_types() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& r : controller_registry()) out.push_back(r.name);
    return out;
  }();
  return names;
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
