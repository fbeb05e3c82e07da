#pragma once
/// @file campaign_mpi.hpp
/// `mpirun -np K pamctl-mpi campaign FILE -o DIR` (docs/campaigns.md): rank 0 reads and checks the
/// campaign, sends it to every rank (which read it without checking it again), hands out run
/// indices from a dynamic queue (each rank holds two: it sends a row and starts the next run at
/// once, the answer to its row is the run after), runs some itself on its own worker threads, and
/// writes the journal and the result exactly as the threaded campaign does. A rank that waits
/// (for the campaign, an index, the others at the end) sleeps instead of spinning in Open MPI's
/// blocking calls. Only this binary links MPI; the library and the plain `pamctl` do not.

#include <memory>

#include "pamctl/study/campaign.hpp"

namespace pamctl::mpi {

/// MPI_Init_thread (MPI_THREAD_FUNNELED: only the main thread calls MPI) .. MPI_Finalize.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

[[nodiscard]] int rank();
[[nodiscard]] int size();

/// Ranks > 0: receive the campaign, run what rank 0 hands out, return the exit status.
int worker_main();

/// Rank 0's side. share() sends the campaign to every rank; executor() is the campaign's
/// executor. The destructor releases every rank still waiting (also when rank 0 failed before
/// or without running anything: a refused target, a finished campaign).
class WorkerPool {
 public:
  WorkerPool();
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  void share(const Campaign& c);
  [[nodiscard]] CampaignExecutor executor(unsigned local_threads);

 private:
  bool shared_ = false;
  int waiting_ = 0;  ///< worker ranks not yet told to stop
};

}  // namespace pamctl::mpi
