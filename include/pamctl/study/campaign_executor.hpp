#pragma once
/// @file campaign_executor.hpp
/// Running a campaign's runs: one run (a row), and the executors that run many (the thread pool
/// of parallel.hpp here, MPI ranks in pamctl-mpi) calling back with each row as it completes.

#include <functional>
#include <vector>

#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_rows.hpp"

namespace pamctl {

class Progress;

/// Simulates run `index` (no Lyapunov re-run, nothing written). A run that aborts, reaches the
/// safe state or whose scenario is refused is a row with that status. Throws Interrupted.
CampaignRow run_campaign_index(const Campaign& c, std::size_t index);

/// Runs the indices it is given, calling `done` with each row as it completes (from any thread,
/// one call at a time). Stops early, without error, when an interrupt is requested.
using CampaignExecutor = std::function<void(const Campaign&, const std::vector<std::size_t>& todo,
                                            const std::function<void(const CampaignRow&)>& done)>;
/// `threads` workers (0: every hardware thread) of parallel_for (parallel.hpp).
CampaignExecutor thread_executor(unsigned threads);

/// Every run of the campaign, in memory (nothing written; `pamctl reproduce`'s robustness
/// section): the rows by index. Throws Interrupted when interrupted.
std::vector<CampaignRow> run_campaign_rows(const Campaign& c, const CampaignExecutor& exec, Progress* progress);

}  // namespace pamctl
