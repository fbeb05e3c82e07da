#pragma once
/// @file impl.hpp
/// The state the live scope's threads share (Scope::Impl, live/scope.hpp), private to src/live/:
/// what the control thread writes (the ring and atomics only), what the consumer thread and
/// the streams share under `mu` (the broadcast buffer of frames, the history, the stats), and
/// the HTTP server. The consumer side is in scope.cpp, the server side (routes, streams, start
/// and stop) in server.cpp; frames.hpp formats the frames, history.hpp keeps what the page can
/// read again.
///
/// A frame is formatted once, as the text before and after its "dropped_frames" count, which is
/// the one field that differs between streams. Streams wait on a condition variable with a short
/// timeout, copy the frames they have not sent under the mutex and write them outside it, so a
/// browser that does not read blocks only its own worker thread (until the write timeout closes
/// it). The consumer and the streams share a mutex; the control thread touches only atomics and
/// the ring.

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "frames.hpp"
#include "history.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/spsc_rows.hpp"

namespace pamctl::live {

namespace scope_detail {

using Clock = std::chrono::steady_clock;

constexpr double kHistorySeconds = 10;                        // rows a late stream gets first
constexpr std::size_t kHistoryMaxRows = 20000;                // ... at most (10 s at 2 kHz)
constexpr std::size_t kReasonBytes = 256;                     // publish_safe_state's reason, with its 0
constexpr auto kStreamPoll = std::chrono::milliseconds(100);  // how soon a stream sees stop
constexpr auto kHeartbeat = std::chrono::seconds(1);          // a frame at least this often
constexpr auto kEndGrace = std::chrono::seconds(1);           // ~Scope after finish(): streams' time
constexpr int kWorkers = 16;                                  // server threads: streams + requests
constexpr std::size_t kFramesPerWrite = 8;                    // a slow stream's backlog goes out in pieces, re-checked

}  // namespace scope_detail

struct Scope::Impl {
  Meta meta;
  Options opt;
  const bool live;
  std::filesystem::path log_csv;  // offline mode
  std::size_t width = 0;

  // ---- control thread -------------------------------------------------------------------
  std::unique_ptr<SpscRows> queue;
  std::size_t stride = 1, phase = 0;  // publish() keeps every stride-th row, the first one too
  std::atomic<bool> closed{false};    // finish() was called: publish() does nothing
  std::uint64_t published = 0;        // publish() calls so far (meta.samples: the last is known)
  std::atomic<bool> last_row{false};  // the last of meta.samples rows was published
  std::atomic<bool> safe_claimed{false}, safe_ready{false};
  double safe_time = scope_detail::kNaN;  // written once before safe_ready (release)
  char safe_reason[scope_detail::kReasonBytes] = {};
  std::atomic<std::uint32_t> timing_seq{0};  // seqlock: odd while publish_timing writes
  std::atomic<double> p99{scope_detail::kNaN}, max{scope_detail::kNaN};
  std::atomic<std::uint64_t> overruns{0};

  // ---- consumer and streams (under mu) ---------------------------------------------------
  mutable std::mutex mu;
  std::condition_variable consumer_cv, frames_cv;
  bool stopping = false, finish_requested = false, ended = false;
  std::string end_status;
  std::string finishing_what;                                     // finishing() was called: what the run does now
  std::deque<std::shared_ptr<const scope_detail::Frame>> frames;  // seq frames.front()->seq .. last_seq
  std::size_t frame_capacity = 8;
  std::uint64_t last_seq = 0;
  scope_detail::History history{1, 1};
  scope_detail::LoopState state;  // of the last frame
  Stats stats;
  std::thread consumer;

  // ---- server ---------------------------------------------------------------------------
  httplib::Server server;
  std::thread server_thread;
  int port = 0;
  std::atomic<bool> listen_returned{false};

  Impl(Meta m, Options o, bool is_live) : meta(std::move(m)), opt(std::move(o)), live(is_live) {}

  // ---- the consumer (scope.cpp) ------------------------------------------------------------
  void setup_live();
  [[nodiscard]] scope_detail::LoopState read_state() const;
  /// The consumer thread: drains the ring frame_hz times a second into frames.
  void consume();

  // ---- the server (server.cpp) ---------------------------------------------------------------
  /// One call of a stream's content provider: the history frame first, then whatever frames
  /// are new (waiting up to kStreamPoll for one), then the end event. False closes the stream.
  struct Stream {
    bool started = false;
    std::uint64_t next = 0, dropped = 0;
  };
  bool stream_step(Stream& s, httplib::DataSink& sink);
  /// A stream's first event: the history frame (the rows of the last kHistorySeconds).
  std::string start_stream(Stream& s);

  /// Counts an open stream for as long as its provider exists.
  struct StreamCount {
    Impl* impl;
    explicit StreamCount(Impl* i);
    ~StreamCount();
    StreamCount(const StreamCount&) = delete;
    StreamCount& operator=(const StreamCount&) = delete;
  };

  [[nodiscard]] std::string meta_json() const;
  void routes();
  void start();
  void stop();
};

}  // namespace pamctl::live
