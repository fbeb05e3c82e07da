// Real-time path: a controller's update allocates nothing, throws nothing (noexcept) and does no
// I/O. Allocation is proven with counting replacements of the global operator new.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "alloc_counter.hpp"
#include "pamctl/control/eafsmc.hpp"
#include "pamctl/io/scenario.hpp"
#include "support/closed_loop.hpp"

namespace pamctl::testing {
std::atomic<std::size_t> g_allocations{0};
std::atomic<bool> g_counting{false};
std::atomic<pthread_t> g_counting_thread{};
}  // namespace pamctl::testing

// Counting happens at the malloc level, so Eigen's heap temporaries (std::malloc) are seen as
// well as operator new (which is replaced below to go through std::malloc). Under
// AddressSanitizer malloc belongs to the sanitizer runtime, which offers allocation hooks.
namespace {
void count_one() noexcept {
  if (pamctl::testing::g_counting.load(std::memory_order_relaxed) &&
      pthread_equal(pthread_self(), pamctl::testing::g_counting_thread.load(std::memory_order_relaxed)))
    ++pamctl::testing::g_allocations;
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t) { count_one(); }
void on_free(const volatile void*) {}
const int hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t k) {
  count_one();
  return __libc_calloc(n, k);
}
void* realloc(void* p, std::size_t n) {
  count_one();
  return __libc_realloc(p, n);
}
}
#endif

namespace {
void* counted_alloc(std::size_t n) {
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's temporary buffer uses them): the set of replacements
// must be complete, or memory from the runtime's operator new meets the free() above.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }  // counted there
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace pamctl;

TEST(RealTime, AllocationCounterSeesAllocations) {
  {
    pamctl::testing::AllocationCounter c;
    auto* v = new std::vector<double>(100);
    delete v;
    EXPECT_GE(c.count(), 2u);  // operator new is seen
  }
  {
    Eigen::VectorXd a = Eigen::VectorXd::Ones(50);
    pamctl::testing::AllocationCounter c;
    const Eigen::VectorXd b = a * 2.0;  // an Eigen heap allocation (std::malloc, not operator new)
    EXPECT_GE(c.count(), 1u);
    EXPECT_EQ(b[0], 2.0);
  }
}

// The contract itself: update is declared noexcept (a throw would terminate, never propagate).
using UpdateFn = ControlStatus (Controller::*)(double, double, const Measurement&, const ReferenceSample&,
                                               VecRef) noexcept;
static_assert(std::is_same_v<decltype(&Controller::update), UpdateFn>, "Controller::update must be noexcept");

namespace {
// Drives a controller through a closed loop on the scenario's plant (support/closed_loop.hpp) and
// counts allocations made by update() after a warm-up of 100 steps.
std::size_t allocations_in_update(const Scenario& s, std::size_t steps) {
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const auto n = pamctl::testing::closed_loop(*plant, *ref, *ctrl, steps, s.simulation.period);
  EXPECT_EQ(n.not_ok, 0u);
  return n.allocations;
}
}  // namespace

TEST(RealTime, SmcUpdateAllocatesNothing) {
  EXPECT_EQ(allocations_in_update(builtin_scenario("paper-steps"), 3000), 0u);
}

TEST(RealTime, EafsmcUpdateAllocatesNothing) {
  for (const std::string set : {"tuned", "paper-corrected"}) {
    Scenario s = builtin_scenario("paper-steps");
    s.controller.type = "eafsmc";
    s.controller.params = eafsmc_preset(set);
    EXPECT_EQ(allocations_in_update(s, 3000), 0u) << set;
  }
}

// Every registered type, on the paper's arm and the PAM rig: test_registry.cpp
// (RegistryLoop.EveryControllerUpdateAllocatesNothing).
