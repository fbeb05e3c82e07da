// Plug-in laws in the test process (control/plugin.hpp, control/plugin_loader.hpp,
// docs/own-law-cpp.md): the example's terminal SMC (examples/cpp-plugin/tsmc.cpp, built as
// PAMCTL_PLUGIN_TSMC) and the test plug-ins of tests/plugins/, loaded with dlopen as `pamctl
// --plugin` loads them. The suite removes their rows again (unregister_plugins), so the tests that
// go over every registered type see the built-ins only. The command line: tests/cli/test_cli_plugin.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/hw/rt_loop.hpp"
#include "pamctl/hw/sim_hardware.hpp"
#include "pamctl/hw/udp_hardware.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/rig/plant_server.hpp"
#include "pamctl/sim/simulator.hpp"
#include "pamctl/study/run.hpp"
#include "support/closed_loop.hpp"
#include "support/log_checks.hpp"
#include "support/rt_options.hpp"

namespace fs = std::filesystem;
using namespace pamctl;

namespace {

class Plugin : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    (void)load_plugin(PAMCTL_PLUGIN_TSMC);
    (void)load_plugin(PAMCTL_PLUGIN_FAILING_LAWS);
  }
  static void TearDownTestSuite() { unregister_plugins(); }
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

Scenario with(const std::string& controller_section, double duration = 20.0) {
  const Scenario s = with_controller_section(builtin_scenario("paper-steps"), controller_section);
  if (duration == 20.0) return s;
  const std::string d = std::to_string(duration);
  return with_settings(s, {{"simulation.duration", d}, {"metrics.from", "0"}, {"metrics.to", d}}, "test");
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-plugin-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST_F(Plugin, ItsRowsAreRegisteredOnceWithTheirFile) {
  const auto loaded = loaded_plugins();
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded[0].file, fs::canonical(PAMCTL_PLUGIN_TSMC));
  EXPECT_EQ(loaded[0].controllers, std::vector<std::string>{"tsmc"});
  EXPECT_EQ(loaded[1].controllers.size(), 5u);
  EXPECT_EQ(plugin_of("tsmc"), fs::canonical(PAMCTL_PLUGIN_TSMC));
  EXPECT_TRUE(plugin_of("smc").empty());
  // The same file by another path is the same plug-in: nothing is registered twice.
  const fs::path other = fs::path(PAMCTL_PLUGIN_TSMC).parent_path() / "." / fs::path(PAMCTL_PLUGIN_TSMC).filename();
  EXPECT_EQ(load_plugin(other).controllers, std::vector<std::string>{"tsmc"});
  EXPECT_EQ(loaded_plugins().size(), 2u);
  const ControllerType& row = controller_type("tsmc");
  EXPECT_TRUE(row.needs_two_link_model);  // built with the estimated TwoLinkArm, as smc is
  EXPECT_TRUE(has(controller_type_list(), "tsmc"));
}

TEST_F(Plugin, ItsParametersAreDeclaredWithUnitsAndRanges) {
  const auto p = controller_parameters("tsmc");
  ASSERT_GE(p.size(), 6u);
  EXPECT_EQ(p[0].key, "beta");
  EXPECT_EQ(p[0].unit, "rad^(1-gamma)/s");
  EXPECT_EQ(p[0].value, "[2, 2]");
  EXPECT_EQ(p[1].key, "gamma");
  EXPECT_EQ(p[1].allowed, "a number in (0, 1] per joint");
  EXPECT_EQ(p[4].key, "boundary_layer");
  EXPECT_EQ(p[4].unit, "rad/s");
  EXPECT_EQ(p[6].key, "estimate.P1");
  // The reader checks them as a built-in's, naming the scenario key.
  EXPECT_TRUE(has(error_of([] { (void)with("{type: tsmc, gamma: [1.5, 0.5]}"); }), "controller.gamma"));
}

