#pragma once
/// @file campaign_mpi.hpp
/// `mpirun -np K pamctl-mpi campaign FILE -o DIR` (docs/campaigns.md): rank 0 reads the campaign,
/// sends it to every rank, hands out run indices one at a time (a dynamic queue: a rank asks for
/// the next run when it has sent its last row), runs some itself on its own worker threads, and
/// writes the journal and the result exactly as the threaded campaign does. Only this binary
/// links MPI; the library and the plain `pamctl` do not.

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
