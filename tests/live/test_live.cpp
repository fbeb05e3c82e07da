// The live scope (issue 22): the lock-free row ring, publish() without allocation, and the HTTP
// protocol end to end against a real server on a free loopback port: /meta, /stream's frames and
// end event, decimation, a stalled browser that must not slow the control thread, shutdown with
// browsers connected, the port-in-use message, the embedded page, offline mode and 404.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "pamctl/error.hpp"
#include "pamctl/live/log_reader.hpp"
#include "pamctl/live/run_files.hpp"
#include "pamctl/live/scope.hpp"
#include "pamctl/spsc_rows.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

using namespace pamctl;
using namespace pamctl::live;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

Scope::Meta meta(std::size_t dof = 2, double period = 0.001) {
  Scope::Meta m;
  m.scenario = "test-scenario";
  m.controller = "eafsmc";
  m.dof = dof;
  m.period = period;
  m.signals = {"t"};
  for (std::size_t i = 1; i <= dof; ++i) {
    m.signals.push_back("q" + std::to_string(i));
    m.signals.push_back("u" + std::to_string(i));
  }
  return m;
}

Scope::Options options(double rate_hz = 60, double frame_hz = 60) {
  Scope::Options o;
  o.port = 0;  // any free port: tests run in parallel
  o.rate_hz = rate_hz;
  o.frame_hz = frame_hz;
  return o;
}

bool eventually(const std::function<bool()>& pred, double seconds = 5) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

struct Event {
  std::string name;
  json data;
};

/// A browser: GET /stream on its own thread, the events parsed as they come.
class SseClient {
 public:
  explicit SseClient(int port) : cli_("127.0.0.1", port) {
    cli_.set_read_timeout(5, 0);
    thread_ = std::thread([this] {
      cli_.Get("/stream", [this](const char* data, std::size_t n) {
        std::lock_guard lk(mu_);
        buf_.append(data, n);
        for (std::size_t p; (p = buf_.find("\n\n")) != std::string::npos;) {
          parse(buf_.substr(0, p));
          buf_.erase(0, p + 2);
        }
        return !stop_.load();
      });
      std::lock_guard lk(mu_);
      done_ = true;
    });
  }
  ~SseClient() {
    stop_ = true;
    thread_.join();
  }
  SseClient(const SseClient&) = delete;
  SseClient& operator=(const SseClient&) = delete;

  std::vector<Event> events() const {
    std::lock_guard lk(mu_);
    return events_;
  }
  std::size_t count(const std::string& name) const {
    std::lock_guard lk(mu_);
    std::size_t n = 0;
    for (const auto& e : events_) n += e.name == name;
    return n;
  }
  bool done() const {
    std::lock_guard lk(mu_);
    return done_;
  }

 private:
  void parse(const std::string& block) {
    Event e;
    std::size_t pos = 0;
    while (pos < block.size()) {
      const std::size_t eol = std::min(block.find('\n', pos), block.size());
      const std::string line = block.substr(pos, eol - pos);
      if (line.rfind("event: ", 0) == 0) e.name = line.substr(7);
      if (line.rfind("data: ", 0) == 0) e.data = json::parse(line.substr(6));
      pos = eol + 1;
    }
    events_.push_back(std::move(e));
  }

  httplib::Client cli_;
  std::thread thread_;
  mutable std::mutex mu_;
  std::string buf_;
  std::vector<Event> events_;
  bool done_ = false;
  std::atomic<bool> stop_{false};
};

