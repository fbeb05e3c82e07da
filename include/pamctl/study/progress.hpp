#pragma once
/// @file progress.hpp
/// Progress of long work (reproduce, compare, soak): done / total, elapsed, ETA. On a terminal
/// one line rewritten in place; otherwise plain lines, at most one a second (and the last one);
/// nothing when quiet. Thread-safe: worker threads report as they finish.

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

#include "pamctl/sim/simulator.hpp"

namespace pamctl {

class Progress {
 public:
  /// `out` is where lines go (stderr in the tool); `terminal` rewrites one line in place.
  Progress(std::FILE* out, bool terminal, bool quiet);
  /// A progress on `out` (stderr): terminal when it is one, quiet as asked.
  static Progress for_stderr(bool quiet);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Starts a phase: `total` units of `unit` ("runs", "figures", "s simulated").
  void begin(const std::string& task, double total, const std::string& unit);
  /// One unit done (`item` says which).
  void advance(const std::string& item = "");
  /// `done` units done so far (continuous work: simulated seconds).
  void set(double done);
  /// Ends the phase (prints its last line): as all done, or (complete = false: work that stopped
  /// early, e.g. an optimiser that converged before its budget) at the count reached. While an
  /// interrupt is requested (interrupt.hpp) it is the count reached, whatever `complete` says,
  /// and the line ends in ", interrupted".
  void end(bool complete = true);

 private:
  void print(bool final_line);
  std::FILE* out_;
  bool terminal_, quiet_, open_ = false;
  std::mutex mu_;
  std::string task_, unit_, item_;
  double total_ = 0, done_ = 0;
  std::chrono::steady_clock::time_point t0_, last_;
  bool printed_ = false;
  bool interrupted_ = false;  ///< end() at an interrupt: the last line says so
};

/// A SimObserver that reports simulated time to a Progress.
class SimProgress : public SimObserver {
 public:
  explicit SimProgress(Progress& p) : p_(p) {}
  void on_progress(double t, double /*duration*/) override { p_.set(t); }

 private:
  Progress& p_;
};

}  // namespace pamctl
