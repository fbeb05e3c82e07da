#pragma once
/// @file spsc_rows.hpp
/// The one lock-free single-producer/single-consumer ring of fixed-width rows of doubles: the
/// real-time loop hands its log rows to the writer thread through it (hw/rt_loop.cpp), and the
/// control thread its rows to the live scope's consumer (live/scope.cpp).
///
/// A row adapter over boost::lockfree::spsc_queue<double> (Debian's Boost): the queue holds
/// width × capacity doubles, allocated in the constructor; a row is pushed only when
/// write_available() ≥ width, in one push (one release store of the write index), and popped only
/// when read_available() ≥ width, so the consumer never sees part of a row. try_push and try_pop
/// never block, never allocate and never lock (boost's indices are lock-free atomics on their own
/// cache lines), so the producer side may run in the real-time loop. A full ring refuses the
/// push and counts it (dropped()): the newest row is dropped, the rows in the ring are never
/// overwritten, and the producer never waits for the consumer.

#include <algorithm>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>

namespace pamctl {

class SpscRows {
 public:
  /// `width` doubles a row (≥ 1), room for exactly `capacity` rows (at least 1).
  SpscRows(std::size_t width, std::size_t capacity)
      : width_(checked(width)), capacity_(std::max<std::size_t>(1, capacity)), queue_(width_ * capacity_) {}
  SpscRows(const SpscRows&) = delete;
  SpscRows& operator=(const SpscRows&) = delete;

  /// Producer: copies `row` (width() doubles) in; false, and one more dropped(), when full.
  bool try_push(const double* row) noexcept {
    if (queue_.write_available() < width_) {
      // Written by the producer alone: a load and a store, no read-modify-write.
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      return false;
    }
    queue_.push(row, width_);
    return true;
  }
  /// Producer: the first width() values of `row`; a shorter row is padded with NaN.
  bool try_push(std::span<const double> row) noexcept {
    if (row.size() >= width_) return try_push(row.data());
    if (queue_.write_available() < width_) return try_push(row.data());  // counts the drop, copies nothing
    queue_.push(row.data(), row.size());
    for (std::size_t i = row.size(); i < width_; ++i) queue_.push(std::numeric_limits<double>::quiet_NaN());
    return true;
  }

  /// Consumer: copies the oldest row into `row` (width() doubles); false when empty.
  bool try_pop(double* row) noexcept {
    if (queue_.read_available() < width_) return false;
    queue_.pop(row, width_);
    return true;
  }
  /// Consumer: the oldest row into `out` (its first out.size() values when out is shorter).
  bool try_pop(std::span<double> out) noexcept {
    if (out.size() >= width_) return try_pop(out.data());
    if (queue_.read_available() < width_) return false;
    queue_.pop(out.data(), out.size());
    double rest = 0.0;
    for (std::size_t i = out.size(); i < width_; ++i) queue_.pop(rest);
    return true;
  }

  /// Rows refused because the ring was full (any thread may read it).
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::size_t width() const noexcept { return width_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }  ///< rows

 private:
  static std::size_t checked(std::size_t width) {
    if (width == 0) throw std::invalid_argument("SpscRows: a row needs at least one value");
    return width;
  }

  const std::size_t width_, capacity_;
  boost::lockfree::spsc_queue<double> queue_;  // width_ × capacity_ doubles, sized at run time
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace pamctl
