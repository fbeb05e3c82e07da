/// @file plugin_loader.cpp
/// Loading plug-in laws: dlopen, the ABI check, the rows into the controller table
/// (control/plugin_loader.hpp).

#include "pamctl/control/plugin_loader.hpp"

#include <dlfcn.h>

#include <atomic>
#include <cstring>
#include <deque>
#include <mutex>
#include <set>
#include <system_error>

#include "pamctl/control/plugin.hpp"  // plugin_descriptor(), as this library is compiled
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"

namespace pamctl {

namespace {

std::atomic<bool>& loading_allowed() {
  static std::atomic<bool> allowed{true};
  return allowed;
}

using DescriptorFn = const PluginDescriptor* (*)() noexcept;
using RowsFn = void (*)(std::vector<ControllerType>*);

struct Plugins {
  std::mutex lock;
  std::deque<LoadedPlugin> loaded;  ///< a deque: load_plugin's references stay valid
};

Plugins& plugins() {
  static Plugins p;
  return p;
}

std::string quoted(const char* text, std::size_t n) { return "'" + std::string(text, strnlen(text, n)) + "'"; }

const char* const kRebuild =
    "; rebuild the plug-in against this pamctl (its installed package: cmake -DCMAKE_PREFIX_PATH=<prefix>, "
    "find_package(pamctl), target_link_libraries(... pamctl::plugin)) with the compiler and flags it was built with";

// The row as the table holds it: a constructor's exception other than InputError becomes one
// that names the plug-in and the law (the run's error, exit 2), never an internal error.
void guard_factory(ControllerType& row, const std::filesystem::path& file) {
  row.make = [inner = std::move(row.make), file, name = row.name](const std::any& p) -> std::unique_ptr<Controller> {
    try {
      return inner(p);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError("controller '" + name + "' (plug-in " + file.string() + "): " + e.what());
    } catch (...) {
      throw InputError("controller '" + name + "' (plug-in " + file.string() + "): its constructor threw");
    }
  };
}

// The rows of an opened library whose descriptor matched: checked whole before any is registered.
std::vector<ControllerType> rows_of(void* handle, const std::filesystem::path& file,
                                    const std::deque<LoadedPlugin>& loaded) {
  const auto rows_fn = reinterpret_cast<RowsFn>(dlsym(handle, PAMCTL_PLUGIN_ROWS_SYMBOL));
  if (rows_fn == nullptr)
    throw InputError(file.string() + ": not a pamctl plug-in: it has a descriptor but no " PAMCTL_PLUGIN_ROWS_SYMBOL
                                     "() entry point (PAMCTL_PLUGIN(rows...) defines both, plugin.hpp)");
  std::vector<ControllerType> rows;
  try {
    rows_fn(&rows);
  } catch (const std::exception& e) {
    throw InputError(file.string() + ": the plug-in's rows could not be built: " + e.what());
  }
  if (rows.empty()) throw InputError(file.string() + ": the plug-in registers no controller type (PAMCTL_PLUGIN())");
  std::set<std::string> seen;
  for (const auto& row : rows) {
    if (row.name.empty() || !row.make || !row.defaults || !row.visit)
      throw InputError(file.string() + ": a row without a name, defaults, parameters or factory (use plugin_row)");
    if (!seen.insert(row.name).second)
      throw InputError(file.string() + ": controller type '" + row.name + "' is registered twice by this plug-in");
    for (const auto& other : loaded)
      for (const auto& n : other.controllers)
        if (n == row.name)
          throw InputError(file.string() + ": controller type '" + row.name + "' is registered already by plug-in " +
                           other.file.string() + " (rename one of them)");
    for (const auto& t : controller_types())
      if (t == row.name)
        throw InputError(
            file.string() + ": controller type '" + row.name +
            "' is a built-in controller of pamctl (choose another name; built-ins: " + controller_type_list() + ")");
  }
  for (auto& row : rows) guard_factory(row, file);
  return rows;
}

// dlopen and the descriptor check; the handle, or an InputError (the library closed again).
void* open_checked(const std::filesystem::path& file) {
  dlerror();
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    throw InputError(file.string() + ": cannot load the plug-in: " + (why ? why : "dlopen failed") +
                     " (a plug-in is a shared library built with PAMCTL_PLUGIN, plugin.hpp; an undefined symbol "
                     "means it was built against another pamctl, or that this program does not export pamctl's "
                     "symbols: the pamctl and pamctl-mpi tools do, the Python module does not; docs/own-law-cpp.md)");
  }
  const auto fn = reinterpret_cast<DescriptorFn>(dlsym(handle, PAMCTL_PLUGIN_DESCRIPTOR_SYMBOL));
  if (fn == nullptr) {
    dlclose(handle);
    throw InputError(file.string() +
                     ": not a pamctl plug-in: it has no " PAMCTL_PLUGIN_DESCRIPTOR_SYMBOL
                     "() entry point (a plug-in's source ends with PAMCTL_PLUGIN(rows...), plugin.hpp)");
  }
  const PluginDescriptor* d = fn();
  const PluginDescriptor host = host_plugin_descriptor();
  std::vector<std::string> why;
  if (d == nullptr)
    why.push_back("its descriptor is null");
  else if (d->abi != host.abi || d->size != host.size)
    why.push_back("plug-in ABI: the plug-in has " + std::to_string(d->abi) + " (descriptor of " +
                  std::to_string(d->size) + " bytes), this pamctl " + std::to_string(host.abi) + " (" +
                  std::to_string(host.size) + " bytes)");
  else
    why = plugin_mismatches(host, *d);
  if (!why.empty()) {
    dlclose(handle);
    std::string text;
    for (const auto& w : why) text += (text.empty() ? "" : "; ") + w;
    throw InputError(file.string() + ": refused: built for another pamctl or C++ toolchain (" + text + ")" + kRebuild);
  }
  return handle;
}

}  // namespace