// paper-steps (20 s of filtered 1 rad steps, RMSE over 2-20 s): measured 0.000106 / 0.00173 rad
// (joints 1 / 2) for tsmc against the built-in smc's 0.00178 / 0.00919 rad, with the same K, A,
// boundary layer and estimate (the terminal surface pulls small errors in harder than λ = 2
// does; control energy 10423 / 3465 against 9349 / 3630). The bounds leave room for another
// compiler's rounding, not for another law.
TEST_F(Plugin, TheExampleTracksPaperStepsAsWellAsTheBuiltInSmc) {
  const Scenario ts = with("{type: tsmc}");
  // The effective configuration names the plug-in the law came from (config.yaml reruns alone);
  // a built-in's has no plugins key.
  EXPECT_TRUE(has(ts.effective_yaml, "plugins:\n  - " + fs::canonical(PAMCTL_PLUGIN_TSMC).string()))
      << ts.effective_yaml;
  EXPECT_FALSE(has(builtin_scenario("paper-steps").effective_yaml, "plugins"));
  const RunOutcome t = simulate_scenario(ts);
  ASSERT_FALSE(t.sim.aborted) << t.sim.abort_reason;
  EXPECT_EQ(t.controller, "tsmc");
  const RunOutcome s = simulate_scenario(builtin_scenario("paper-steps"));
  ASSERT_EQ(t.metrics.joints.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_LT(t.metrics.joints[j].rmse, 0.0025) << j;
    EXPECT_LT(t.metrics.joints[j].rmse, 0.5 * s.metrics.joints[j].rmse) << j;
    EXPECT_LT(t.metrics.joints[j].max_abs_e, 0.005) << j;
  }
}

TEST_F(Plugin, UpdateAllocatesNothing) {
  const Scenario s = with("{type: tsmc}");
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  {  // the interposed allocator sees the plug-in's allocations (its constructor's, made in the .so)
    pamctl::testing::AllocationCounter c;
    const auto probe = make_controller(s);
    EXPECT_GT(c.count(), 5u);
  }
  const auto n = pamctl::testing::closed_loop(*plant, *ref, *ctrl, 3000, s.simulation.period);
  EXPECT_EQ(n.not_ok, 0u);
  EXPECT_EQ(n.allocations, 0u);
  // A failure reported without a throw (law_error) allocates nothing either: the detail goes
  // into the law's fixed buffer.
  const Scenario f = with("{type: test-law-error, fail_at: 1}");
  auto fp = make_plant(f);
  auto fr = make_reference(f);
  auto fc = make_controller(f);
  const auto m = pamctl::testing::closed_loop(*fp, *fr, *fc, 2000, f.simulation.period);
  EXPECT_EQ(m.not_ok, 1000u);
  EXPECT_EQ(m.allocations, 0u);
  EXPECT_EQ(fc->fault_detail(), "the test law reports a failure without throwing");
}

// The sim backend with a window of counted allocations: from the 100th read to the loop's safe
// command (tests/hw/test_rt_loop.cpp's CountingSimHardware, for the plug-in's law).
class CountingSim : public hw::SimHardware {
 public:
  using SimHardware::SimHardware;
  std::size_t allocations = 0, reads = 0;

 protected:
  hw::ReturnType on_read(double t, double period, std::span<double> states) noexcept override {
    if (++reads == 100) counter_.emplace();
    return SimHardware::on_read(t, period, states);
  }
  hw::ReturnType on_write(double t, double period, std::span<const double> commands) noexcept override {
    if (period == 0.0 && counter_) {
      allocations = counter_->count();
      counter_.reset();
    }
    return SimHardware::on_write(t, period, commands);
  }

 private:
  std::optional<pamctl::testing::AllocationCounter> counter_;
};

TEST_F(Plugin, TheRealTimeCycleWithThePluginsLawAllocatesNothing) {
  const Scenario s = with("{type: tsmc}", 10.1);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  CountingSim hw(*plant, s.simulation, hw::SimHardwareOptions{true});
  const hw::RtResult r =
      hw::run_rt_loop(hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, pamctl::test::free_running());
  EXPECT_EQ(r.stop, hw::RtStop::Completed) << r.stop_reason;
  EXPECT_GT(hw.reads, 10000u);
  EXPECT_EQ(hw.allocations, 0u);
}

TEST_F(Plugin, LockstepRealTimeLoopEqualsTheSimulation) {
  const Scenario s = with("{type: tsmc}", 3.0);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto c1 = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *c1, s.simulation);
  ASSERT_FALSE(sim.aborted) << sim.abort_reason;
  auto c2 = make_controller(s);
  hw::SimHardware hw(*plant, s.simulation, hw::SimHardwareOptions{true});
  const hw::RtResult rt =
      hw::run_rt_loop(hw, *plant, *ref, *c2, s.simulation, s.simulation.duration, pamctl::test::free_running());
  ASSERT_EQ(rt.stop, hw::RtStop::Completed) << rt.stop_reason;
  EXPECT_TRUE(pamctl::testing::log_starts_with(rt.log, sim.log));
}

