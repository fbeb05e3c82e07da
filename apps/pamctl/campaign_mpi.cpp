/// @file campaign_mpi.cpp
/// The campaign's MPI executor (campaign_mpi.hpp): a dynamic queue served by rank 0.

#include "campaign_mpi.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "mpi_wire.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/parallel.hpp"

namespace pamctl::mpi {

namespace {

enum Tag : int { kReady = 1, kWork = 2, kStop = 3, kResult = 4, kInterrupted = 5, kFailed = 6 };

}  // namespace

// mpi_wire.hpp's messages.
void send_text(const std::string& s, int to, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

std::string recv_text(const MPI_Status& st) {
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  std::string s(static_cast<std::size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return s;
}

namespace {

// Waits for `req` without spinning. Open MPI's blocking calls poll at full speed: a rank waiting
// in MPI_Bcast, MPI_Recv or MPI_Finalize takes a core from the ranks still working (on a 2-core
// machine, from rank 0's check or its worker). Back-off from 20 µs to 1 ms.
void wait_asleep(MPI_Request& req) {
  Backoff pause(std::chrono::microseconds(20), std::chrono::microseconds(1000));
  for (int done = 0;;) {
    MPI_Test(&req, &done, MPI_STATUS_IGNORE);
    if (done) return;
    pause.sleep();
  }
}

}  // namespace

// The campaign as one broadcast: four length-prefixed strings (empty: nothing to run).
void broadcast(std::string& blob) {
  std::uint64_t n = blob.size();
  MPI_Request req = MPI_REQUEST_NULL;
  MPI_Ibcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD, &req);
  wait_asleep(req);
  blob.resize(n);
  if (n) {
    MPI_Ibcast(blob.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD, &req);
    wait_asleep(req);
  }
}

std::string pack(const std::vector<std::string>& parts) {
  std::string b;
  for (const auto& p : parts) b += std::to_string(p.size()) + ":" + p;
  return b;
}

std::vector<std::string> unpack(const std::string& b) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < b.size();) {
    const std::size_t colon = b.find(':', i);
    const std::size_t n = std::stoull(b.substr(i, colon - i));
    out.push_back(b.substr(colon + 1, n));
    i = colon + 1 + n;
  }
  return out;
}

namespace {

// Indices handed to a worker rank ahead of its rows: it starts its next run as soon as it has
// sent a row, without waiting for the dispatcher to wake up and answer (the answer is for the run
// after). 180 rig runs on 2 ranks, scripts/campaign-efficiency.sh: see docs/campaigns.md.
constexpr int kAhead = 2;

}  // namespace

bool probe_message(int source, MPI_Status& st) {
  int flag = 0;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
  return flag != 0;
}

MPI_Status wait_message(int source) {
  Backoff pause(std::chrono::microseconds(20), std::chrono::microseconds(1000));
  for (MPI_Status st;; pause.sleep())
    if (probe_message(source, st)) return st;
}

Session::Session(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
}
Session::~Session() {
  // Every rank waits for the others asleep (a rank done early would otherwise spin in
  // MPI_Finalize while rank 0 still runs and writes the result), then finalizes.
  MPI_Request req = MPI_REQUEST_NULL;
  MPI_Ibarrier(MPI_COMM_WORLD, &req);
  wait_asleep(req);
  MPI_Finalize();
}

int rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int size() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

int worker_main() {
  std::string blob;
  broadcast(blob);
  if (blob.empty()) return 0;  // rank 0 refused the campaign and says why
  const auto parts = unpack(blob);
  const std::filesystem::path base_dir = parts[3];
  Campaign c;
  try {
    // Rank 0 has checked this campaign's support against this base already: not again here
    // (0.3 s for rig-robustness.yaml before this rank's first run).
    c = parse_campaign_with_base(parts[0], parts[1], base_dir, &parts[2], &base_dir, {1, false});
  } catch (const std::exception& e) {
    send_text(e.what(), 0, kFailed);
    return 2;
  }
  send_text("", 0, kReady);
  for (;;) {  // up to kAhead indices are on their way: the next one is usually here already
    const MPI_Status next = wait_message(0);
    MPI_Status st;
    std::uint64_t index = 0;
    MPI_Recv(&index, 1, MPI_UINT64_T, 0, next.MPI_TAG, MPI_COMM_WORLD, &st);
    if (st.MPI_TAG == kStop) return 0;
    try {
      const CampaignRow row = run_campaign_index(c, static_cast<std::size_t>(index));
      send_text(campaign_csv_row(c, row), 0, kResult);
    } catch (const Interrupted&) {
      send_text("", 0, kInterrupted);
      return 130;
    } catch (const std::exception& e) {
      send_text(std::string("rank ") + std::to_string(rank()) + ", run " + std::to_string(index) + ": " + e.what(), 0,
                kFailed);
      return 1;
    }
  }
}

