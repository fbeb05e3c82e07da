#pragma once
/// @file campaign.hpp
/// `pamctl campaign FILE` and `pamctl campaign merge SHARD...` (study/campaign.hpp,
/// docs/campaigns.md). What runs a campaign's runs is the executable's: `pamctl` runs them on this
/// process's threads; `pamctl-mpi` hands them out over MPI (apps/pamctl/start_mpi.cpp sets its
/// runner with set_campaign_runner before the app is built).

#include <string>
#include <vector>

#include "pamctl/study/campaign.hpp"
#include "pamctl/study/progress.hpp"

namespace pamctl::cli {

/// The command line of `campaign` (and `merge`); `options` holds CampaignOptions' own flags.
struct CampaignArgs {
  std::string file, shard, out;
  std::vector<std::string> merge;  ///< merge: the shard folders
  unsigned threads = 0;            ///< --threads; 0: not given
  bool quiet = false;
  CampaignOptions options;
};

/// How `campaign FILE` runs (merge aside): --threads' help, and the run itself, which reads the
/// campaign, runs it with `progress` and returns the exit status (campaign_outcome).
struct CampaignRunner {
  const char* threads_help;
  int (*run)(const CampaignArgs& a, Progress& progress);
};
/// The runner add_campaign declares and runs (default: this process's threads).
void set_campaign_runner(const CampaignRunner& runner);

/// The campaign file named on the command line (InputError when none is).
[[nodiscard]] Campaign read_campaign(const CampaignArgs& a);
/// a.options with the output folder (-o, or results/<name>) and --shard I/N (InputError when malformed).
[[nodiscard]] CampaignOptions campaign_options(const CampaignArgs& a, const std::string& name);
/// The outcome on stdout (stderr when interrupted: how to continue it with `again`); the exit status.
int campaign_outcome(const CampaignReport& r, const CampaignOptions& o, const std::string& again);

}  // namespace pamctl::cli
