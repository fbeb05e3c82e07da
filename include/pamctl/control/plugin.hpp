#pragma once
/// @file plugin.hpp
/// The plug-in side of a control law built outside pamctl (docs/own-law-cpp.md): a shared
/// library, built in the user's own CMake project against the installed package
/// (`find_package(pamctl)`, `target_link_libraries(mylaw PRIVATE pamctl::plugin)`), that pamctl
/// loads at run time (`--plugin libmylaw.so`, a scenario's `plugins:` list; the loader is
/// control/plugin_loader.hpp). Its laws then appear in `pamctl controllers` and run in `run`,
/// `compare`, `campaign`, `tune` and `rt` like a built-in.
///
/// A plug-in law is a Controller written as a built-in is (its Config, `visit_params`, the
/// defaults per plant, the law), with two differences:
///   * it derives from `pamctl::PluginLaw<Law>` and writes `on_update` and `on_reset` where a
///     built-in writes `update` and `reset`. PluginLaw's `update` (the loop's noexcept call) calls
///     `on_update` directly (no extra virtual call: CRTP) inside a try block: an exception that
///     escapes `on_update` — which breaks the real-time contract, see below — becomes
///     ControlStatus::LawError, its what() is copied into a fixed buffer of the law (no
///     allocation in the catch path) and fault_detail() returns it, so the run ends as an
///     aborted run (`pamctl` exit 3) whose reason names the message and the sample time. A throw
///     in `on_reset` (or the constructor, through the loader) is an error of the run: InputError.
///     `law_error("why")` returns LawError with that detail without throwing.
///   * the file ends with `PAMCTL_PLUGIN(row, ...)`, whose rows are `pamctl::plugin_row<Law,
///     Config>("name", {.summary = ..., .defaults = ...})` (the registry's ControllerRow).
///
/// The real-time contract of `on_update` is a built-in's (controller.hpp): no allocation, no
/// lock, no I/O, no throw. The wrapper makes a throw an aborted run rather than a crash, but the
/// throw itself allocates (the exception object) and unwinds: it is a way to fail, not to steer.
///
/// Symbols: a plug-in links no pamctl library. The `pamctl` and `pamctl-mpi` executables export
/// their symbols (CMake ENABLE_EXPORTS) and the plug-in's references to pamctl (TwoLinkArm,
/// check_declared's visitor, ...) are resolved from the executable that loads it, so there is one
/// controller table and one copy of the library in the process. `pamctl::plugin` is an interface
/// target: the headers, Eigen and, for a sanitized pamctl, the sanitizer flags.
///
/// The ABI check: PAMCTL_PLUGIN's entry point returns a PluginDescriptor made from the headers
/// and compiler flags the plug-in was built with; the loader compares it field by field with the
/// one pamctl was built with and refuses the library on any difference, naming both values.

#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/control/plugin_abi.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"

namespace pamctl {

namespace plugin_detail {
template <std::size_t N>
constexpr void copy_text(char (&to)[N], const char* from) noexcept {
  std::size_t i = 0;
  for (; i + 1 < N && from[i] != '\0'; ++i) to[i] = from[i];
  for (; i < N; ++i) to[i] = '\0';
}
#define PAMCTL_PLUGIN_STR2(x) #x
#define PAMCTL_PLUGIN_STR(x) PAMCTL_PLUGIN_STR2(x)
#if defined(__clang__)
inline constexpr const char* kCompiler = "clang " PAMCTL_PLUGIN_STR(__clang_major__);
#elif defined(__GNUC__)
inline constexpr const char* kCompiler = "gcc " PAMCTL_PLUGIN_STR(__GNUC__);
#else
inline constexpr const char* kCompiler = "unknown";
#endif
#if defined(__SANITIZE_ADDRESS__)
inline constexpr int kAsan = 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr int kAsan = 1;
#else
inline constexpr int kAsan = 0;
#endif
#else
inline constexpr int kAsan = 0;
#endif
}  // namespace plugin_detail

/// The descriptor of the translation unit that evaluates it: the plug-in's (PAMCTL_PLUGIN) or,
/// compiled into pamctl, the host's (plugin_loader.hpp's host_plugin_descriptor()).
[[nodiscard]] constexpr PluginDescriptor plugin_descriptor() noexcept {
  PluginDescriptor d{};
  d.abi = kPluginAbi;
  d.size = sizeof(PluginDescriptor);
  plugin_detail::copy_text(d.pamctl_version, kPluginPamctlVersion);
  plugin_detail::copy_text(d.compiler, plugin_detail::kCompiler);
#ifdef __GLIBCXX__
  d.libstdcxx = __GLIBCXX__;
#endif
#ifdef _GLIBCXX_USE_CXX11_ABI
  d.cxx11_abi = _GLIBCXX_USE_CXX11_ABI;
#else
  d.cxx11_abi = -1;
#endif
  d.asan = plugin_detail::kAsan;
  d.eigen_version = EIGEN_WORLD_VERSION * 10000 + EIGEN_MAJOR_VERSION * 100 + EIGEN_MINOR_VERSION;
  d.eigen_align = EIGEN_MAX_STATIC_ALIGN_BYTES;
  d.eigen_malloc_aligned = EIGEN_MALLOC_ALREADY_ALIGNED;
  const std::uint32_t sizes[8] = {sizeof(std::string),      sizeof(std::any),        sizeof(std::function<void()>),
                                  sizeof(std::vector<int>), sizeof(Eigen::VectorXd), sizeof(Controller),
                                  sizeof(Measurement),      sizeof(ControllerType)};
  for (std::size_t i = 0; i < 8; ++i) d.sizes[i] = sizes[i];
  return d;
}

/// The base of a plug-in law (CRTP: `class Tsmc final : public pamctl::PluginLaw<Tsmc>`). Law
/// writes
///   void on_reset(const Measurement& m, const ReferenceSample& r);
///   ControlStatus on_update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u);
/// with the meaning of Controller::reset and Controller::update (controller.hpp).
template <class Law>
class PluginLaw : public Controller {
 public:
  /// Calls Law::on_update; an exception escaping it is LawError with its what() as fault_detail().
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept final {
    try {
      return static_cast<Law&>(*this).on_update(t, dt, m, r, u);
    } catch (const std::exception& e) {
      keep_detail("exception in update(): ", e.what());
    } catch (...) {
      keep_detail("exception in update(): ", "(not a std::exception)");
    }
    return ControlStatus::LawError;
  }

