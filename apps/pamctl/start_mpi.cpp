/// @file start_mpi.cpp
/// `pamctl-mpi`'s start (start.hpp): MPI's session for the whole process, `campaign FILE`'s
/// runs handed out over MPI (campaign_mpi.hpp) and `tune FILE`'s batches too (tune_mpi.hpp)
/// instead of run on this process's threads.

#include <memory>

#include "campaign_mpi.hpp"
#include "commands/campaign.hpp"
#include "start.hpp"
#include "tune_mpi.hpp"

namespace pamctl::cli {

namespace {

/// Rank 0 reads the campaign, shares it and hands out its runs, running some itself on --threads
/// worker threads (default 1); every other rank runs what it is handed.
int run_over_mpi(const CampaignArgs& a, Progress& progress) {
  if (mpi::rank() > 0) return mpi::worker_main();
  mpi::WorkerPool pool;  // every worker rank is released, whatever happens here
  const Campaign camp = read_campaign(a);
  CampaignOptions o = campaign_options(a, camp.name);
  o.progress = &progress;
  pool.share(camp);
  const CampaignReport r = run_campaign(camp, o, pool.executor(a.threads ? a.threads : 1));
  return campaign_outcome(r, o, "mpirun ... pamctl-mpi campaign " + a.file);
}

}  // namespace

std::shared_ptr<void> start_tool(int* argc, char*** argv) {
  auto session = std::make_shared<mpi::Session>(argc, argv);
  set_campaign_runner(
      {"worker threads on rank 0 beside its dispatcher (default 1; every other rank runs one)", run_over_mpi});
  set_tune_runner(
      {"worker threads on rank 0 beside its dispatcher (default 1; every other rank runs one)", tune_over_mpi});
  return session;
}

}  // namespace pamctl::cli
