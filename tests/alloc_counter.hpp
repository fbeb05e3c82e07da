#pragma once
// Interposed global allocator for "no allocation after warm-up" tests (Drake's LimitMalloc idea):
// every operator new in the test binary goes through counting replacements (defined in
// test_realtime.cpp); AllocationCounter counts the calls made while it is alive.
#include <atomic>
#include <cstddef>

namespace pamctl::testing {
extern std::atomic<std::size_t> g_allocations;
extern std::atomic<bool> g_counting;

class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  [[nodiscard]] std::size_t count() const { return g_allocations.load(); }
};
}  // namespace pamctl::testing
