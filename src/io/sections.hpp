#pragma once
/// @file sections.hpp
/// The scenario file's section readers (private to src/io/): each reads one part of the
/// document into its typed struct through ConfigSection, which records the effective values.

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pamctl/io/config_reader.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::io {

Eigen::VectorXd to_eigen(const std::vector<double>& v);
std::vector<double> to_std(const Eigen::VectorXd& v);

void read_plant(ConfigSection sec, PlantConfig& p);
void read_reference(ConfigSection sec, ReferenceConfig& r, std::size_t n, const std::filesystem::path& base);
/// controller (forced empty) or controllers.<forced>: the type, its drive settings (rig) and its
/// declared parameters, starting from defaults.at(type); then the values are checked by building
/// the controller once, so a constructor's complaint names its key. `warm_start` (a folder,
/// relative to `base`) goes to the type's registry hook.
void read_controller(ConfigSection sec, ControllerConfig& c, std::size_t n,
                     const std::map<std::string, ControllerConfig>& defaults, const std::string& plant,
                     const std::filesystem::path& base, const std::string& forced = "");
void read_simulation(ConfigSection sec, SimulationConfig& s);
void read_sensors(ConfigSection sec, SensorConfig& c, bool rig);
void read_actuator(ConfigSection sec, ActuatorConfig& a, bool rig);
/// `supervisor`; its `safe_action` (the limit checks' safe action) only when the file has it.
void read_supervisor(ConfigSection sec, SupervisorConfig& v, SafeActionConfig& a, bool rig);
/// `fdi` (only when the file has it: fdi_section.cpp), with `fdi.safe_action` per component.
void read_fdi(ConfigSection& top, fdi::FdiConfig& f, SafeActionConfig& a, bool rig);
/// A safe action key: hold, vent or equalise (vent and equalise need plant type pam-rig).
SafeAction read_safe_action(ConfigSection& sec, const std::string& key, SafeAction def, bool rig);
/// `hardware` (only when the file has it: hardware_config.hpp).
void read_hardware(ConfigSection& top, hw::HardwareConfig& h);
void read_comedi(ConfigSection sec, hw::ComediConfig& c);
void read_faults(ConfigSection& top, std::vector<Fault>& faults, std::size_t n, bool rig, double duration);
/// metrics, and metrics.surface_lambda into SimulationConfig::surface_lambda (the log's λ).
void read_metrics(ConfigSection sec, MetricsConfig& m, const ConfigSection& sim, double duration,
                  Eigen::VectorXd& surface_lambda, std::size_t n);

}  // namespace pamctl::io
