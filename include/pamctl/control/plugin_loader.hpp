#pragma once
/// @file plugin_loader.hpp
/// The host side of plug-in laws (plugin.hpp, docs/own-law-cpp.md): loads a shared library,
/// checks its ABI descriptor against this pamctl's and adds its rows to the controller table
/// (registry.hpp). What `--plugin FILE` and a scenario's `plugins:` list call.
///
/// The library is opened with dlopen(RTLD_NOW | RTLD_LOCAL): every symbol it needs is resolved at
/// once (a missing one is dlopen's error, named), from the executable that loads it (which
/// exports pamctl's symbols, CMake ENABLE_EXPORTS); its own symbols stay out of the global
/// scope, so two plug-ins may hold functions of the same name. The handle stays open for the
/// process: the rows' factories and the laws' code live in it.
///
/// Loading is done once per file (the same file again, by any path to it, is a no-op), under a
/// lock. The controller table itself is not thread-safe (registry.hpp): load plug-ins at start
/// (the command line, then the scenario before any worker thread starts), not while runs look
/// types up.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pamctl/control/plugin_abi.hpp"

namespace pamctl {

/// A loaded plug-in: the file (canonical) and the controller types it added.
struct LoadedPlugin {
  std::filesystem::path file;
  std::vector<std::string> controllers;
};

/// Loads `file` and registers its rows; `origin` says where it was asked for ("--plugin", "x.yaml:
/// key 'plugins'") in messages. Throws InputError naming the file when it does not exist, cannot
/// be loaded (dlerror()), has no PAMCTL_PLUGIN entry point, was built for another pamctl or
/// toolchain (every differing descriptor field, both values), or names a controller type that is
/// taken (by a built-in or by another plug-in, both named); nothing is registered then.
const LoadedPlugin& load_plugin(const std::filesystem::path& file, std::string_view origin = "--plugin");
/// Turns loading off (false) or back on for this process. A reader of untrusted scenario files
/// (the fuzz targets) turns it off, so that no `plugins:` path reaches dlopen, which runs a
/// library's initialisers before its entry point can be checked; load_plugin then throws
/// InputError naming the file.
void allow_plugin_loading(bool allowed) noexcept;
/// load_plugin for each file, in order.
void load_plugins(const std::vector<std::string>& files, std::string_view origin = "--plugin");

/// The plug-ins loaded so far, in load order.
[[nodiscard]] std::vector<LoadedPlugin> loaded_plugins();
/// The file of the plug-in that registered controller type `name`; empty for a built-in.
[[nodiscard]] std::filesystem::path plugin_of(std::string_view name);

/// This pamctl's descriptor (plugin_descriptor() as the library was compiled).
[[nodiscard]] PluginDescriptor host_plugin_descriptor() noexcept;
/// "field: the plug-in has X, this pamctl Y" for every field where `plugin` differs from `host`
/// (empty when they agree).
[[nodiscard]] std::vector<std::string> plugin_mismatches(const PluginDescriptor& host, const PluginDescriptor& plugin);

/// Removes the rows of every loaded plug-in from the controller table and forgets them (the
/// libraries stay mapped): for tests that must leave the table as they found it.
void unregister_plugins();

}  // namespace pamctl
