#pragma once
/// @file scope.hpp
/// The live scope (issue 22): a small HTTP server that streams a running loop's log rows to a
/// browser page (Server-Sent Events) and serves the page itself, embedded in the binary.
///
/// The control thread calls publish() every sample; it decimates to Options::rate_hz and hands
/// the row to a lock-free ring (spsc_queue.hpp) without allocating, locking or doing I/O. A
/// consumer thread drains the ring Options::frame_hz times a second into frames kept in a bounded
/// broadcast buffer; every browser stream reads that buffer at its own position on the server's
/// own threads, and one that falls behind skips to the newest frames, so neither a slow browser
/// nor the network can slow the control loop.
///
/// Protocol (the page in web/ is written against it):
///   GET /meta    {"mode":"live"|"offline","scenario","controller","dof","period","rate_hz",
///                 "frame_hz","signals":["t",...],"units":{"q1":"rad",...},
///                 "safe":{"reason","time"} (offline, when metrics.json holds a safe state),
///                 "fdi":{"threshold":{"encoder","chamber","torque"},"columns":{"fdi.g_q1":h,...},
///                 "components":["none","encoder",...]} (with the fault diagnosis: ScopeFdi; the
///                 components in fdi::Component's order, so fdi.alarm indexes them)}
///   GET /stream  text/event-stream: `event: frame` with data {"seq":N,"rows":[[t,...],...],
///                 "loop":{"latency_p99_us","latency_max_us","overruns","dropped_rows",
///                 "dropped_frames"},"supervisor":{"safe","reason","time"},"finishing":null|"writing results"}
///                 (non-finite numbers are null; "finishing" is set once the loop's last row is published,
///                 Meta::samples, or finishing() was called: the run is writing its results; "safe" is true once the
///                 safe state was entered; dropped_frames counts this stream's skipped frames). Frames come at most
///                 frame_hz a second, when there are rows or news, and at least once a second. The first frame of a
///                 stream holds the last ~10 s of rows; after finish(), `event: end` with data
///                 {"status":"..."}, and the stream closes. Live mode only. A browser that stops
///                 reading is disconnected after a 2 s write timeout.
///   GET /log.csv the log file, offline mode only. With ?t0=A&t1=B[&max=N]: the header and the
///                 rows with A <= t <= B (and the one before and after), every k-th if there are
///                 more than N (default and at most kScopeWindowMaxRows), read with the log's
///                 bounded line reader (read_log_window, live/run_files.hpp).
///   GET /, /scope.js, /scope.css, /uPlot.iife.min.js, /uPlot.min.css  the embedded page.
///   Anything else: 404.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace pamctl::live {

/// The fault diagnosis' thresholds (fdi::FdiConfig's CUSUM thresholds, in the residuals' σ) for
/// the page's residual panel: fdi.g_q<j> against the encoder's, fdi.g_ag<j> and fdi.g_an<j>
/// against the chamber's, fdi.g_tau<j> against the torque's (live/fdi_meta.hpp fills it from the
/// run's FdiConfig, read_run_meta from metrics.json's "fdi" block).
struct ScopeFdi {
  bool enabled = false;  ///< false: no residual panel
  double encoder_threshold = 0, chamber_threshold = 0, torque_threshold = 0;
};

/// What the page shows about the run.
struct ScopeMeta {
  std::string scenario, controller;
  std::string mode = "live";  ///< set by the constructor: "live" or "offline"
  std::size_t dof = 0;
  double period = 0;                 ///< control period [s]: publish() is called once per period
  std::vector<std::string> signals;  ///< log column names, "t" first, as in log.csv's header
  /// publish() calls the loop will make (0: not known). After the last one the streams are told
  /// that the run is finishing (writing its results); the last row is always sent.
  std::uint64_t samples = 0;
  /// Unit of a column ("rad", "rad/s", "V", "N m", "Pa"); the constructor adds signal_units()'s
  /// for the columns that have none here.
  std::map<std::string, std::string> units;
  /// Offline: the supervisor's safe state as metrics.json records it (reason empty: none known).
  std::string safe_reason;
  double safe_time = 0;
  /// The fault diagnosis' thresholds: /meta's "fdi" when enabled and the log has fdi.g_* columns.
  ScopeFdi fdi;
};
struct ScopeOptions {
  std::string bind = "127.0.0.1";      ///< listen address: loopback unless asked otherwise
  int port = 8080;                     ///< 0: any free port (port() tells which)
  double rate_hz = 60;                 ///< rows a second sent to browsers (publish() decimates)
  double frame_hz = 60;                ///< frames (SSE events) a second
  std::string port_option = "--port";  ///< the option that chose `port`, for messages ("--live-port")
};
/// Counters for the tool's summary and the tests.
struct ScopeStats {
  std::uint64_t rows_sent = 0;       ///< rows the consumer put into frames
  std::uint64_t rows_dropped = 0;    ///< rows refused because the ring was full
  std::uint64_t frames = 0;          ///< frames formed
  std::uint64_t frames_dropped = 0;  ///< frames skipped by slow streams, summed over streams
  std::size_t streams = 0;           ///< /stream connections open now
};

