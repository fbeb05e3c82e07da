/// @file tune_mpi.cpp
/// The tuning's MPI executor (tune_mpi.hpp): rank 0 serves each batch's (point, case) pairs to
/// the other ranks from the queue its own worker threads take from; the other ranks stay for the
/// whole tuning, idle between batches. The messages are mpi_wire.hpp's (shared with the
/// campaign's dispatcher, campaign_mpi.cpp); the points and the results travel as the doubles'
/// bytes, so every number arrives exactly.

#include "tune_mpi.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "campaign_mpi.hpp"
#include "commands/common.hpp"
#include "mpi_wire.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/parallel.hpp"

namespace pamctl::mpi {

namespace {

enum Tag : int { kReady = 11, kWork = 12, kStop = 13, kResult = 14, kInterrupted = 15, kFailed = 16 };

std::string bytes_of(const std::vector<double>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double)};
}

std::vector<double> doubles_of(const std::string& s) {
  if (s.size() % sizeof(double) != 0)
    throw std::runtime_error("a list of doubles of " + std::to_string(s.size()) + " bytes");
  std::vector<double> v(s.size() / sizeof(double));
  if (!v.empty()) std::memcpy(v.data(), s.data(), s.size());
  return v;
}

std::string result_text(std::size_t k, const tune::CaseResult& r) {
  return pack({std::to_string(k), r.status, r.reason, bytes_of({r.cost, r.saturated_share}), bytes_of(r.rmse),
               bytes_of(r.max_abs_e)});
}

tune::CaseResult parse_result(const std::vector<std::string>& parts) {
  tune::CaseResult r;
  r.status = parts.at(1);
  r.reason = parts.at(2);
  const std::vector<double> two = doubles_of(parts.at(3));
  if (two.size() != 2) throw std::runtime_error("a case result without its cost and saturated share");
  r.cost = two[0];
  r.saturated_share = two[1];
  r.rmse = doubles_of(parts.at(4));
  r.max_abs_e = doubles_of(parts.at(5));
  return r;
}

const tune::Case& case_named(const tune::Tuning& t, const std::string& name) {
  for (const auto* list : {&t.cases, &t.held_out})
    for (const auto& c : *list)
      if (c.name == name) return c;
  throw std::runtime_error("no case named '" + name + "' in the tuning");
}

// Ranks > 0: the tuning from rank 0, then the pairs it hands out until it says stop.
int tune_worker_main() {
  std::string blob;
  broadcast(blob);
  if (blob.empty()) return 0;  // rank 0 refused the tuning and says why
  const std::vector<std::string> shared = unpack(blob);
  tune::Tuning t;
  try {
    t = tune::parse_tuning(shared.at(0), shared.at(1), shared.at(2));
    if (t.fingerprint() != shared.at(3))
      throw InputError("MPI rank " + std::to_string(rank()) + " reads " + shared.at(1) +
                       " with another base scenario than rank 0 (fingerprint " + t.fingerprint() + ", rank 0's " +
                       shared.at(3) + "): every rank needs the same files");
  } catch (const std::exception& e) {
    send_text(e.what(), 0, kFailed);
    return 2;
  }
  send_text("", 0, kReady);
  for (;;) {
    const MPI_Status st = wait_message(0);
    const std::string text = recv_text(st);
    if (st.MPI_TAG == kStop) return 0;
    std::string k = "?";
    try {
      const std::vector<std::string> work = unpack(text);
      k = work.at(0);
      const tune::CaseResult r = tune::run_case(t, case_named(t, work.at(1)), doubles_of(work.at(2)));
      send_text(result_text(std::stoull(k), r), 0, kResult);
    } catch (const Interrupted&) {
      send_text("", 0, kInterrupted);
      return cli::kExitInterrupted;
    } catch (const std::exception& e) {
      send_text("rank " + std::to_string(rank()) + ", pair " + k + " of the batch: " + e.what(), 0, kFailed);
      return 1;
    }
  }
}

// Rank 0's side: every other rank's state, the batches handed out, every rank released at the end.
class Pool {
 public:
  Pool() : state_(static_cast<std::size_t>(size()), State::Unready) { state_[0] = State::Gone; }
  ~Pool() { release(); }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  // The tuning's text to every rank (its directory resolves `base:` there as here).
  void share(const tune::Tuning& t, const std::filesystem::path& file) {
    const std::filesystem::path dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
    std::string blob = pack({t.file_text, t.source, dir.string(), t.fingerprint()});
    broadcast(blob);
    shared_ = true;
  }

  tune::CaseExecutor executor(unsigned local_threads) {
    return [this, local_threads](const tune::Tuning& t, const std::vector<std::vector<double>>& points) {
      return run_batch(t, points, std::max(1u, local_threads));
    };
  }

 private:
  enum class State { Unready, Idle, Busy, Gone };

