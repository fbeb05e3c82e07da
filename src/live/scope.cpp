/// @file scope.cpp
/// The live scope (include/pamctl/live/scope.hpp): cpp-httplib's server on a background thread,
/// a consumer thread that turns the control thread's rows into frames, and one stream per
/// browser on the server's worker threads.
///
/// A frame is formatted once, as the text before and after its "dropped_frames" count, which is
/// the one field that differs between streams. Streams wait on a condition variable with a short
/// timeout, copy the frames they have not sent under the mutex and write them outside it, so a
/// browser that does not read blocks only its own worker thread (until the write timeout closes
/// it). The consumer and the streams share a mutex; the control thread touches only atomics and
/// the ring.

#include "pamctl/live/scope.hpp"

#include <arpa/inet.h>
#include <httplib.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "assets.hpp"
#include "pamctl/error.hpp"
#include "pamctl/live/log_reader.hpp"
#include "pamctl/live/run_files.hpp"
#include "pamctl/live/spsc_queue.hpp"

namespace pamctl::live {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr double kHistorySeconds = 10;                        // rows a late stream gets first
constexpr std::size_t kHistoryMaxRows = 20000;                // ... at most (10 s at 2 kHz)
constexpr std::size_t kReasonBytes = 256;                     // publish_safe_state's reason, with its 0
constexpr auto kStreamPoll = std::chrono::milliseconds(100);  // how soon a stream sees stop
constexpr auto kHeartbeat = std::chrono::seconds(1);          // a frame at least this often
constexpr auto kEndGrace = std::chrono::seconds(1);           // ~Scope after finish(): streams' time
constexpr int kWorkers = 16;                                  // server threads: streams + requests
constexpr std::size_t kFramesPerWrite = 8;                    // a slow stream's backlog goes out in pieces, re-checked

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string number(double x) { return json(x).dump(); }  // non-finite: null

/// cpp-httplib's routes are regular expressions: `url` matched as it is.
std::string literal(std::string_view url) {
  std::string out;
  for (const char c : url) {
    if (std::strchr(".^$|()[]{}*+?\\", c)) out.push_back('\\');
    out.push_back(c);
  }
  return out;
}

/// Why `host:port` cannot be listened on: the same bind tried again for its errno (cpp-httplib
/// only says that it failed).
std::string bind_failure(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* ai = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &ai); rc != 0)
    return gai_strerror(rc);
  int err = 0;
  const int fd = socket(ai->ai_family, ai->ai_socktype, ai->ai_protocol);
  if (fd < 0) {
    err = errno;
  } else {
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);  // as cpp-httplib does
    if (bind(fd, ai->ai_addr, ai->ai_addrlen) != 0 || listen(fd, 1) != 0) err = errno;
    close(fd);
  }
  freeaddrinfo(ai);
  switch (err) {
    case 0:
      return "the server did not start";
    case EADDRINUSE:
      return "address in use";
    case EACCES:
      return "permission denied";
    case EADDRNOTAVAIL:
      return "not an address of this machine";
    default:
      return std::strerror(err);
  }
}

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

Frame make_frame(std::uint64_t seq, const double* rows, std::size_t n, std::size_t width, const LoopState& s) {
  json r = json::array();
  for (std::size_t i = 0; i < n; ++i) r.push_back(std::vector<double>(rows + i * width, rows + (i + 1) * width));
  Frame f{seq, {}, {}};
  f.head = R"({"seq":)" + std::to_string(seq) + R"(,"rows":)" + r.dump() + R"(,"loop":{"latency_p99_us":)" +
           number(s.p99) + R"(,"latency_max_us":)" + number(s.max) + R"(,"overruns":)" + std::to_string(s.overruns) +
           R"(,"dropped_rows":)" + std::to_string(s.dropped_rows) + R"(,"dropped_frames":)";
  f.tail = R"(},"supervisor":{"safe":)" + std::string(s.safe ? "true" : "false") + R"(,"reason":)" +
           json(s.reason).dump(-1, ' ', false, json::error_handler_t::replace) + R"(,"time":)" + number(s.safe_time) +
           R"(},"finishing":)" +
           (s.finishing.empty() ? std::string("null")
                                : json(s.finishing).dump(-1, ' ', false, json::error_handler_t::replace)) +
           "}";
  return f;
}

