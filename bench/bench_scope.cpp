// The live scope's publish() (issue 22): what the control thread pays a sample for streaming its
// log row, with no browser and with one browser reading /stream (a raw socket on a thread). Two
// joints (9 columns) at a 1 ms period; rate:1000 keeps every sample, rate:60 the default (one in
// 17). The ring fills while the benchmark loops far faster than the consumer's 60 frames a second
// drain it, so most kept rows take the "full, count a drop" path, as they would when the scope
// falls behind. Run:
//   build/bench/pamctl_bench --benchmark_filter=ScopePublish
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pamctl/live/scope.hpp"

using namespace pamctl::live;

namespace {

/// A browser that reads /stream until the server closes it.
class Reader {
 public:
  explicit Reader(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    const std::string req = "GET /stream HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (send(fd_, req.data(), req.size(), 0) != static_cast<ssize_t>(req.size())) return;
    thread_ = std::thread([this] {
      char buf[1 << 14];
      while (recv(fd_, buf, sizeof buf, 0) > 0) {
      }
    });
  }
  ~Reader() {
    shutdown(fd_, SHUT_RDWR);
    if (thread_.joinable()) thread_.join();
    close(fd_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

 private:
  int fd_ = -1;
  std::thread thread_;
};

void BM_ScopePublish(benchmark::State& state) {
  ScopeMeta meta;
  meta.dof = 2;
  meta.period = 1e-3;
  meta.signals = {"t", "q1", "q2", "qd1", "qd2", "u1", "u2", "e1", "e2"};
  ScopeOptions opt;
  opt.port = 0;
  opt.rate_hz = static_cast<double>(state.range(1));
  Scope scope(meta, opt);
  std::unique_ptr<Reader> reader;
  if (state.range(0) != 0) {
    reader = std::make_unique<Reader>(scope.port());
    for (int i = 0; i < 500 && scope.stats().streams == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (scope.stats().streams == 0) state.SkipWithError("the reader did not connect");
  }
  std::vector<double> row(meta.signals.size(), 0.5);
  for (auto _ : state) {
    row[0] += meta.period;
    scope.publish(row.data());
    benchmark::ClobberMemory();
  }
  const ScopeStats s = scope.stats();
  state.counters["dropped"] = static_cast<double>(s.rows_dropped);
  state.counters["sent"] = static_cast<double>(s.rows_sent);
}
BENCHMARK(BM_ScopePublish)->ArgNames({"client", "rate"})->ArgsProduct({{0, 1}, {1000, 60}});

}  // namespace
