#pragma once
/// @file feed.hpp
/// What feeds a live Scope (scope.hpp) from a running loop: a latency histogram the control thread
/// fills without allocating (for the page's loop timing), and SimFeed, the simulation's side
/// (`pamctl run --live --pace F`): every sample's log row to the scope, the supervisor's safe
/// state with its reason, and the pacing that runs simulated time at F × wall-clock time. The
/// real-time loop feeds a scope itself (hw/rt_loop.hpp: RtOptions::scope).

#include <time.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "pamctl/live/scope.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl::live {

/// Wake-up latencies in 1 µs bins up to 16.383 ms (beyond: the last bin), fixed size: add() and
/// the quantiles allocate nothing. Quantiles are the upper edge of the bin holding the rank.
class LatencyHistogram {
 public:
  void add(double seconds) noexcept;
  [[nodiscard]] double quantile_us(double q) const noexcept;  ///< NaN when empty
  [[nodiscard]] double max_us() const noexcept { return count_ ? max_us_ : kNaN; }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }

 private:
  static constexpr double kNaN = __builtin_nan("");
  std::array<std::uint32_t, 16384> bins_{};
  std::uint64_t count_ = 0;
  double max_us_ = 0.0;
};

/// What a loop's cycle tells a live scope besides its rows, one piece for the real-time loop
/// (RtOptions::scope) and SimFeed: the wake-up latency into the histogram, the safe state with the
/// supervisor's reason once it is entered (through a fixed buffer), and every 100 cycles the
/// latency p99 / max and the overruns. Allocates nothing; a null scope only keeps the histogram.
class ScopeStatus {
 public:
  explicit ScopeStatus(Scope* scope) noexcept : scope_(scope) {}
  void add_latency(double seconds) noexcept { latency_.add(seconds); }
  /// At the end of every cycle.
  void end_cycle(const Supervisor& supervisor, std::uint64_t overruns) noexcept;
  [[nodiscard]] const LatencyHistogram& latency() const noexcept { return latency_; }

 private:
  Scope* scope_;
  LatencyHistogram latency_;
  std::uint64_t cycles_ = 0;
  bool safe_sent_ = false;
  char reason_[256] = {};
};

/// The simulation's side of a live scope (a SimObserver that wants every sample). With pace > 0
/// each sample waits until wall-clock t0 + t / pace (clock_nanosleep, absolute) and its lateness
/// is the loop timing the page shows (an overrun: later than one paced period); pace 0 runs as
/// fast as it can. RunOptions::live feeds it the run, not an EAFSMC run's Lyapunov repeat.
class SimFeed final : public SimObserver {
 public:
  SimFeed(Scope* scope, double pace, double period) noexcept
      : scope_(scope), pace_(pace), period_(period), status_(scope) {}
  void on_progress(double /*t*/, double /*duration*/) override {}
  [[nodiscard]] bool wants_samples() const override { return true; }
  void on_sample(double t, const double* row, const Supervisor& supervisor) override;
  [[nodiscard]] const LatencyHistogram& latency() const noexcept { return status_.latency(); }
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }

 private:
  Scope* scope_;  ///< null: pacing only (`run --pace` without `--live`)
  double pace_, period_;
  timespec t0_{};
  bool started_ = false;
  ScopeStatus status_;
  std::uint64_t overruns_ = 0;
};

}  // namespace pamctl::live