std::string frame_event(const Frame& f, std::uint64_t dropped) {
  return "event: frame\ndata: " + f.head + std::to_string(dropped) + f.tail + "\n\n";
}

/// The rows of the last kHistorySeconds, oldest first (consumer-owned, under the mutex).
class History {
 public:
  History(std::size_t rows, std::size_t width) : width_(width), rows_(std::max<std::size_t>(rows, 1)) {
    data_.resize(rows_ * width_);
  }
  void append(const double* rows, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      std::copy_n(rows + i * width_, width_, &data_[((start_ + count_) % rows_) * width_]);
      if (count_ < rows_)
        ++count_;
      else
        start_ = (start_ + 1) % rows_;
    }
  }
  [[nodiscard]] std::vector<double> copy() const {
    std::vector<double> out(count_ * width_);
    for (std::size_t i = 0; i < count_; ++i)
      std::copy_n(&data_[((start_ + i) % rows_) * width_], width_, &out[i * width_]);
    return out;
  }

 private:
  std::size_t width_, rows_, start_ = 0, count_ = 0;
  std::vector<double> data_;
};

void check(const Scope::Meta& m, const Scope::Options& o, bool live) {
  if (o.port < 0 || o.port > 65535)
    throw InputError(o.port_option + " " + std::to_string(o.port) + ": not a port (0 for any free one, up to 65535)");
  if (!live) return;
  if (m.signals.empty() || m.signals.front() != "t")
    throw InputError("live scope: the signals must start with \"t\" (the log's columns)");
  if (!(m.period > 0) || !std::isfinite(m.period))
    throw InputError("live scope: the period must be positive (got " + number(m.period) + ")");
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz))
    throw InputError("live scope: the row rate must be positive (got " + number(o.rate_hz) + " Hz)");
  if (!(o.frame_hz > 0) || !std::isfinite(o.frame_hz))
    throw InputError("live scope: the frame rate must be positive (got " + number(o.frame_hz) + " Hz)");
}

}  // namespace

struct Scope::Impl {
  Meta meta;
  Options opt;
  const bool live;
  std::filesystem::path log_csv;  // offline mode
  std::size_t width = 0;

  // ---- control thread -------------------------------------------------------------------
  std::unique_ptr<SpscQueue> queue;
  std::size_t stride = 1, phase = 0;  // publish() keeps every stride-th row, the first one too
  std::atomic<bool> closed{false};    // finish() was called: publish() does nothing
  std::uint64_t published = 0;        // publish() calls so far (meta.samples: the last is known)
  std::atomic<bool> last_row{false};  // the last of meta.samples rows was published
  std::atomic<bool> safe_claimed{false}, safe_ready{false};
  double safe_time = kNaN;  // written once before safe_ready (release)
  char safe_reason[kReasonBytes] = {};
  std::atomic<std::uint32_t> timing_seq{0};  // seqlock: odd while publish_timing writes
  std::atomic<double> p99{kNaN}, max{kNaN};
  std::atomic<std::uint64_t> overruns{0};

  // ---- consumer and streams (under mu) ---------------------------------------------------
  mutable std::mutex mu;
  std::condition_variable consumer_cv, frames_cv;
  bool stopping = false, finish_requested = false, ended = false;
  std::string end_status;
  std::string finishing_what;                       // finishing() was called: what the run does now
  std::deque<std::shared_ptr<const Frame>> frames;  // seq frames.front()->seq .. last_seq
  std::size_t frame_capacity = 8;
  std::uint64_t last_seq = 0;
  History history{1, 1};
  LoopState state;  // of the last frame
  Stats stats;
  std::thread consumer;

  // ---- server ---------------------------------------------------------------------------
  httplib::Server server;
  std::thread server_thread;
  int port = 0;
  std::atomic<bool> listen_returned{false};

  Impl(Meta m, Options o, bool is_live) : meta(std::move(m)), opt(std::move(o)), live(is_live) {}

