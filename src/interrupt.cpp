#include "pamctl/interrupt.hpp"

#include <atomic>

namespace pamctl {

namespace {
std::atomic<bool> g_interrupt{false};
std::atomic<int> g_guards{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads the guard count");
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
}  // namespace

void request_interrupt() noexcept { g_interrupt.store(true, std::memory_order_relaxed); }
bool interrupt_requested() noexcept { return g_interrupt.load(std::memory_order_relaxed); }
void clear_interrupt() noexcept { g_interrupt.store(false, std::memory_order_relaxed); }

HardwareGuard::HardwareGuard() noexcept { g_guards.fetch_add(1); }
HardwareGuard::~HardwareGuard() { g_guards.fetch_sub(1); }
bool hardware_guarded() noexcept { return g_guards.load() > 0; }

}  // namespace pamctl