// The UDP backend (software in the loop: a plant server on a thread, lockstep) runs the plug-in's
// law like the in-process backend: the log equals the simulation's.
TEST_F(Plugin, LockstepOverUdpEqualsTheSimulation) {
  const Scenario s = with("{type: tsmc}", 2.0);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto c1 = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *c1, s.simulation);
  ASSERT_FALSE(sim.aborted) << sim.abort_reason;
  std::atomic<bool> stop{false};
  hw::PlantServerOptions o;
  o.port = 0;
  o.lockstep = true;
  o.idle_timeout = 2.0;
  o.hello_timeout = 10.0;
  o.priority = 0;
  o.lock_memory = false;
  o.stop = &stop;
  rig::PlantServer server(s, o);
  std::thread serve([&] { (void)server.serve(); });
  hw::UdpConfig u = s.hardware.udp;
  u.port = server.port();
  auto c2 = make_controller(s);
  hw::UdpHardware hw(*plant, s.simulation, u, {true, 100000});
  const hw::RtResult rt =
      hw::run_rt_loop(hw, *plant, *ref, *c2, s.simulation, s.simulation.duration, pamctl::test::free_running());
  serve.join();
  ASSERT_EQ(rt.stop, hw::RtStop::Completed) << rt.stop_reason;
  EXPECT_TRUE(pamctl::testing::log_starts_with(rt.log, sim.log));
}

// An exception out of on_update, a law_error() and a bad status each end the run as an aborted
// run at the first failing sample (t = 3 s), the reason naming the law, the time and the detail.
TEST_F(Plugin, AFailingUpdateAbortsTheRunAtItsSampleWithTheMessage) {
  const RunOutcome thrown = simulate_scenario(with("{type: test-throw}", 5.0));
  ASSERT_TRUE(thrown.sim.aborted);
  EXPECT_EQ(thrown.sim.abort_reason,
            "controller 'failing-test-law': the law raised an error at t = 3.000000 s (sample 3000): exception in "
            "update(): deliberate failure of the test law (std::runtime_error)");
  const RunOutcome told = simulate_scenario(with("{type: test-law-error, fail_at: 2.5}", 5.0));
  ASSERT_TRUE(told.sim.aborted);
  EXPECT_TRUE(has(told.sim.abort_reason, "at t = 2.500000 s (sample 2500): the test law reports a failure"))
      << told.sim.abort_reason;
  const RunOutcome bad = simulate_scenario(with("{type: test-bad-status}", 5.0));
  ASSERT_TRUE(bad.sim.aborted);
  EXPECT_EQ(bad.sim.abort_reason,
            "controller 'failing-test-law': non-finite value in controller at t = 3.000000 s (sample 3000)");
}

TEST_F(Plugin, AThrowInTheConstructorOrResetIsAnInputErrorNamingTheLaw) {
  const std::string ctor = error_of([] { (void)make_controller(with("{type: test-ctor-throws}")); });
  EXPECT_TRUE(has(ctor, "controller 'test-ctor-throws' (plug-in " + fs::canonical(PAMCTL_PLUGIN_FAILING_LAWS).string() +
                            "): the test law's constructor fails on purpose"))
      << ctor;
  const std::string reset = error_of([] { (void)simulate_scenario(with("{type: test-reset-throws}", 1.0)); });
  EXPECT_EQ(reset, "controller 'failing-test-law' (plug-in): reset() failed: the test law's reset fails on purpose");
}

TEST(PluginRefusals, AMismatchedDescriptorIsRefusedNamingEachFieldAndNothingIsRegistered) {
  const auto before = controller_types();
  const std::string why = error_of([] { (void)load_plugin(PAMCTL_PLUGIN_WRONG_ABI, "--plugin"); });
  const std::string file = fs::canonical(PAMCTL_PLUGIN_WRONG_ABI).string();
  EXPECT_TRUE(has(why, "--plugin: " + file + ": refused: built for another pamctl or C++ toolchain (")) << why;
  EXPECT_TRUE(
      has(why, "pamctl version: the plug-in has '0.0.9', this pamctl '" + std::string(kPluginPamctlVersion) + "'"))
      << why;
  EXPECT_TRUE(has(why, "_GLIBCXX_USE_CXX11_ABI: the plug-in has 0, this pamctl 1")) << why;
  EXPECT_TRUE(has(why, "sizeof(std::string): the plug-in has 8, this pamctl 32")) << why;
  EXPECT_TRUE(has(why, "rebuild the plug-in against this pamctl")) << why;
  EXPECT_EQ(controller_types(), before);
  EXPECT_TRUE(loaded_plugins().empty());
}