  std::vector<tune::CaseResult> run_batch(const tune::Tuning& t, const std::vector<std::vector<double>>& points,
                                          unsigned local_threads);
  void hand_out(const tune::Tuning& t, const std::vector<std::vector<double>>& points, WorkQueue& q, bool& drained);
  void receive(const MPI_Status& st, std::vector<tune::CaseResult>& results, WorkQueue& q);
  [[nodiscard]] std::size_t count(State s) const {
    return static_cast<std::size_t>(std::count(state_.begin(), state_.end(), s));
  }
  void release();

  std::vector<State> state_;  ///< per rank (rank 0: Gone, it is the dispatcher)
  bool shared_ = false;
};

// Each idle rank gets the next pair of the queue (its index, the case's name, the point).
void Pool::hand_out(const tune::Tuning& t, const std::vector<std::vector<double>>& points, WorkQueue& q,
                    bool& drained) {
  const std::size_t nc = t.cases.size();
  for (std::size_t r = 1; r < state_.size() && !drained; ++r) {
    if (state_[r] != State::Idle) continue;
    const std::size_t k = q.take();
    if (k >= q.count()) {
      drained = true;
      break;
    }
    send_text(pack({std::to_string(k), t.cases[k % nc].name, bytes_of(points[k / nc])}), static_cast<int>(r), kWork);
    state_[r] = State::Busy;
  }
}

// One message from a rank: ready, a result (stored by its index), interrupted or failed.
void Pool::receive(const MPI_Status& st, std::vector<tune::CaseResult>& results, WorkQueue& q) {
  const std::string text = recv_text(st);
  const auto from = static_cast<std::size_t>(st.MPI_SOURCE);
  const std::string who = "MPI rank " + std::to_string(from);
  switch (st.MPI_TAG) {
    case kReady:
      state_[from] = State::Idle;
      break;
    case kResult:
      state_[from] = State::Idle;
      try {
        const std::vector<std::string> parts = unpack(text);
        const std::size_t k = std::stoull(parts.at(0));
        if (k >= results.size()) throw std::runtime_error("pair " + parts.at(0) + " is not in the batch");
        results[k] = parse_result(parts);
      } catch (const std::exception& e) {
        q.fail(std::make_exception_ptr(std::runtime_error(who + " sent a malformed result: " + e.what())));
      }
      break;
    case kInterrupted:  // its pair is lost: the tuning stops as interrupted (resumable)
      state_[from] = State::Gone;
      q.fail(std::make_exception_ptr(Interrupted(who + " was interrupted")));
      break;
    default:  // kFailed
      state_[from] = State::Gone;
      q.fail(std::make_exception_ptr(std::runtime_error(who + ": " + text)));
      break;
  }
}

std::vector<tune::CaseResult> Pool::run_batch(const tune::Tuning& t, const std::vector<std::vector<double>>& points,
                                              unsigned local_threads) {
  const std::size_t nc = t.cases.size();
  std::vector<tune::CaseResult> results(points.size() * nc);
  WorkQueue q(results.size());  // shared by rank 0's worker threads and the other ranks
  const auto run_local = [&](std::size_t k, unsigned) {
    results[k] = tune::run_case(t, t.cases[k % nc], points[k / nc]);
  };
  // The dispatcher: this (the main) thread is the only one that calls MPI. It ends when no rank
  // runs a pair of this batch and none can take one (the queue drained, or no rank left to
  // become ready); rank 0's workers run the rest.
  const auto dispatch = [&] {
    bool drained = false;
    Backoff pause(std::chrono::microseconds(50), std::chrono::microseconds(2000));
    for (;;) {
      hand_out(t, points, q, drained);
      if (count(State::Busy) == 0 && (drained || count(State::Unready) == 0)) return;
      MPI_Status st;
      if (!probe_message(MPI_ANY_SOURCE, st)) {
        pause.sleep();
        continue;
      }
      pause.reset();
      receive(st, results, q);
    }
  };
  run_workers(q, local_threads, run_local, dispatch);
  return results;
}

// Every rank still there is told to stop (a rank not yet ready first says it is, or that it failed).
void Pool::release() {
  if (!shared_) {
    std::string none;
    broadcast(none);
    return;
  }
  for (std::size_t r = 1; r < state_.size(); ++r) {
    while (state_[r] == State::Unready || state_[r] == State::Busy) {
      const MPI_Status st = wait_message(static_cast<int>(r));
      (void)recv_text(st);
      state_[r] = st.MPI_TAG == kReady || st.MPI_TAG == kResult ? State::Idle : State::Gone;
    }
    if (state_[r] == State::Idle) send_text("", static_cast<int>(r), kStop);
    state_[r] = State::Gone;
  }
}

}  // namespace

}  // namespace pamctl::mpi

namespace pamctl::cli {

int tune_over_mpi(const TuneArgs& a, Progress& progress) {
  if (mpi::rank() > 0) return a.list ? kExitOk : mpi::tune_worker_main();
  if (a.list) return list_algorithms();
  mpi::Pool pool;  // every worker rank is released, whatever happens here
  const tune::Tuning t = read_tuning(a);
  tune::TuneOptions o = tune_options(a, t, progress);
  pool.share(t, a.file);
  o.executor = pool.executor(a.options.threads);
  return tune_outcome(a, o, tune::run_tuning(t, o));
}

}  // namespace pamctl::cli