class Scope {
 public:
  // Outside the class so that `Options opt = {}` works as a default argument (GCC rejects a
  // nested struct with default member initializers there).
  using Meta = ScopeMeta;
  using Options = ScopeOptions;
  using Stats = ScopeStats;

  /// Live mode: starts the server on a background thread. InputError when the port cannot be
  /// bound ("--port 8080: cannot listen on 127.0.0.1:8080 (address in use)") or when the meta
  /// data or options make no sense (no signals, "t" not first, period or rates not positive).
  Scope(Meta meta, Options opt = {});
  /// Offline mode (`pamctl scope`): serves the page and `log_csv` as /log.csv, no /stream.
  /// meta.signals, when empty, is read from the file's header. InputError when the file is not a
  /// pamctl log (read_log_signals, live/log_reader.hpp: checked before the port is bound; the
  /// file is streamed, never held) or the port cannot be bound.
  Scope(const std::filesystem::path& log_csv, Meta meta, Options opt = {});
  /// Stops the server and joins its threads, also with browsers still connected. After finish()
  /// it first gives the streams up to a second to deliver the end event.
  ~Scope();
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

  [[nodiscard]] int port() const;
  [[nodiscard]] std::string url() const;  ///< http://BIND:PORT/
  [[nodiscard]] const Meta& meta() const;
  [[nodiscard]] Stats stats() const;

  // ---- control thread: no allocation, no lock, no I/O ------------------------------------
  // publish() from one thread only (the ring has a single producer), publish_timing() likewise
  // (a single-writer seqlock); publish_safe_state() from any thread.
  /// One log row (meta().signals.size() doubles, t first), every control sample. Every k-th row
  /// goes to the ring, k = round(1 / (rate_hz * period)) (at least 1); a full ring drops it.
  void publish(const double* row) noexcept;
  /// The supervisor's safe state at time t; the first call counts, later ones are ignored.
  /// `reason` is cut at 255 bytes.
  void publish_safe_state(double t, std::string_view reason) noexcept;
  /// The loop's timing so far (shown as is; NaN: not known yet).
  void publish_timing(double latency_p99_us, double latency_max_us, std::uint64_t overruns) noexcept;

  // ---- not the control thread ----------------------------------------------------------------
  /// The run is over: the rows published so far go out in a last frame, then every stream gets
  /// `event: end` with {"status": status} and closes. Returns once the end is queued (it does not
  /// wait for browsers); later publish() calls are ignored. Only the first call counts.
  void finish(std::string_view status);
  /// The loop is over and the run writes its results: the streams are told so ("finishing":
  /// `what` in every frame from now) until finish(). Also sent by itself after the last of
  /// Meta::samples rows. Only the first call counts; after finish() it does nothing.
  void finishing(std::string_view what = "writing results");

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The units pamctl's log columns have, from their names: q, qd, e, meas.q → rad; dq, dqd, s,
/// meas.dq → rad/s; u, cmd.u → V (valve voltage); tau, cmd.tau → N m; plant.P_* → Pa. Others
/// are left out (unknown).
std::map<std::string, std::string> signal_units(const std::vector<std::string>& signals);

/// The threshold of every CUSUM column among `signals` (fdi.g_q<j>: the encoder's, fdi.g_ag<j>,
/// fdi.g_an<j>: the chamber's, fdi.g_tau<j>: the torque's); empty when `fdi` is not enabled.
std::map<std::string, double> fdi_column_thresholds(const ScopeFdi& fdi, const std::vector<std::string>& signals);

}  // namespace pamctl::live
