#pragma once
/// @file parallel.hpp
/// The one executor of pamctl's parallel work (a campaign's runs, a tuning's batch, the noise
/// study, the reproduction's runs, the figures): indices handed out in order from a shared
/// counter to a few threads, the calling thread one of them.
///
/// One place for what every parallel loop needs: an interrupt (interrupt.hpp) stops handing out
/// indices (the ones running end at their own next poll), the first exception stops the others
/// too and is rethrown once every worker has joined. Results go where the caller puts them (by
/// index), so they do not depend on the number of threads or on which thread ran what.

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>

namespace pamctl {

/// The work `fn(index, worker)` of one index; `worker` (0 … threads − 1) names the thread, e.g.
/// for a scratch folder of its own.
using IndexWork = std::function<void(std::size_t index, unsigned worker)>;

/// The shared state of one parallel loop over the indices 0 … count − 1: the counter, the stop
/// flag and the first exception. parallel_for makes one; a caller whose indices are also handed
/// to others (the MPI dispatcher hands them to other processes) makes its own and run_workers.
class WorkQueue {
 public:
  explicit WorkQueue(std::size_t count) : count_(count) {}
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  /// The next index, or count() when none is left: all handed out, stopped by an exception, or
  /// an interrupt requested.
  [[nodiscard]] std::size_t take() noexcept;
  /// Keeps `e` when it is the first exception, and stops the loop.
  void fail(std::exception_ptr e) noexcept;
  /// Takes indices and runs `fn` on them until none is left; an exception of `fn` is fail()ed.
  void work(const IndexWork& fn, unsigned worker) noexcept;
  /// After every worker has ended: rethrows the first exception; else Interrupted when an
  /// interrupt left indices not handed out.
  void finish() const;

 private:
  std::size_t count_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::exception_ptr error_;
};

/// The number of workers for `count` indices on `threads` threads (0: every hardware thread):
/// at least 1, at most count.
[[nodiscard]] unsigned worker_count(std::size_t count, unsigned threads) noexcept;

/// Runs `q.work(fn, w)` on `threads` − 1 new threads (w = 1 …) and, on the calling thread,
/// `alongside` when given (then the new threads are `threads`, w = 1 … threads), else worker 0;
/// joins them, then q.finish().
void run_workers(WorkQueue& q, unsigned threads, const IndexWork& fn, const std::function<void()>& alongside = {});

/// fn(i, worker) for every i in [0, count) on worker_count(count, threads) threads. Throws the
/// first exception of fn (after the workers have joined: none still runs), or Interrupted when
/// an interrupt left indices not run.
void parallel_for(std::size_t count, unsigned threads, const IndexWork& fn);

}  // namespace pamctl