/// A browser that connects to /stream and never reads (a small receive buffer fills at once).
class StalledClient {
 public:
  explicit StalledClient(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    const int small = 4096;
    setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    const std::string req = "GET /stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    connected_ = connected_ && send(fd_, req.data(), req.size(), 0) == static_cast<ssize_t>(req.size());
  }
  ~StalledClient() { close(fd_); }
  StalledClient(const StalledClient&) = delete;
  StalledClient& operator=(const StalledClient&) = delete;
  [[nodiscard]] bool connected() const { return connected_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

/// Rows of meta(): t, then 2 values a joint.
std::vector<double> row_at(double t, std::size_t width) {
  std::vector<double> r(width, 0.0);
  r[0] = t;
  for (std::size_t c = 1; c < width; ++c) r[c] = std::sin(t + static_cast<double>(c));
  return r;
}

std::vector<double> all_t(const std::vector<Event>& events) {
  std::vector<double> t;
  for (const auto& e : events)
    if (e.name == "frame")
      for (const auto& r : e.data["rows"]) t.push_back(r[0].get<double>());
  return t;
}

}  // namespace

// ---- the ring ---------------------------------------------------------------------------------

TEST(LiveQueue, KeepsOrderAndLosesNothingUnderAConcurrentProducer) {
  constexpr std::uint64_t kRows = 1'000'000;
  SpscRows q(3, 1024);
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kRows; ++i) {
      const double row[3] = {static_cast<double>(i), 2.0 * static_cast<double>(i), -static_cast<double>(i)};
      while (!q.try_push(row)) {  // full: the consumer catches up (each refusal is counted)
        ++refused;
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t next = 0, wrong = 0;
  double row[3];
  while (next < kRows) {
    if (!q.try_pop(row)) continue;
    const auto i = static_cast<double>(next);
    wrong += row[0] != i || row[1] != 2.0 * i || row[2] != -i;
    ++next;
  }
  producer.join();
  EXPECT_EQ(next, kRows);
  EXPECT_EQ(wrong, 0u);
  EXPECT_FALSE(q.try_pop(row));
  EXPECT_EQ(q.dropped(), refused);
}

TEST(LiveQueue, CountsDropsWhenFullAndNeverOverwrites) {
  SpscRows q(2, 8);
  EXPECT_EQ(q.capacity(), 8u);
  for (int i = 0; i < 8; ++i) {
    const double r[2] = {static_cast<double>(i), 0};
    EXPECT_TRUE(q.try_push(r));
  }
  const double extra[2] = {99, 99};
  EXPECT_FALSE(q.try_push(extra));
  EXPECT_FALSE(q.try_push(extra));
  EXPECT_EQ(q.dropped(), 2u);
  double r[2];
  ASSERT_TRUE(q.try_pop(r));
  EXPECT_EQ(r[0], 0.0);
  EXPECT_TRUE(q.try_push(extra));  // room again
  for (int i = 1; i < 8; ++i) {
    ASSERT_TRUE(q.try_pop(r));
    EXPECT_EQ(r[0], static_cast<double>(i));
  }
  ASSERT_TRUE(q.try_pop(r));
  EXPECT_EQ(r[0], 99.0);
  EXPECT_FALSE(q.try_pop(r));
  EXPECT_EQ(q.dropped(), 2u);
}

// After construction the ring neither allocates nor locks: boost's indices are lock-free atomics.
TEST(LiveQueue, PushAndPopAllocateNothing) {
  SpscRows q(4, 16);
  std::size_t allocations = 0;
  {
    pamctl::testing::AllocationCounter c;
    double row[4] = {1, 2, 3, 4}, out[4];
    for (int i = 0; i < 100; ++i) {  // through every slot, over the wrap, and into a full ring
      row[0] = i;
      for (int k = 0; k < 20; ++k) (void)q.try_push(row);
      while (q.try_pop(out)) {
      }
    }
    allocations = c.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(q.dropped(), 400u);  // 4 of every 20 pushes found the 16 rows full
  EXPECT_TRUE(boost::lockfree::spsc_queue<double>(1).is_lock_free());
}

// Rows of another length through the span overloads: cut, or padded with NaN; a short pop
// takes the whole row off the ring.
TEST(LiveQueue, SpanRowsAreCutOrPadded) {
  SpscRows q(3, 4);
  const std::vector<double> longer{1, 2, 3, 4}, shorter{5};
  ASSERT_TRUE(q.try_push(longer));
  ASSERT_TRUE(q.try_push(shorter));
  ASSERT_TRUE(q.try_push(longer));
  std::vector<double> out(3), two(2);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out, (std::vector<double>{1, 2, 3}));
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out[0], 5.0);
  EXPECT_TRUE(std::isnan(out[1]) && std::isnan(out[2]));
  ASSERT_TRUE(q.try_pop(two));
  EXPECT_EQ(two, (std::vector<double>{1, 2}));
  EXPECT_FALSE(q.try_pop(out));
  EXPECT_THROW(SpscRows(0, 4), std::invalid_argument);
}

// ---- the control thread's side ----------------------------------------------------------------

TEST(LiveScope, PublishAllocatesNothing) {
  Scope scope(meta(), options(1000));
  SseClient browser(scope.port());  // frames are formed and sent meanwhile, on other threads
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  const std::size_t width = scope.meta().signals.size();
  std::vector<double> row = row_at(0, width);
  std::size_t allocations = 0;
  {
    pamctl::testing::AllocationCounter c;
    for (int k = 0; k < 20000; ++k) {
      row[0] = 1e-3 * k;
      scope.publish(row.data());
      scope.publish_timing(10.0 + k % 7, 50.0, static_cast<std::uint64_t>(k / 1000));
      if (k == 15000)
        scope.publish_safe_state(row[0], "a reason longer than the small-string buffer of std::string, to be sure");
    }
    allocations = c.count();
  }
  EXPECT_EQ(allocations, 0u);
}

// ---- the server ---------------------------------------------------------------------------------

TEST(LiveScope, BindsLoopbackByDefault) {
  EXPECT_EQ(Scope::Options{}.bind, "127.0.0.1");
  EXPECT_EQ(Scope::Options{}.port, 8080);
  Scope scope(meta(), options());
  ASSERT_GT(scope.port(), 0);
  EXPECT_EQ(scope.url(), "http://127.0.0.1:" + std::to_string(scope.port()) + "/");
  httplib::Client cli("127.0.0.1", scope.port());
  auto res = cli.Get("/meta");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  // Not reachable on this machine's other addresses.
  ifaddrs* ifs = nullptr;
  ASSERT_EQ(getifaddrs(&ifs), 0);
  int others = 0;
  for (ifaddrs* i = ifs; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    sockaddr_in a = *reinterpret_cast<sockaddr_in*>(i->ifa_addr);
    if ((ntohl(a.sin_addr.s_addr) >> 24) == 127) continue;
    a.sin_port = htons(static_cast<std::uint16_t>(scope.port()));
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    EXPECT_NE(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << i->ifa_name;
    close(fd);
    ++others;
  }
  freeifaddrs(ifs);
  RecordProperty("other_addresses_checked", others);
}

TEST(LiveScope, MetaIsTheRunsMeta) {
  Scope scope(meta(2, 0.002), options(25, 30));
  httplib::Client cli("127.0.0.1", scope.port());
  auto res = cli.Get("/meta");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  const json m = json::parse(res->body);
  EXPECT_EQ(m["mode"], "live");
  EXPECT_EQ(m["scenario"], "test-scenario");
  EXPECT_EQ(m["controller"], "eafsmc");
  EXPECT_EQ(m["dof"], 2);
  EXPECT_EQ(m["period"], 0.002);
  EXPECT_EQ(m["rate_hz"], 25.0);
  EXPECT_EQ(m["frame_hz"], 30.0);
  EXPECT_EQ(m["signals"].get<std::vector<std::string>>(), scope.meta().signals);
  EXPECT_EQ(m["signals"][0], "t");
  EXPECT_EQ(scope.meta().mode, "live");
}

TEST(LiveScope, StreamSendsFramesWhoseRowsAdvanceInTimeThenTheEnd) {
  Scope scope(meta(), options(200, 50));
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  const std::size_t width = scope.meta().signals.size();
  const auto start = Clock::now();
  for (int k = 0; k < 600; ++k) {  // 0.6 s at the control period
    scope.publish(row_at(1e-3 * k, width).data());
    std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * (k + 1)));
  }
  scope.finish("ok");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
  const auto events = browser.events();
  ASSERT_GE(events.size(), 5u);  // history, live frames, end
  EXPECT_EQ(events.front().name, "frame");
  EXPECT_EQ(events.back().name, "end");
  EXPECT_EQ(events.back().data, json({{"status", "ok"}}));
  std::int64_t seq = -1;
  std::size_t with_rows = 0;
  for (const auto& e : events) {
    if (e.name != "frame") continue;
    const json& d = e.data;
    EXPECT_GT(d["seq"].get<std::int64_t>(), seq);
    seq = d["seq"];
    with_rows += !d["rows"].empty();
    for (const auto& r : d["rows"]) EXPECT_EQ(r.size(), width);
    ASSERT_TRUE(d["loop"].is_object());
    EXPECT_TRUE(d["loop"]["latency_p99_us"].is_null());  // no publish_timing yet
    EXPECT_EQ(d["loop"]["dropped_rows"], 0);
    EXPECT_EQ(d["loop"]["dropped_frames"], 0);
    EXPECT_EQ(d["supervisor"]["safe"], false);
    EXPECT_TRUE(d["supervisor"]["time"].is_null());
  }
  EXPECT_GE(with_rows, 5u);  // rows come in many frames, not one at the end
  const auto t = all_t(events);
  ASSERT_EQ(t.size(), 120u);  // 600 samples at 200 of 1000 rows a second
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
  EXPECT_TRUE(eventually([&] { return browser.done(); }));  // the stream closes after the end
}