// A process that reads untrusted scenarios (the fuzz targets) turns loading off: nothing is opened.
TEST(PluginRefusals, LoadingTurnedOffRefusesEveryFile) {
  allow_plugin_loading(false);
  const std::string why = error_of([] { (void)load_plugin(PAMCTL_PLUGIN_TSMC, "x.yaml: key 'plugins'"); });
  allow_plugin_loading(true);
  EXPECT_TRUE(has(why, "x.yaml: key 'plugins': plug-in file '")) << why;
  EXPECT_TRUE(has(why, "loading plug-ins is turned off in this process")) << why;
  EXPECT_TRUE(loaded_plugins().empty());
}

TEST(PluginRefusals, MissingFilesLibrariesWithoutTheEntryPointAndNameClashesAreRefused) {
  EXPECT_TRUE(has(error_of([] { (void)load_plugin("/nonexistent/libx.so", "--plugin"); }),
                  "--plugin: plug-in file '/nonexistent/libx.so' does not exist or is not a file (expected a shared "
                  "library built with PAMCTL_PLUGIN"));
  const fs::path d = scratch("refusals");
  std::ofstream(d / "text.so") << "not an ELF file\n";
  const std::string not_elf = error_of([&] { (void)load_plugin(d / "text.so"); });
  EXPECT_TRUE(has(not_elf, "cannot load the plug-in: ")) << not_elf;  // dlerror()'s words follow
  EXPECT_TRUE(has(not_elf, "text.so")) << not_elf;
  EXPECT_TRUE(has(error_of([] { (void)load_plugin(PAMCTL_PLUGIN_NOT_A_PLUGIN); }),
                  "not a pamctl plug-in: it has no pamctl_plugin_descriptor() entry point"));
  EXPECT_TRUE(has(error_of([] { (void)load_plugin(PAMCTL_PLUGIN_CLASH); }),
                  "controller type 'smc' is a built-in controller of pamctl (choose another name"));
  // Two plug-ins with the same type: the second is refused naming the first.
  (void)load_plugin(PAMCTL_PLUGIN_TSMC);
  fs::copy_file(PAMCTL_PLUGIN_TSMC, d / "libcopy.so");
  const std::string clash = error_of([&] { (void)load_plugin(d / "libcopy.so"); });
  EXPECT_TRUE(has(clash, "controller type 'tsmc' is registered already by plug-in " +
                             fs::canonical(PAMCTL_PLUGIN_TSMC).string() + " (rename one of them)"))
      << clash;
  EXPECT_EQ(loaded_plugins().size(), 1u);
  unregister_plugins();
  fs::remove_all(d);
}

// A scenario's `plugins:` list: relative to the scenario's folder, loaded before the controller
// section is read, kept absolute in the effective configuration (config.yaml).
TEST(PluginScenario, ThePluginsKeyLoadsThemRelativeToTheScenario) {
  const fs::path d = scratch("scenario");
  fs::create_directories(d / "lib");
  fs::copy_file(PAMCTL_PLUGIN_TSMC, d / "lib" / "libtsmc.so");
  std::ofstream(d / "s.yaml") << "plugins: [lib/libtsmc.so]\ncontroller: {type: tsmc, beta: 3}\n";
  const Scenario s = load_scenario(d / "s.yaml");
  EXPECT_EQ(s.controller.type, "tsmc");
  EXPECT_TRUE(has(s.effective_yaml, "plugins:\n  - " + fs::canonical(d / "lib" / "libtsmc.so").string()))
      << s.effective_yaml;
  EXPECT_EQ(plugin_of("tsmc"), fs::canonical(d / "lib" / "libtsmc.so"));
  // The effective configuration reads back (compare, campaigns and tune re-read it).
  EXPECT_EQ(with_settings(s, {{"simulation.duration", "4"}}, "test").controller.type, "tsmc");
  unregister_plugins();
  // Bad values name the key and what is allowed.
  std::ofstream(d / "one.yaml") << "plugins: lib/libtsmc.so\n";
  EXPECT_TRUE(has(error_of([&] { (void)load_scenario(d / "one.yaml"); }),
                  "one.yaml:1: key 'plugins': a list of plug-in files (shared libraries built with PAMCTL_PLUGIN"));
  std::ofstream(d / "missing.yaml") << "plugins: [lib/nothing.so]\n";
  const std::string missing = error_of([&] { (void)load_scenario(d / "missing.yaml"); });
  EXPECT_TRUE(has(
      missing, "missing.yaml:1: key 'plugins': plug-in file '" + (d / "lib/nothing.so").string() + "' does not exist"))
      << missing;
  EXPECT_TRUE(loaded_plugins().empty());
  fs::remove_all(d);
}

}  // namespace