PluginDescriptor host_plugin_descriptor() noexcept { return plugin_descriptor(); }

std::vector<std::string> plugin_mismatches(const PluginDescriptor& host, const PluginDescriptor& plugin) {
  std::vector<std::string> out;
  const auto differ = [&](const std::string& what, const std::string& p, const std::string& h) {
    if (p != h) out.push_back(what + ": the plug-in has " + p + ", this pamctl " + h);
  };
  const auto n = [](auto v) { return std::to_string(v); };
  differ("pamctl version", quoted(plugin.pamctl_version, sizeof plugin.pamctl_version),
         quoted(host.pamctl_version, sizeof host.pamctl_version));
  differ("compiler", quoted(plugin.compiler, sizeof plugin.compiler), quoted(host.compiler, sizeof host.compiler));
  differ("libstdc++ (__GLIBCXX__)", n(plugin.libstdcxx), n(host.libstdcxx));
  differ("_GLIBCXX_USE_CXX11_ABI", n(plugin.cxx11_abi), n(host.cxx11_abi));
  differ("AddressSanitizer", plugin.asan ? "on" : "off", host.asan ? "on" : "off");
  differ("Eigen version", n(plugin.eigen_version), n(host.eigen_version));
  differ("EIGEN_MAX_STATIC_ALIGN_BYTES (-march)", n(plugin.eigen_align), n(host.eigen_align));
  differ("EIGEN_MALLOC_ALREADY_ALIGNED", n(plugin.eigen_malloc_aligned), n(host.eigen_malloc_aligned));
  for (std::size_t i = 0; i < 8; ++i)
    differ(std::string("sizeof(") + kPluginSizeNames[i] + ")", n(plugin.sizes[i]), n(host.sizes[i]));
  return out;
}

void allow_plugin_loading(bool allowed) noexcept { loading_allowed().store(allowed); }

const LoadedPlugin& load_plugin(const std::filesystem::path& file, std::string_view origin) {
  const std::string where = origin.empty() ? std::string() : std::string(origin) + ": ";
  if (!loading_allowed().load())
    throw InputError(where + "plug-in file '" + file.string() + "': loading plug-ins is turned off in this process");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(where + "plug-in file '" + file.string() +
                     "' does not exist or is not a file (expected a shared library built with PAMCTL_PLUGIN, e.g. "
                     "libmylaw.so)");
  const std::filesystem::path path = std::filesystem::canonical(file, ec);
  if (ec) throw InputError(where + "plug-in file '" + file.string() + "': " + ec.message());
  Plugins& p = plugins();
  const std::lock_guard<std::mutex> guard(p.lock);
  for (const auto& l : p.loaded)
    if (l.file == path) return l;
  try {
    void* handle = open_checked(path);  // stays open for the process (the rows' code lives in it)
    std::vector<ControllerType> rows;
    try {
      rows = rows_of(handle, path, p.loaded);
    } catch (...) {
      dlclose(handle);
      throw;
    }
    LoadedPlugin l{path, {}};
    for (auto& row : rows) {
      l.controllers.push_back(row.name);
      register_controller_type(std::move(row));
    }
    p.loaded.push_back(std::move(l));
    return p.loaded.back();
  } catch (const InputError& e) {
    throw InputError(where + e.what());
  }
}

void load_plugins(const std::vector<std::string>& files, std::string_view origin) {
  for (const auto& f : files) (void)load_plugin(f, origin);
}

std::vector<LoadedPlugin> loaded_plugins() {
  Plugins& p = plugins();
  const std::lock_guard<std::mutex> guard(p.lock);
  return {p.loaded.begin(), p.loaded.end()};
}

std::filesystem::path plugin_of(std::string_view name) {
  Plugins& p = plugins();
  const std::lock_guard<std::mutex> guard(p.lock);
  for (const auto& l : p.loaded)
    for (const auto& n : l.controllers)
      if (n == name) return l.file;
  return {};
}

void unregister_plugins() {
  Plugins& p = plugins();
  const std::lock_guard<std::mutex> guard(p.lock);
  for (const auto& l : p.loaded)
    for (const auto& n : l.controllers) unregister_controller_type(n);
  p.loaded.clear();
}

}  // namespace pamctl