// Browsers accept gzip; a compressed event stream would sit in zlib's buffer.
TEST(LiveScope, StreamIsUncompressedUncachedEventStream) {
  Scope scope(meta(), options());
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(scope.port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string req = "GET /stream HTTP/1.1\r\nHost: x\r\nAccept-Encoding: gzip, deflate, br\r\n\r\n";
  ASSERT_EQ(send(fd, req.data(), req.size(), 0), static_cast<ssize_t>(req.size()));
  std::string got;
  char buf[4096];
  const auto end = Clock::now() + std::chrono::seconds(3);
  while (got.find("event: frame") == std::string::npos && Clock::now() < end) {
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  close(fd);
  const std::string head = got.substr(0, got.find("\r\n\r\n"));
  EXPECT_NE(head.find("Content-Type: text/event-stream"), std::string::npos) << head;
  EXPECT_NE(head.find("Cache-Control: no-cache"), std::string::npos) << head;
  EXPECT_EQ(head.find("Content-Encoding"), std::string::npos) << head;
  EXPECT_NE(got.find("event: frame\ndata: {\"seq\":"), std::string::npos) << got;
}

TEST(LiveScope, DecimatesToTheRowRate) {
  Scope scope(meta(1, 0.001), options(50));  // every 20th sample
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  const std::size_t width = scope.meta().signals.size();
  for (int k = 0; k < 5000; ++k) scope.publish(row_at(1e-3 * k, width).data());  // 5 s of samples
  scope.finish("ok");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
  const auto t = all_t(browser.events());
  ASSERT_EQ(t.size(), 250u);  // 50 rows a second of run time
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 0.02, 1e-9);
  EXPECT_EQ(scope.stats().rows_sent, 250u);
  EXPECT_EQ(scope.stats().rows_dropped, 0u);
}

TEST(LiveScope, LateBrowserGetsTheLastTenSecondsFirst) {
  Scope scope(meta(1, 0.01), options(100));  // every sample
  const std::size_t width = scope.meta().signals.size();
  for (int k = 0; k < 1500; ++k) {  // 15 s of run time, in ~1.5 s
    scope.publish(row_at(0.01 * k, width).data());
    if (k % 100 == 99) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(eventually([&] { return scope.stats().rows_sent == 1500; }));
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  const json first = browser.events().front().data;
  ASSERT_EQ(first["rows"].size(), 1000u);  // 10 s at 100 rows a second
  EXPECT_NEAR(first["rows"][0][0].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(first["rows"][999][0].get<double>(), 14.99, 1e-9);
  scope.finish("done");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
}

TEST(LiveScope, SafeStateAndTimingReachTheFrames) {
  Scope scope(meta(), options(100, 100));
  SseClient browser(scope.port());
  const std::size_t width = scope.meta().signals.size();
  scope.publish_timing(12.5, 40.0, 3);
  scope.publish(row_at(1.0, width).data());
  scope.publish_safe_state(1.5, "tracking watchdog");
  scope.publish_safe_state(2.0, "ignored: the first one counts");
  scope.publish_timing(12.5, std::numeric_limits<double>::infinity(), 4);
  scope.finish("safe state");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
  const auto events = browser.events();
  ASSERT_GE(events.size(), 2u);
  const json& last = events[events.size() - 2].data;
  EXPECT_EQ(last["supervisor"], json({{"safe", true}, {"reason", "tracking watchdog"}, {"time", 1.5}}));
  EXPECT_EQ(last["loop"]["latency_p99_us"], 12.5);
  EXPECT_TRUE(last["loop"]["latency_max_us"].is_null());  // infinite: null
  EXPECT_EQ(last["loop"]["overruns"], 4);
  EXPECT_EQ(events.back().data["status"], "safe state");
}

TEST(LiveScope, AStalledBrowserSlowsNeitherPublishNorOtherBrowsers) {
  Scope scope(meta(8, 0.001), options(1000, 60));  // every sample, 17 columns
  StalledClient stalled(scope.port());
  ASSERT_TRUE(stalled.connected());
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return scope.stats().streams == 2; }));
  const std::size_t width = scope.meta().signals.size();
  std::vector<double> row = row_at(0, width);
  const auto t0 = Clock::now();
  for (int k = 0; k < 100000; ++k) {
    row[0] = 1e-3 * k;
    scope.publish(row.data());
  }
  const double tight = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(tight, 0.5) << "1e5 publish() calls";  // ~ms; a blocked producer would take seconds
  const std::size_t frames_before = browser.count("frame");
  // A second of paced rows (about 1 MB of frames, far more than the stalled socket takes).
  const auto start = Clock::now();
  for (int k = 100000; k < 101000; ++k) {
    row[0] = 1e-3 * k;
    scope.publish(row.data());
    std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * (k - 99999)));
  }
  EXPECT_TRUE(eventually([&] { return browser.count("frame") >= frames_before + 30; }));
  EXPECT_TRUE(eventually([&] {  // the reading browser is up to date
    const auto t = all_t(browser.events());
    return !t.empty() && t.back() > 100.998;
  }));
  const auto t = all_t(browser.events());
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
  EXPECT_GT(scope.stats().rows_dropped, 0u);  // the tight loop overran the ring: counted, not waited for
}

