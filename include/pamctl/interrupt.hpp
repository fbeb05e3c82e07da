#pragma once
/// @file interrupt.hpp
/// Cooperative interruption of long work (SIGINT / SIGTERM in the command-line tool).
///
/// The tool's signal handler calls request_interrupt() (async-signal-safe: it only sets an
/// atomic flag). Long loops poll interrupt_requested() — the simulation loop every 1024 steps,
/// the wait for a child gnuplot process every few milliseconds (which then kills the child) —
/// and throw Interrupted. Unwinding removes every staging folder (OutputDir), so an interrupted
/// command leaves nothing behind and exits 130.

#include "pamctl/error.hpp"

namespace pamctl {

void request_interrupt() noexcept;
[[nodiscard]] bool interrupt_requested() noexcept;
/// Clears the flag (tests).
void clear_interrupt() noexcept;
/// While one lives (the real-time loop drives hardware), a second SIGINT/SIGTERM does not end
/// the process at once: the loop, which polls the flag every period, first writes the safe
/// command and deactivates the hardware. Only a third signal exits at once. Nestable.
class HardwareGuard {
 public:
  HardwareGuard() noexcept;
  ~HardwareGuard();
  HardwareGuard(const HardwareGuard&) = delete;
  HardwareGuard& operator=(const HardwareGuard&) = delete;
};
/// Whether a HardwareGuard lives (async-signal-safe).
[[nodiscard]] bool hardware_guarded() noexcept;

/// Throws Interrupted when an interrupt was requested.
inline void throw_if_interrupted() {
  if (interrupt_requested()) throw Interrupted("interrupted");
}

}  // namespace pamctl
