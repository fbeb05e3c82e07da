#pragma once
/// @file spsc_queue.hpp
/// A lock-free single-producer/single-consumer ring of fixed-width rows of doubles: the control
/// thread hands log rows to the live scope (scope.hpp) through it. All memory is allocated in the
/// constructor; try_push and try_pop never block, never allocate and never lock, so the producer
/// side may run in the real-time loop. When the ring is full a push is refused and counted
/// (dropped()): the control loop never waits for a browser.
///
/// Indices are free-running 64-bit counters (they do not wrap in practice); the producer owns
/// head_ and the consumer tail_, each on its own cache line with a cached copy of the other side's
/// index, so the two threads touch each other's line only when the cached copy says full/empty.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace pamctl::live {

class SpscQueue {
 public:
  /// `width` doubles a row, room for at least `capacity` rows (rounded up to a power of two).
  SpscQueue(std::size_t width, std::size_t capacity) : width_(width), capacity_(round_up(capacity)) {
    if (width == 0) throw std::invalid_argument("SpscQueue: a row needs at least one value");
    mask_ = capacity_ - 1;
    buf_ = std::make_unique<double[]>(width_ * capacity_);
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer: copies `row` (width() doubles) in; false, and one more dropped(), when full.
  bool try_push(const double* row) noexcept {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_cache_ >= capacity_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (h - tail_cache_ >= capacity_) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    std::memcpy(&buf_[(h & mask_) * width_], row, width_ * sizeof(double));
    head_.store(h + 1, std::memory_order_release);
    return true;
  }

  /// Consumer: copies the oldest row into `row` (width() doubles); false when empty.
  bool try_pop(double* row) noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (t == head_cache_) return false;
    }
    std::memcpy(row, &buf_[(t & mask_) * width_], width_ * sizeof(double));
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }

  /// Rows refused because the ring was full (any thread may read it).
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::size_t width() const noexcept { return width_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

 private:
  static constexpr std::size_t kLine = 64;  // x86-64 and most ARM cores
  static std::size_t round_up(std::size_t n) {
    std::size_t c = 1;
    while (c < n) c <<= 1;
    return c;
  }

  std::size_t width_, capacity_, mask_ = 0;
  std::unique_ptr<double[]> buf_;
  // Producer's line: its index, its view of the consumer's, the drop count (producer-written).
  alignas(kLine) std::atomic<std::uint64_t> head_{0};
  std::uint64_t tail_cache_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
  // Consumer's line (alignas also pads the object to whole lines).
  alignas(kLine) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t head_cache_ = 0;
};

}  // namespace pamctl::live