  /// Calls Law::on_reset; an exception escaping it is an InputError naming the law.
  void reset(const Measurement& m, const ReferenceSample& r) final {
    detail_size_ = 0;
    try {
      static_cast<Law&>(*this).on_reset(m, r);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError("controller '" + std::string(name()) + "' (plug-in): reset() failed: " + e.what());
    } catch (...) {
      throw InputError("controller '" + std::string(name()) + "' (plug-in): reset() threw a non-std exception");
    }
  }

  [[nodiscard]] std::string_view fault_detail() const noexcept final { return {detail_, detail_size_}; }

  /// The capacity of fault_detail()'s buffer; a longer message is cut.
  static constexpr std::size_t kDetailCapacity = 512;

 protected:
  using Controller::Controller;

  /// For on_update: LawError with `why` as fault_detail() (copied, cut to kDetailCapacity), no throw.
  ControlStatus law_error(std::string_view why) noexcept {
    detail_size_ = 0;
    append(why.data(), why.size());
    return ControlStatus::LawError;
  }

 private:
  void keep_detail(const char* prefix, const char* what) noexcept {
    detail_size_ = 0;
    append(prefix, std::char_traits<char>::length(prefix));
    append(what, what != nullptr ? std::char_traits<char>::length(what) : 0);
  }
  void append(const char* text, std::size_t n) noexcept {
    for (std::size_t i = 0; i < n && detail_size_ < kDetailCapacity; ++i) detail_[detail_size_++] = text[i];
  }

  char detail_[kDetailCapacity] = {};
  std::size_t detail_size_ = 0;
};

/// A plug-in's registry row: ControllerType::of<Law, Config> (registry.hpp) for a Law derived
/// from PluginLaw<Law>.
template <class Law, class Config>
[[nodiscard]] ControllerType plugin_row(std::string name, ControllerRow<Config> row) {
  static_assert(std::is_base_of_v<PluginLaw<Law>, Law>,
                "a plug-in law derives from pamctl::PluginLaw<Law> (plugin.hpp), which guards its update()");
  return ControllerType::of<Law, Config>(std::move(name), std::move(row));
}

}  // namespace pamctl

/// The entry points' names (plugin_loader.cpp looks them up with dlsym).
#define PAMCTL_PLUGIN_DESCRIPTOR_SYMBOL "pamctl_plugin_descriptor"
#define PAMCTL_PLUGIN_ROWS_SYMBOL "pamctl_plugin_rows"

/// Ends a plug-in's source: its entry points, `extern "C"` (the loader finds them by name),
/// returning the ABI descriptor and the rows given, e.g.
///   PAMCTL_PLUGIN(pamctl::plugin_row<Tsmc, TsmcConfig>("tsmc", {.summary = "...", .defaults = tsmc_defaults}));
#define PAMCTL_PLUGIN(...)                                                                                      \
  extern "C" __attribute__((visibility("default"))) const ::pamctl::PluginDescriptor* pamctl_plugin_descriptor( \
      void) noexcept {                                                                                          \
    static constexpr ::pamctl::PluginDescriptor kDescriptor = ::pamctl::plugin_descriptor();                    \
    return &kDescriptor;                                                                                        \
  }                                                                                                             \
  extern "C" __attribute__((visibility("default"))) void pamctl_plugin_rows(                                    \
      ::std::vector<::pamctl::ControllerType>* rows) {                                                          \
    *rows = ::std::vector<::pamctl::ControllerType>{__VA_ARGS__};                                               \
  }                                                                                                             \
  static_assert(true, "PAMCTL_PLUGIN(...) ends with a semicolon")