// A browser that reads, but slower than the frames come, falls behind the frame buffer (about a
// second of frames) and skips to the newest ones (counted as its dropped frames); it stays
// connected, and a browser that keeps up loses nothing.
TEST(LiveScope, ASlowBrowserSkipsToTheNewestFrames) {
  Scope scope(meta(32, 0.001), options(1000, 60));  // 65 columns every ms: ~1.3 MB/s of frames
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(scope.port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string req = "GET /stream HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_EQ(send(fd, req.data(), req.size(), 0), static_cast<ssize_t>(req.size()));
  std::atomic<bool> stop{false}, closed{false};
  std::thread slow([&] {  // ~100 kB/s
    char buf[1024];
    while (!stop) {
      if (recv(fd, buf, sizeof buf, MSG_DONTWAIT) == 0) {
        closed = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return scope.stats().streams == 2; }));
  const std::size_t width = scope.meta().signals.size();
  std::vector<double> row = row_at(0, width);
  const auto start = Clock::now();
  for (int k = 0; k < 15000 && scope.stats().frames_dropped == 0; ++k) {  // up to 15 s
    row[0] = 1e-3 * k;
    scope.publish(row.data());
    std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * (k + 1)));
  }
  const Scope::Stats st = scope.stats();
  stop = true;
  slow.join();
  close(fd);
  EXPECT_GT(st.frames_dropped, 0u);
  EXPECT_EQ(st.streams, 2u);  // skipped, not closed
  EXPECT_FALSE(closed);
  EXPECT_EQ(st.rows_dropped, 0u);
  for (const auto& e : browser.events()) EXPECT_EQ(e.data["loop"]["dropped_frames"], 0);
}

