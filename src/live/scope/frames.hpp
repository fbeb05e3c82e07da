#pragma once
/// @file frames.hpp
/// The live scope's frames (live/scope.hpp's protocol): the loop and supervisor fields a frame
/// carries, and a frame formatted once as the text before and after its "dropped_frames" count,
/// the one field that differs between streams. Private to src/live/.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace pamctl::live::scope_detail {

inline const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A number as JSON text (non-finite: null).
std::string number(double x);

/// The loop and supervisor fields of a frame, as read by the consumer.
struct LoopState {
  double p99 = kNaN, max = kNaN;
  std::uint64_t overruns = 0, dropped_rows = 0;
  bool safe = false;
  double safe_time = kNaN;
  std::string reason;
  std::string finishing;  // empty: not finishing
};

/// One frame: `head` + this stream's dropped-frame count + `tail`.
struct Frame {
  std::uint64_t seq;
  std::string head, tail;
};

/// The frame of `n` rows of `width` doubles (row-major) with sequence number `seq`.
Frame make_frame(std::uint64_t seq, const double* rows, std::size_t n, std::size_t width, const LoopState& s);

/// The SSE event of a frame, with this stream's dropped-frame count.
std::string frame_event(const Frame& f, std::uint64_t dropped);

/// The SSE event that ends a stream: {"status": status}.
std::string end_event(const std::string& status);

}  // namespace pamctl::live::scope_detail