WorkerPool::WorkerPool() : waiting_(size() - 1) {}

void WorkerPool::share(const Campaign& c) {
  std::string blob = pack({c.file_text, c.source, c.base_yaml, c.base_dir.string()});
  broadcast(blob);
  shared_ = true;
}

WorkerPool::~WorkerPool() {
  if (!shared_) {
    std::string none;
    broadcast(none);
    return;
  }
  // Release every rank still asking for work (rank 0 ended without handing out runs).
  while (waiting_ > 0) {
    MPI_Status st;
    MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    (void)recv_text(st);
    if (st.MPI_TAG == kReady || st.MPI_TAG == kResult) {
      const std::uint64_t none = 0;
      MPI_Send(&none, 1, MPI_UINT64_T, st.MPI_SOURCE, kStop, MPI_COMM_WORLD);
    }
    --waiting_;
  }
}

CampaignExecutor WorkerPool::executor(unsigned local_threads) {
  return [this, local_threads](const Campaign& c, const std::vector<std::size_t>& todo,
                               const std::function<void(const CampaignRow&)>& done) {
    WorkQueue q(todo.size());  // shared by rank 0's worker threads and the other ranks
    std::mutex mu;             // done: one call at a time
    const auto run_local = [&](std::size_t k, unsigned) {
      const CampaignRow row = run_campaign_index(c, todo[k]);
      std::lock_guard lk(mu);
      done(row);
    };
    // The dispatcher: this (the main) thread is the only one that calls MPI. It polls (a blocking
    // probe would spin a core that rank 0's workers use) with a back-off from 50 µs to 2 ms; each
    // worker rank holds kAhead indices, so it does not wait for the dispatcher's answer between
    // two runs, and the dispatcher's wake-ups cost rank 0's workers little.
    std::vector<int> ahead(static_cast<std::size_t>(size()), 0);  // per rank: indices out, rows not back
    const auto hand_out = [&](int to) {                           // false: no index left
      const std::size_t k = q.take();
      if (k >= q.count()) return false;
      const std::uint64_t index = todo[k];
      MPI_Send(&index, 1, MPI_UINT64_T, to, kWork, MPI_COMM_WORLD);
      ++ahead[static_cast<std::size_t>(to)];
      return true;
    };
    const auto dispatch = [&] {
      Backoff pause(std::chrono::microseconds(50), std::chrono::microseconds(2000));
      while (waiting_ > 0) {
        MPI_Status st;
        if (!probe_message(MPI_ANY_SOURCE, st)) {
          pause.sleep();
          continue;
        }
        pause.reset();
        const std::string text = recv_text(st);
        const int from = st.MPI_SOURCE;
        if (st.MPI_TAG == kInterrupted || st.MPI_TAG == kFailed) {
          --waiting_;
          if (st.MPI_TAG == kFailed) q.fail(std::make_exception_ptr(std::runtime_error("MPI worker failed: " + text)));
          continue;
        }
        if (st.MPI_TAG == kResult) {
          --ahead[static_cast<std::size_t>(from)];
          try {
            const CampaignRow row = parse_campaign_row(c, text, "the row from MPI rank " + std::to_string(from));
            std::lock_guard lk(mu);
            done(row);
          } catch (...) {
            q.fail(std::current_exception());
          }
        }
        for (int n = st.MPI_TAG == kReady ? kAhead : 1; n > 0 && hand_out(from); --n) {
        }
        if (ahead[static_cast<std::size_t>(from)] == 0) {  // nothing left for it and all its rows back
          const std::uint64_t none = 0;
          MPI_Send(&none, 1, MPI_UINT64_T, from, kStop, MPI_COMM_WORLD);
          --waiting_;
        }
      }
    };
    try {
      run_workers(q, std::max(1u, local_threads), run_local, dispatch);
    } catch (const Interrupted&) {
      // An interrupt ends the work without error (the runs in progress are dropped).
    }
  };
}

}  // namespace pamctl::mpi