TEST(LiveScope, DestructionWithBrowsersConnectedReturns) {
  auto scope = std::make_unique<Scope>(meta(), options());
  StalledClient stalled(scope->port());
  SseClient browser(scope->port());
  ASSERT_TRUE(eventually([&] { return scope->stats().streams == 2; }));
  const std::size_t width = scope->meta().signals.size();
  for (int k = 0; k < 1000; ++k) scope->publish(row_at(1e-3 * k, width).data());
  const auto t0 = Clock::now();
  scope.reset();  // no finish(): the run was interrupted
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 4.0);
  EXPECT_TRUE(eventually([&] { return browser.done(); }));
  EXPECT_EQ(browser.count("end"), 0u);
}

TEST(LiveScope, PortInUseIsAnInputErrorNamingTheOption) {
  Scope first(meta(), options());
  Scope::Options o = options();
  o.port = first.port();
  const std::string p = std::to_string(first.port());
  try {
    Scope second(meta(), o);
    FAIL() << "bound a port in use";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "--port " + p + ": cannot listen on 127.0.0.1:" + p + " (address in use)");
  }
  Scope::Meta bad = meta();
  bad.signals.front() = "time";
  EXPECT_THROW(Scope(bad, options()), InputError);
}

TEST(LiveScope, ServesTheEmbeddedPageAnd404Otherwise) {
  Scope scope(meta(), options());
  httplib::Client cli("127.0.0.1", scope.port());
  const std::string web = std::string(PAMCTL_SOURCE_DIR) + "/web/";
  const std::pair<const char*, const char*> files[] = {
      {"/", "scope.html"},
      {"/scope.js", "scope.js"},
      {"/scope.css", "scope.css"},
      {"/uPlot.iife.min.js", "node_modules/uplot/dist/uPlot.iife.min.js"},
      {"/uPlot.min.css", "node_modules/uplot/dist/uPlot.min.css"}};
  for (const auto& [url, file] : files) {
    auto res = cli.Get(url);
    ASSERT_TRUE(res) << url;
    EXPECT_EQ(res->status, 200) << url;
    EXPECT_EQ(res->body, test::slurp(web + file)) << url;
  }
  EXPECT_EQ(cli.Get("/")->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(cli.Get("/scope.js")->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(cli.Get("/scope.css")->get_header_value("Content-Type"), "text/css; charset=utf-8");
  for (const char* url : {"/nope", "/scopeXjs", "/log.csv", "/meta/x", "/index.html"}) {
    auto res = cli.Get(url);
    ASSERT_TRUE(res) << url;
    EXPECT_EQ(res->status, 404) << url;
  }
}

TEST(LiveScope, OfflineServesTheLogFile) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-test-live-offline";
  std::filesystem::create_directories(dir);
  const auto csv = dir / "log.csv";
  {
    std::ofstream out(csv);
    out << "t,q1,u1\n";
    for (int k = 0; k < 5000; ++k) out << 1e-3 * k << "," << std::sin(k) << "," << std::cos(k) << "\n";
  }
  Scope::Meta m;
  m.scenario = "offline-scenario";
  m.controller = "smc";
  m.dof = 1;
  m.period = 0.001;
  Scope scope(csv, m, options());
  httplib::Client cli("127.0.0.1", scope.port());
  auto res = cli.Get("/meta");
  ASSERT_TRUE(res);
  const json j = json::parse(res->body);
  EXPECT_EQ(j["mode"], "offline");
  EXPECT_EQ(j["scenario"], "offline-scenario");
  EXPECT_EQ(j["signals"], json({"t", "q1", "u1"}));
  res = cli.Get("/log.csv");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, test::slurp(csv));
  EXPECT_EQ(cli.Get("/stream")->status, 404);
  EXPECT_EQ(cli.Get("/")->status, 200);
  EXPECT_THROW(Scope(dir / "missing.csv", m, options()), InputError);
  std::filesystem::remove_all(dir);
}

