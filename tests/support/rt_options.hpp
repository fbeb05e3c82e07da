#pragma once
/// @file rt_options.hpp
/// The real-time loop's options for a test: no real-time privileges asked for (no SCHED_FIFO, no
/// mlockall) and free-running (no pacing: each cycle follows the last, as lockstep runs do).

#include "pamctl/hw/rt_loop.hpp"

namespace pamctl::test {

inline hw::RtOptions free_running() {
  hw::RtOptions o;
  o.priority = 0;
  o.lock_memory = false;
  o.pace = false;
  return o;
}

}  // namespace pamctl::test
