#pragma once
// Interposed global allocator for "no allocation after warm-up" tests (Drake's LimitMalloc idea):
// every operator new in the test binary goes through counting replacements (defined in
// test_realtime.cpp); AllocationCounter counts the calls made while it is alive, on the thread
// that created it only: the real-time contract is about the thread that runs update() or the
// loop's cycle, not about helper threads such as the real-time loop's log writer (whose
// start-up, e.g. glibc's lazy TLS blocks, may fall inside the window on a loaded machine).
#include <pthread.h>

#include <atomic>
#include <cstddef>

namespace pamctl::testing {
extern std::atomic<std::size_t> g_allocations;
extern std::atomic<bool> g_counting;
extern std::atomic<pthread_t> g_counting_thread;  ///< the thread whose allocations are counted

class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting_thread = pthread_self();
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  [[nodiscard]] std::size_t count() const { return g_allocations.load(); }
};
}  // namespace pamctl::testing