// What the offline scope reads of a log before serving it (live/log_reader.hpp): the header and
// the first row, bounded; the rest is streamed unread.
TEST(LiveScope, TheLogReaderChecksTheHeadWithinLimits) {
  const auto read = [](const std::string& text) {
    std::istringstream in(text);
    return read_log_signals(in, "log.csv");
  };
  const auto message = [&](const std::string& text) -> std::string {
    try {
      (void)read(text);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(read("t,q1,plant.P_ag1\n0,nan,-inf\n0.001,x\n"), (V{"t", "q1", "plant.P_ag1"}))
      << "only the first row is checked; nan and inf are pamctl's text for them";
  EXPECT_EQ(read("t,q1\r\n0,1\r\n"), (V{"t", "q1"}));
  EXPECT_EQ(read("t,q1\n"), (V{"t", "q1"})) << "a log of the header alone";
  EXPECT_EQ(read("t"), (V{"t"}));
  // 4096 columns of 24-character values fit; a line past 1 MiB or a 4097th column does not.
  std::string head = "t", row = "0";
  for (std::size_t c = 1; c < kScopeLogMaxColumns; ++c) {
    head += ",c" + std::to_string(c);
    row += ",-1.2345678901234567e-300";
  }
  EXPECT_EQ(read(head + "\n" + row + "\n").size(), kScopeLogMaxColumns);
  EXPECT_EQ(message(head + ",x\n"), "log.csv:1: not a pamctl log (a header of 4097 columns; at most 4096)");
  EXPECT_EQ(message(std::string(kScopeLogMaxLineChars + 1, 't')),
            "log.csv:1: not a pamctl log (a line longer than 1 MiB; a log's lines hold at most 4096 values)");
  EXPECT_EQ(message("t,q1\n" + std::string(kScopeLogMaxLineChars + 1, '0')),
            "log.csv:2: not a pamctl log (a line longer than 1 MiB; a log's lines hold at most 4096 values)");
  EXPECT_EQ(message(""), "log.csv:1: not a pamctl log (empty: no header line)");
  EXPECT_EQ(message(std::string("t,\0q", 5)), "log.csv:1: not a pamctl log (not text: contains NUL bytes)");
  EXPECT_EQ(message("q1,t\n"), "log.csv:1: not a pamctl log (its header starts with 'q1', not \"t\")");
  EXPECT_EQ(message("t,,q1\n"), "log.csv:1: column 2: empty column name");
  EXPECT_EQ(message("t,q\x1b"
                    "1\n"),
            "log.csv:1: column 2: column name 'q?1' has a control or non-ASCII character: not a pamctl log");
  EXPECT_EQ(message("t,q1\n0\n"), "log.csv:2: 1 fields, but the header (line 1) has 2 columns");
  EXPECT_EQ(message("t,q1\n0,0x1\n"), "log.csv:2: column 'q1' (column 2): '0x1' is not a number");
  EXPECT_EQ(message("t,q1\n0, 1\n"), "log.csv:2: column 'q1' (column 2): ' 1' is not a number");
  EXPECT_EQ(message("t,q1\n0,-1e400\n"), "log.csv:2: column 'q1' (column 2): '-1e400' is out of the range of a double");
  EXPECT_EQ(message("t,q1\ninf,0\n"), "log.csv:2: column 't' (column 1): time inf is not a finite number");
  // From a file: only a regular file is opened.
  EXPECT_THROW((void)read_log_signals(std::filesystem::path("/dev/zero")), InputError);
  try {
    (void)read_log_signals(std::filesystem::path("/dev/zero"));
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: log must be a regular file, but this is a character device (like /dev/zero)");
  }
}

// The command line (`run --live`, `rt --live`, `pamctl scope`): what a user types, what they get.
namespace {
pamctl::testing::Proc cli(const std::string& args) {
  return pamctl::testing::shell(std::string(PAMCTL_CLI) + " " + args + " 2>&1 </dev/null");
}
}  // namespace

TEST(LiveCli, RunLiveServesWhileItRunsAndExitsWhenDone) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-live-cli";
  std::filesystem::remove_all(dir);
  // --pace 20: a 20 s run in about a second; --bind 0.0.0.0 warns that it is open.
  const auto p =
      cli("run paper-steps --live --port 0 --pace 20 --bind 0.0.0.0 --no-plots -q -o " + (dir / "run").string());
  EXPECT_EQ(p.rc, 0) << p.out;
  EXPECT_NE(p.out.find("live scope: http://0.0.0.0:"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("warning: the live scope listens on 0.0.0.0"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("paced at 20x"), std::string::npos) << p.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "log.csv"));
  // The same with the real-time loop.
  const auto r =
      cli("rt " + std::string(PAMCTL_SOURCE_DIR) +
          "/scenarios/robustness/nominal.yaml --hardware sim --duration 2.5 --priority 0 --live --live-port 0 -q -o " +
          (dir / "rt").string());
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("live scope: http://127.0.0.1:"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

TEST(LiveCli, BadLiveInputIsRefusedBeforeAnythingIsWritten) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-live-cli-bad";
  std::filesystem::remove_all(dir);
  // A port another program holds.
  Scope holder(meta(), options());
  const std::string port = std::to_string(holder.port());
  auto p = cli("run paper-steps --live --port " + port + " -q -o " + (dir / "a").string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("--port " + port + ": cannot listen on 127.0.0.1:" + port + " (address in use)"),
            std::string::npos)
      << p.out;
  p = cli("rt paper-steps --live --live-port " + port + " --duration 2.5 --priority 0 -q -o " + (dir / "b").string());
  EXPECT_EQ(p.rc, 2) << p.out;
  // Not an address; a pace outside (0, 1000]; a rate outside [1, 10000]; no log to show.
  p = cli("run paper-steps --live --port 0 --bind not-an-address -q -o " + (dir / "c").string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("not-an-address"), std::string::npos) << p.out;
  p = cli("run paper-steps --pace 0 -q -o " + (dir / "d").string());
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("--pace"), std::string::npos) << p.out;
  p = cli("run paper-steps --live --live-rate 0.5 -q -o " + (dir / "e").string());
  EXPECT_EQ(p.rc, 2) << p.out;
  p = cli("scope " + (dir / "nothing" / "log.csv").string() + " --port 0");
  EXPECT_EQ(p.rc, 2) << p.out;
  EXPECT_NE(p.out.find("nothing/log.csv"), std::string::npos) << p.out;
  EXPECT_FALSE(std::filesystem::exists(dir));
}

// ---- issue 32: finishing, units, the offline side files and zoom windows ---------------------

TEST(LiveScope, TheLastOfMetaSamplesRowsIsSentAndSaysFinishingUntilTheEnd) {
  Scope::Meta m = meta();
  m.samples = 300;  // 0.3 s at 1 ms; 60 rows a second keep every 17th
  Scope scope(m, options(60, 50));
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  const std::size_t width = scope.meta().signals.size();
  for (int k = 0; k < 299; ++k) scope.publish(row_at(1e-3 * k, width).data());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  for (const auto& e : browser.events()) EXPECT_TRUE(e.data["finishing"].is_null()) << e.data.dump();
  scope.publish(row_at(0.299, width).data());  // the last: not on the stride, sent all the same
  ASSERT_TRUE(eventually([&] {
    for (const auto& e : browser.events())
      if (e.name == "frame" && e.data["finishing"] == "writing results") return true;
    return false;
  }));
  const auto t = all_t(browser.events());
  ASSERT_FALSE(t.empty());
  EXPECT_DOUBLE_EQ(t.back(), 0.299);
  SseClient late(scope.port());  // a browser that comes now is told at once
  ASSERT_TRUE(eventually([&] { return late.count("frame") >= 1; }));
  EXPECT_EQ(late.events().front().data["finishing"], "writing results");
  scope.finish("ok");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
  EXPECT_EQ(browser.events().back().name, "end");
}

TEST(LiveScope, FinishingFromTheNonRealTimeSideReachesTheFrames) {
  Scope scope(meta(), options(60, 50));
  SseClient browser(scope.port());
  ASSERT_TRUE(eventually([&] { return browser.count("frame") >= 1; }));
  scope.finishing("writing results");
  ASSERT_TRUE(eventually([&] {
    const auto ev = browser.events();
    return !ev.empty() && ev.back().name == "frame" && ev.back().data["finishing"] == "writing results";
  }));
  scope.finishing("something else");  // only the first counts
  scope.finish("ok");
  ASSERT_TRUE(eventually([&] { return browser.count("end") == 1; }));
  for (const auto& e : browser.events()) {
    if (e.name == "frame") {
      EXPECT_NE(e.data["finishing"], "something else");
    }
  }
}

TEST(LiveScope, MetaCarriesEveryPanelsUnits) {
  const auto u =
      signal_units({"t", "q1", "dq1", "qd1", "dqd1", "e1", "s1", "u1", "cmd.u1", "tau2", "plant.P_a1", "loop.safe"});
  EXPECT_EQ(u.at("q1"), "rad");
  EXPECT_EQ(u.at("qd1"), "rad");
  EXPECT_EQ(u.at("e1"), "rad");
  EXPECT_EQ(u.at("dq1"), "rad/s");
  EXPECT_EQ(u.at("s1"), "rad/s");
  EXPECT_EQ(u.at("u1"), "V");
  EXPECT_EQ(u.at("cmd.u1"), "V");
  EXPECT_EQ(u.at("tau2"), "N m");
  EXPECT_EQ(u.at("plant.P_a1"), "Pa");
  EXPECT_EQ(u.count("loop.safe"), 0u);
  Scope::Meta m = meta();
  m.units["u1"] = "N m";  // the caller's own wins
  Scope scope(m, options());
  httplib::Client cli("127.0.0.1", scope.port());
  const json j = json::parse(cli.Get("/meta")->body);
  EXPECT_EQ(j["units"]["q1"], "rad");
  EXPECT_EQ(j["units"]["u1"], "N m");
  EXPECT_EQ(j["units"]["u2"], "V");
}

TEST(LiveScope, OfflineReadsConfigAndMetricsBesideTheLogAndNeverFailsOnThem) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-test-live-runfiles";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto csv = dir / "log.csv";
  {
    std::ofstream out(csv);
    out << "t,q1,u1\n0,0,0\n0.001,0,0\n";
  }
  // nothing beside the log: unknown
  ScopeMeta none = read_run_meta(csv, {});
  EXPECT_EQ(none.scenario, "");
  EXPECT_EQ(none.controller, "");
  EXPECT_EQ(none.period, 0);
  EXPECT_EQ(none.safe_reason, "");
  {
    std::ofstream(dir / "config.yaml") << "name: rig-x\ncontroller:\n  type: smc\nsimulation:\n  period: 0.002\n";
    std::ofstream(dir / "metrics.json")
        << R"({"scenario":"other","controller":"SMC","supervisor":{"safe_state":true,"safe_state_time_s":6.499,"fault":"encoder 1 stuck"}})";
  }
  ScopeMeta m = read_run_meta(csv, {});
  EXPECT_EQ(m.scenario, "rig-x");  // config.yaml first
  EXPECT_EQ(m.controller, "smc");
  EXPECT_DOUBLE_EQ(m.period, 0.002);
  EXPECT_EQ(m.safe_reason, "encoder 1 stuck");
  EXPECT_DOUBLE_EQ(m.safe_time, 6.499);
  {
    Scope scope(csv, m, options());
    httplib::Client cli("127.0.0.1", scope.port());
    const json j = json::parse(cli.Get("/meta")->body);
    EXPECT_EQ(j["scenario"], "rig-x");
    EXPECT_EQ(j["safe"]["reason"], "encoder 1 stuck");
    EXPECT_EQ(j["units"]["q1"], "rad");
  }
  // malformed, a FIFO, oversized: unknown fields, no error
  std::ofstream(dir / "config.yaml") << "name: [unclosed\n";
  std::ofstream(dir / "metrics.json") << "{not json";
  ScopeMeta bad;
  EXPECT_NO_THROW(bad = read_run_meta(csv, {}));
  EXPECT_EQ(bad.scenario, "");
  std::filesystem::remove(dir / "config.yaml");
  ASSERT_EQ(mkfifo((dir / "config.yaml").c_str(), 0600), 0);
  {
    std::ofstream big(dir / "metrics.json");
    big << R"({"scenario":")" << std::string(kScopeMetricsMaxBytes, 'x') << R"("})";
  }
  EXPECT_NO_THROW(bad = read_run_meta(csv, {}));  // nothing blocks on the FIFO, nothing big is read
  EXPECT_EQ(bad.scenario, "");
  std::filesystem::remove_all(dir);
}

