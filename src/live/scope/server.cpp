/// @file server.cpp
/// The live scope's server side (impl.hpp): cpp-httplib's server on a background thread, its
/// routes (the embedded page, /meta, /stream in live mode, /log.csv offline), one Server-Sent
/// Events stream per browser on the server's worker threads, start and stop.

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "../assets.hpp"
#include "impl.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fdi/isolation.hpp"

namespace pamctl::live {

using namespace scope_detail;
using nlohmann::json;

namespace {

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

}  // namespace

std::string Scope::Impl::start_stream(Stream& s) {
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
  return frame_event(make_frame(seq, rows.data(), rows.size() / width, width, st), 0);
}

bool Scope::Impl::stream_step(Stream& s, httplib::DataSink& sink) {
  std::string out;
  bool end = false;
  if (!s.started) {
    out = start_stream(s);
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
      if (end) out = end_event(end_status);
    }
    std::string frames_text;
    for (const auto& f : todo) frames_text += frame_event(*f, s.dropped);
    out.insert(0, frames_text);
  }
  if (!out.empty() && !sink.write(out.data(), out.size())) return false;
  if (end) sink.done();
  return true;
}

Scope::Impl::StreamCount::StreamCount(Impl* i) : impl(i) {
  std::lock_guard lk(impl->mu);
  ++impl->stats.streams;
}

Scope::Impl::StreamCount::~StreamCount() {
  {
    std::lock_guard lk(impl->mu);
    --impl->stats.streams;
  }
  impl->frames_cv.notify_all();
}

std::string Scope::Impl::meta_json() const {
  json j{{"mode", meta.mode},        {"scenario", meta.scenario}, {"controller", meta.controller},
         {"dof", meta.dof},          {"period", meta.period},     {"rate_hz", opt.rate_hz},
         {"frame_hz", opt.frame_hz}, {"signals", meta.signals},   {"units", meta.units}};
  if (!live && !meta.safe_reason.empty()) j["safe"] = {{"reason", meta.safe_reason}, {"time", meta.safe_time}};
  if (const auto columns = fdi_column_thresholds(meta.fdi, meta.signals); !columns.empty()) {
    json components = json::array();  // in fdi::Component's order: fdi.alarm is the index
    for (auto c = fdi::Component::None; c <= fdi::Component::Coupling;
         c = static_cast<fdi::Component>(static_cast<int>(c) + 1))
      components.push_back(fdi::to_string(c));
    j["fdi"] = {{"threshold",
                 {{"encoder", meta.fdi.encoder_threshold},
                  {"chamber", meta.fdi.chamber_threshold},
                  {"torque", meta.fdi.torque_threshold}}},
                {"columns", columns},
                {"components", std::move(components)}};
  }
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

void Scope::Impl::routes() {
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
    server.Get("/log.csv",
               [this](const httplib::Request& req, httplib::Response& res) { serve_log(log_csv, req, res); });
  }
}

void Scope::Impl::start() {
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
    throw InputError(opt.port_option + " " + std::to_string(port) + ": the server on " + opt.bind + " stopped at once");
  }
  if (live) consumer = std::thread([this] { consume(); });
}

void Scope::Impl::stop() {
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

}  // namespace pamctl::live