  void setup_live() {
    width = meta.signals.size();
    stride = static_cast<std::size_t>(std::max(1.0, std::round(1.0 / (opt.rate_hz * meta.period))));
    const double rows_per_s = 1.0 / (static_cast<double>(stride) * meta.period);
    // Two seconds of rows between the control thread and the consumer (it drains 60 times that).
    queue = std::make_unique<SpscQueue>(
        width, std::clamp<std::size_t>(static_cast<std::size_t>(2 * rows_per_s), 1024, std::size_t{1} << 16));
    history = History(
        std::min<std::size_t>(static_cast<std::size_t>(std::ceil(kHistorySeconds * rows_per_s)), kHistoryMaxRows),
        width);
    frame_capacity = std::max<std::size_t>(8, static_cast<std::size_t>(std::ceil(opt.frame_hz)));  // ~1 s
  }

  LoopState read_state() const {
    LoopState s;
    for (;;) {
      const std::uint32_t a = timing_seq.load(std::memory_order_acquire);
      if (a & 1u) {
        std::this_thread::yield();
        continue;
      }
      s.p99 = p99.load(std::memory_order_relaxed);
      s.max = max.load(std::memory_order_relaxed);
      s.overruns = overruns.load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (timing_seq.load(std::memory_order_relaxed) == a) break;
    }
    s.dropped_rows = queue->dropped();
    if (safe_ready.load(std::memory_order_acquire)) {
      s.safe = true;
      s.safe_time = safe_time;
      s.reason = safe_reason;
    }
    return s;
  }

