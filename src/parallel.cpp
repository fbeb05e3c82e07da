/// @file parallel.cpp
/// The shared executor (parallel.hpp).

#include "pamctl/parallel.hpp"

#include <algorithm>
#include <thread>
#include <vector>

#include "pamctl/interrupt.hpp"

namespace pamctl {

std::size_t WorkQueue::take() noexcept {
  if (stop_ || interrupt_requested()) return count_;
  const std::size_t k = next_++;
  return k < count_ ? k : count_;
}

void WorkQueue::fail(std::exception_ptr e) noexcept {
  std::lock_guard lk(mu_);
  if (!error_) error_ = std::move(e);
  stop_ = true;
}

void WorkQueue::work(const IndexWork& fn, unsigned worker) noexcept {
  for (std::size_t k; (k = take()) < count_;) {
    try {
      fn(k, worker);
    } catch (...) {
      fail(std::current_exception());
      return;
    }
  }
}

void WorkQueue::finish() const {
  if (error_) std::rethrow_exception(error_);
  if (next_ < count_ && interrupt_requested()) throw Interrupted("interrupted");
}

unsigned worker_count(std::size_t count, unsigned threads) noexcept {
  const unsigned n = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(count, 1)));
}

void run_workers(WorkQueue& q, unsigned threads, const IndexWork& fn, const std::function<void()>& alongside) {
  const unsigned last = alongside ? threads : std::max(threads, 1u) - 1;  // the new threads: 1 … last
  {
    std::vector<std::thread> pool;
    for (unsigned w = 1; w <= last; ++w) pool.emplace_back([&q, &fn, w] { q.work(fn, w); });
    if (alongside) {
      try {
        alongside();
      } catch (...) {
        q.fail(std::current_exception());
      }
    } else {
      q.work(fn, 0);
    }
    for (auto& t : pool) t.join();
  }
  q.finish();
}

void parallel_for(std::size_t count, unsigned threads, const IndexWork& fn) {
  WorkQueue q(count);
  run_workers(q, worker_count(count, threads), fn);
}

}  // namespace pamctl