TEST(LiveScope, OfflineZoomWindowIsTheLogAtFullResolution) {
  const auto dir = std::filesystem::temp_directory_path() / "pamctl-test-live-window";
  std::filesystem::create_directories(dir);
  const auto csv = dir / "log.csv";
  {
    std::ofstream out(csv);
    out << "t,q1\n";
    for (int k = 0; k <= 20000; ++k) out << k << "e-3," << std::sin(1e-3 * k) << "\n";  // 20 s at 1 kHz
  }
  Scope scope(csv, {}, options());
  httplib::Client cli("127.0.0.1", scope.port());
  auto res = cli.Get("/log.csv?t0=9&t1=11");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  std::istringstream in(res->body);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,q1");
  std::vector<double> t;
  while (std::getline(in, line)) t.push_back(std::stod(line.substr(0, line.find(','))));
  ASSERT_EQ(t.size(), 2001u + 2u);  // every row of [9, 11] and the one before and after
  EXPECT_DOUBLE_EQ(t.front(), 8.999);
  EXPECT_DOUBLE_EQ(t.back(), 11.001);
  res = cli.Get("/log.csv?t0=9&t1=11&max=100");  // thinned to the view: at most about max rows
  ASSERT_TRUE(res);
  const auto rows = static_cast<std::size_t>(std::count(res->body.begin(), res->body.end(), '\n')) - 1;
  EXPECT_LE(rows, 102u);
  EXPECT_GE(rows, 50u);
  const std::string after = read_log_window(csv, 30, 40, 100);  // after the log's end: its last row
  EXPECT_EQ(after.substr(0, after.find('\n', 5) + 1).substr(0, 14), "t,q1\n20000e-3,");
  EXPECT_EQ(std::count(after.begin(), after.end(), '\n'), 2);
  std::filesystem::remove_all(dir);
}