  void consume() {
    std::vector<double> rows(queue->capacity() * width);
    const auto tick = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / opt.frame_hz));
    auto next = Clock::now() + tick, last_frame = Clock::now();
    std::uint32_t sent_timing = 0;
    bool sent_safe = false;
    std::string sent_what;
    for (;;) {
      bool finishing = false;
      std::string what;
      {
        std::unique_lock lk(mu);
        consumer_cv.wait_until(lk, next, [&] { return stopping || finish_requested; });
        if (stopping) return;
        finishing = finish_requested;
        what = finishing_what;
      }
      // Before the rows are drained: the last row, pushed before the flag, is among them.
      if (what.empty() && last_row.load(std::memory_order_acquire)) what = "writing results";
      std::size_t n = 0;
      while (n < queue->capacity() && queue->try_pop(&rows[n * width])) ++n;
      const std::uint32_t timing = timing_seq.load(std::memory_order_acquire);
      const bool safe = safe_ready.load(std::memory_order_acquire);
      const auto now = Clock::now();
      const bool changed = timing != sent_timing || safe != sent_safe || what != sent_what;
      std::shared_ptr<const Frame> f;
      if (n > 0 || changed || finishing || now - last_frame >= kHeartbeat) {
        LoopState s = read_state();
        s.finishing = what;
        sent_what = what;
        f = std::make_shared<const Frame>(make_frame(last_seq + 1, rows.data(), n, width, s));
        sent_timing = timing;
        sent_safe = safe;
        last_frame = now;
        std::lock_guard lk(mu);
        state = s;
        history.append(rows.data(), n);
        frames.push_back(std::move(f));
        if (frames.size() > frame_capacity) frames.pop_front();
        last_seq = frames.back()->seq;
        stats.rows_sent += n;
        ++stats.frames;
        if (finishing) ended = true;
      }
      frames_cv.notify_all();
      if (finishing) return;
      next += tick;
      if (next < now) next = now + tick;  // a late wake-up: no burst of catch-up frames
    }
  }

  /// One call of a stream's content provider: the history frame first, then whatever frames
  /// are new (waiting up to kStreamPoll for one), then the end event. False closes the stream.
  struct Stream {
    bool started = false;
    std::uint64_t next = 0, dropped = 0;
  };
  bool stream_step(Stream& s, httplib::DataSink& sink) {
    std::string out;
    bool end = false;
    if (!s.started) {
      std::vector<double> rows;
      LoopState st;
      std::uint64_t seq = 0;
      {
        std::lock_guard lk(mu);
        rows = history.copy();
        st = state;
        st.dropped_rows = queue->dropped();
        seq = last_seq;
      }
      s.started = true;
      s.next = seq + 1;
      out = frame_event(make_frame(seq, rows.data(), rows.size() / width, width, st), 0);
    } else {
      std::vector<std::shared_ptr<const Frame>> todo;
      {
        std::unique_lock lk(mu);
        frames_cv.wait_for(lk, kStreamPoll, [&] { return stopping || ended || last_seq >= s.next; });
        if (stopping) return false;
        if (!frames.empty() && s.next < frames.front()->seq) {  // fell behind the buffer: skip to the newest
          const std::uint64_t newest = frames.back()->seq;
          s.dropped += newest - s.next;
          stats.frames_dropped += newest - s.next;
          s.next = newest;
        }
        for (const auto& f : frames)
          if (f->seq >= s.next && todo.size() < kFramesPerWrite) todo.push_back(f);
        if (!todo.empty()) s.next = todo.back()->seq + 1;
        end = ended && s.next > last_seq;  // all sent: the end follows the last frame
        if (end) out = frame_event_end();
      }
      std::string frames_text;
      for (const auto& f : todo) frames_text += frame_event(*f, s.dropped);
      out.insert(0, frames_text);
    }
    if (!out.empty() && !sink.write(out.data(), out.size())) return false;
    if (end) sink.done();
    return true;
  }
  std::string frame_event_end() const {  // under mu
    return "event: end\ndata: " + json{{"status", end_status}}.dump(-1, ' ', false, json::error_handler_t::replace) +
           "\n\n";
  }

  /// Counts an open stream for as long as its provider exists.
  struct StreamCount {
    Impl* impl;
    explicit StreamCount(Impl* i) : impl(i) {
      std::lock_guard lk(impl->mu);
      ++impl->stats.streams;
    }
    ~StreamCount() {
      {
        std::lock_guard lk(impl->mu);
        --impl->stats.streams;
      }
      impl->frames_cv.notify_all();
    }
    StreamCount(const StreamCount&) = delete;
    StreamCount& operator=(const StreamCount&) = delete;
  };

  std::string meta_json() const {
    json j{{"mode", meta.mode},        {"scenario", meta.scenario}, {"controller", meta.controller},
           {"dof", meta.dof},          {"period", meta.period},     {"rate_hz", opt.rate_hz},
           {"frame_hz", opt.frame_hz}, {"signals", meta.signals},   {"units", meta.units}};
    if (!live && !meta.safe_reason.empty()) j["safe"] = {{"reason", meta.safe_reason}, {"time", meta.safe_time}};
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
  }

  void routes() {
    for (std::size_t i = 0; i < detail::kAssetCount; ++i) {
      const detail::Asset& a = detail::kAssets[i];
      server.Get(literal(a.url), [a](const httplib::Request&, httplib::Response& res) {
        res.set_content(reinterpret_cast<const char*>(a.data), a.size, a.mime);
      });
    }
    server.Get("/meta", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_content(meta_json(), "application/json");
    });
    if (live) {
      server.Get("/stream", [this](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-cache");
        auto count = std::make_shared<StreamCount>(this);
        auto s = std::make_shared<Stream>();
        res.set_chunked_content_provider("text/event-stream", [this, count, s](std::size_t, httplib::DataSink& sink) {
          (void)count;  // held, not used: the stream is counted while the provider lives
          return stream_step(*s, sink);
        });
      });
    } else {
      server.Get("/log.csv", [this](const httplib::Request& req, httplib::Response& res) {
        // Still a regular file (not swapped for a FIFO since the start: opening one would block).
        std::error_code ec;
        if (!std::filesystem::is_regular_file(log_csv, ec)) {
          res.status = 404;
          return;
        }
        if (req.has_param("t0") || req.has_param("t1")) {  // a zoom: the window, read again at full resolution
          const auto num = [&](const char* k, double dflt) {
            if (!req.has_param(k)) return dflt;
            const std::string v = req.get_param_value(k);
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            return end != v.c_str() && *end == '\0' && !std::isnan(x) ? x : dflt;
          };
          const double t0 = num("t0", -std::numeric_limits<double>::infinity());
          const double t1 = num("t1", std::numeric_limits<double>::infinity());
          const double n = num("max", static_cast<double>(kScopeWindowMaxRows));
          const auto max_rows = static_cast<std::size_t>(std::clamp(n, 2.0, static_cast<double>(kScopeWindowMaxRows)));
          res.set_header("Cache-Control", "no-cache");
          // Through a content provider, as the whole log: cpp-httplib compresses a set_content()
          // body for a browser (gzip, br), and large compressed bodies stalled here.
          auto body = std::make_shared<const std::string>(read_log_window(log_csv, t0, t1, max_rows));
          res.set_content_provider(body->size(), "text/csv",
                                   [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                     return sink.write(body->data() + offset, std::min(length, body->size() - offset));
                                   });
          return;
        }
        auto in = std::make_shared<std::ifstream>(log_csv, std::ios::binary);
        const auto size = std::filesystem::file_size(log_csv, ec);
        if (!*in || ec) {
          res.status = 404;
          return;
        }
        res.set_header("Cache-Control", "no-cache");
        res.set_content_provider(size, "text/csv",
                                 [in](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                   std::vector<char> buf(std::min<std::size_t>(length, 1 << 16));
                                   in->seekg(static_cast<std::streamoff>(offset));
                                   in->read(buf.data(), static_cast<std::streamsize>(buf.size()));
                                   const auto got = static_cast<std::size_t>(in->gcount());
                                   return got > 0 && sink.write(buf.data(), got);
                                 });
      });
    }
  }

  void start() {
    server.new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
    // SO_REUSEADDR only: cpp-httplib's default adds SO_REUSEPORT, which lets a second scope
    // listen on the same port and take half of the browsers' connections.
    server.set_socket_options([](socket_t sock) {
      const int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    server.set_keep_alive_timeout(1);  // idle connections do not hold up ~Scope for long
    server.set_read_timeout(2);
    server.set_write_timeout(2);  // a browser that stops reading is closed after this
    routes();
    if (opt.port == 0) {
      port = server.bind_to_any_port(opt.bind);
    } else {
      port = server.bind_to_port(opt.bind, opt.port) ? opt.port : -1;
    }
    if (port < 0)
      throw InputError(opt.port_option + " " + std::to_string(opt.port) + ": cannot listen on " + opt.bind + ":" +
                       std::to_string(opt.port) + " (" + bind_failure(opt.bind, opt.port) + ")");
    server_thread = std::thread([this] {
      server.listen_after_bind();
      listen_returned = true;
    });
    // Server::stop() does nothing before the accept loop runs: wait for it.
    while (!server.is_running() && !listen_returned) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (listen_returned) {
      server_thread.join();
      throw InputError(opt.port_option + " " + std::to_string(port) + ": the server on " + opt.bind +
                       " stopped at once");
    }
    if (live) consumer = std::thread([this] { consume(); });
  }

  void stop() {
    {
      std::unique_lock lk(mu);
      if (ended) frames_cv.wait_for(lk, kEndGrace, [&] { return stats.streams == 0; });
      stopping = true;
    }
    consumer_cv.notify_all();
    frames_cv.notify_all();
    if (consumer.joinable()) consumer.join();
    server.stop();
    if (server_thread.joinable()) server_thread.join();
  }
};

Scope::Scope(Meta meta, Options opt) {
  check(meta, opt, true);
  meta.mode = "live";
  for (auto& [k, v] : signal_units(meta.signals)) meta.units.emplace(k, v);
  impl_ = std::make_unique<Impl>(std::move(meta), std::move(opt), true);
  impl_->setup_live();
  impl_->start();
}

Scope::Scope(const std::filesystem::path& log_csv, Meta meta, Options opt) {
  check(meta, opt, false);
  meta.mode = "offline";
  // The log's head is checked (a regular file, bounded lines, a pamctl header), the rest streamed.
  std::vector<std::string> signals = read_log_signals(log_csv);
  if (meta.signals.empty()) meta.signals = std::move(signals);
  for (auto& [k, v] : signal_units(meta.signals)) meta.units.emplace(k, v);
  impl_ = std::make_unique<Impl>(std::move(meta), std::move(opt), false);
  impl_->log_csv = log_csv;
  impl_->start();
}

Scope::~Scope() { impl_->stop(); }

int Scope::port() const { return impl_->port; }

std::string Scope::url() const {
  const std::string& h = impl_->opt.bind;
  return "http://" + (h.find(':') != std::string::npos ? "[" + h + "]" : h) + ":" + std::to_string(impl_->port) + "/";
}

const Scope::Meta& Scope::meta() const { return impl_->meta; }

Scope::Stats Scope::stats() const {
  std::lock_guard lk(impl_->mu);
  Stats s = impl_->stats;
  s.rows_dropped = impl_->queue ? impl_->queue->dropped() : 0;
  return s;
}

void Scope::publish(const double* row) noexcept {
  Impl& m = *impl_;
  if (!m.live || m.closed.load(std::memory_order_relaxed)) return;
  const bool last = m.meta.samples != 0 && ++m.published == m.meta.samples;
  if (m.phase != 0 && !last) {  // a countdown, not k % stride: no division per sample
    --m.phase;
    return;
  }
  m.phase = m.stride - 1;
  m.queue->try_push(row);
  if (last) m.last_row.store(true, std::memory_order_release);  // after the row: the consumer sees both
}

void Scope::publish_safe_state(double t, std::string_view reason) noexcept {
  Impl& m = *impl_;
  if (m.safe_claimed.exchange(true, std::memory_order_relaxed)) return;
  m.safe_time = t;
  const std::size_t n = std::min(reason.size(), kReasonBytes - 1);
  std::memcpy(m.safe_reason, reason.data(), n);
  m.safe_reason[n] = '\0';
  m.safe_ready.store(true, std::memory_order_release);
}

void Scope::publish_timing(double latency_p99_us, double latency_max_us, std::uint64_t overruns) noexcept {
  Impl& m = *impl_;
  const std::uint32_t s = m.timing_seq.load(std::memory_order_relaxed);
  m.timing_seq.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  m.p99.store(latency_p99_us, std::memory_order_relaxed);
  m.max.store(latency_max_us, std::memory_order_relaxed);
  m.overruns.store(overruns, std::memory_order_relaxed);
  m.timing_seq.store(s + 2, std::memory_order_release);
}

void Scope::finish(std::string_view status) {
  Impl& m = *impl_;
  if (!m.live) return;
  m.closed.store(true, std::memory_order_relaxed);
  std::unique_lock lk(m.mu);
  if (m.finish_requested) return;
  m.finish_requested = true;
  m.end_status = std::string(status);
  m.consumer_cv.notify_all();
  m.frames_cv.wait(lk, [&] { return m.ended || m.stopping; });
}

void Scope::finishing(std::string_view what) {
  Impl& m = *impl_;
  if (!m.live) return;
  {
    std::lock_guard lk(m.mu);
    if (m.finish_requested || !m.finishing_what.empty()) return;
    m.finishing_what = what.empty() ? std::string("writing results") : std::string(what);
  }
  m.consumer_cv.notify_all();
}

std::map<std::string, std::string> signal_units(const std::vector<std::string>& signals) {
  std::map<std::string, std::string> out;
  auto indexed = [](std::string_view name, std::string_view prefix) {  // prefix + digits
    if (name.size() <= prefix.size() || name.substr(0, prefix.size()) != prefix) return false;
    return std::all_of(name.begin() + static_cast<std::ptrdiff_t>(prefix.size()), name.end(),
                       [](char c) { return c >= '0' && c <= '9'; });
  };
  for (const std::string& c : signals) {
    const std::string_view n = c;
    if (indexed(n, "q") || indexed(n, "qd") || indexed(n, "e") || indexed(n, "meas.q"))
      out[c] = "rad";
    else if (indexed(n, "dq") || indexed(n, "dqd") || indexed(n, "s") || indexed(n, "meas.dq"))
      out[c] = "rad/s";
    else if (indexed(n, "ddqd"))
      out[c] = "rad/s^2";
    else if (indexed(n, "u") || indexed(n, "cmd.u"))
      out[c] = "V";
    else if (indexed(n, "tau") || indexed(n, "cmd.tau"))
      out[c] = "N m";
    else if (n.substr(0, 8) == "plant.P_")
      out[c] = "Pa";
    else if (c == "t")
      out[c] = "s";
  }
  return out;
}

}  // namespace pamctl::live
