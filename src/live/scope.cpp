/// @file scope.cpp
/// The live scope (include/pamctl/live/scope.hpp): the control thread's calls (publish,
/// publish_safe_state, publish_timing: the ring and atomics only), the consumer thread that
/// turns their rows into frames, and the scope's life (construct, finishing, finish, stop). The
/// state the threads share is Scope::Impl (scope/impl.hpp); the server side is scope/server.cpp,
/// the frames' text scope/frames.cpp, what the page can read again scope/history.cpp.

#include "pamctl/live/scope.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "pamctl/error.hpp"
#include "pamctl/live/log_reader.hpp"
#include "scope/impl.hpp"

namespace pamctl::live {

using namespace scope_detail;

namespace {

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

// ---- the consumer ---------------------------------------------------------------------------

void Scope::Impl::setup_live() {
  width = meta.signals.size();
  stride = static_cast<std::size_t>(std::max(1.0, std::round(1.0 / (opt.rate_hz * meta.period))));
  const double rows_per_s = 1.0 / (static_cast<double>(stride) * meta.period);
  // Two seconds of rows between the control thread and the consumer (it drains 60 times that).
  // Rounded up to a power of two, as the scope's own ring (SpscQueue) did before SpscRows.
  queue = std::make_unique<SpscRows>(width, std::bit_ceil(std::clamp<std::size_t>(
                                                static_cast<std::size_t>(2 * rows_per_s), 1024, std::size_t{1} << 16)));
  history = History(
      std::min<std::size_t>(static_cast<std::size_t>(std::ceil(kHistorySeconds * rows_per_s)), kHistoryMaxRows), width);
  frame_capacity = std::max<std::size_t>(8, static_cast<std::size_t>(std::ceil(opt.frame_hz)));  // ~1 s
}

LoopState Scope::Impl::read_state() const {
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

void Scope::Impl::consume() {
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

// ---- the scope ------------------------------------------------------------------------------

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

std::map<std::string, double> fdi_column_thresholds(const ScopeFdi& fdi, const std::vector<std::string>& signals) {
  std::map<std::string, double> out;
  if (!fdi.enabled) return out;
  auto indexed = [](std::string_view name, std::string_view prefix) {  // prefix + digits
    return name.size() > prefix.size() && name.substr(0, prefix.size()) == prefix &&
           std::all_of(name.begin() + static_cast<std::ptrdiff_t>(prefix.size()), name.end(),
                       [](char c) { return c >= '0' && c <= '9'; });
  };
  for (const std::string& c : signals) {
    if (indexed(c, "fdi.g_q"))
      out[c] = fdi.encoder_threshold;
    else if (indexed(c, "fdi.g_ag") || indexed(c, "fdi.g_an"))
      out[c] = fdi.chamber_threshold;
    else if (indexed(c, "fdi.g_tau"))
      out[c] = fdi.torque_threshold;
  }
  return out;
}

}  // namespace pamctl::live
