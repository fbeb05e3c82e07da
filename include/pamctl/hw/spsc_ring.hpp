#pragma once
/// @file spsc_ring.hpp
/// A lock-free single-producer / single-consumer ring of fixed-width rows of doubles: the real-time
/// loop pushes its log rows, a writer thread pops them. All memory is allocated by the
/// constructor; try_push and try_pop never allocate, lock or block (one acquire load and one
/// release store of std::atomic indices each). A push into a full ring is refused and counted
/// (dropped()), so the producer never waits for the consumer.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <span>
#include <vector>

namespace pamctl::hw {

class SpscRing {
 public:
  /// `capacity` rows of `width` doubles (capacity ≥ 1).
  SpscRing(std::size_t capacity, std::size_t width)
      : cap_(std::max<std::size_t>(1, capacity) + 1), width_(width), data_(cap_ * width) {}

  /// Producer: copies row (width() values; more are cut, fewer leave the rest as before).
  /// Returns false and counts a drop when the ring is full.
  bool try_push(std::span<const double> row) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = head + 1 == cap_ ? 0 : head + 1;
    if (next == tail_.load(std::memory_order_acquire)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    std::copy_n(row.begin(), std::min(row.size(), width_), data_.begin() + static_cast<std::ptrdiff_t>(head * width_));
    head_.store(next, std::memory_order_release);
    return true;
  }
  /// Consumer: copies the oldest row into out (width() values); false when empty.
  bool try_pop(std::span<double> out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    const auto from = data_.begin() + static_cast<std::ptrdiff_t>(tail * width_);
    std::copy_n(from, std::min(out.size(), width_), out.begin());
    tail_.store(tail + 1 == cap_ ? 0 : tail + 1, std::memory_order_release);
    return true;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return cap_ - 1; }
  [[nodiscard]] std::size_t width() const noexcept { return width_; }
  [[nodiscard]] std::size_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  const std::size_t cap_, width_;
  std::vector<double> data_;
  alignas(64) std::atomic<std::size_t> head_{0};  // next slot the producer writes
  alignas(64) std::atomic<std::size_t> tail_{0};  // next slot the consumer reads
  alignas(64) std::atomic<std::size_t> dropped_{0};
};

}  // namespace pamctl::hw
