/// @file campaign_run.cpp
/// `pamctl campaign` (campaign_run.hpp): the runs of a campaign (or of a shard) into a resumable
/// job folder (job_folder.hpp: state, journal, resume), then the finished result. docs/campaigns.md.

#include "pamctl/study/campaign_run.hpp"

#include <algorithm>
#include <chrono>
#include <set>

#include "campaign_result.hpp"
#include "job_folder.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/progress.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

using namespace campaign_detail;

// What is at the target: nothing, an earlier (complete or interrupted) result of this campaign.
// Returns the rows of an interrupted one being resumed; `rep` says when it is complete already.
std::vector<CampaignRow> rows_before(const Campaign& c, const CampaignOptions& opt, CampaignReport& rep) {
  const bool complete =
      check_job_target(opt.out, kCampaignJob, c.fingerprint(), opt.resume, opt.force, [&](const nlohmann::json& st) {
        const auto shard = st.at("shard").get<std::size_t>();
        const auto shards = st.at("shards").get<std::size_t>();
        (void)st.at("campaign").get<std::string>();
        if (shard != opt.shard || shards != opt.shards)
          throw InputError(opt.out.string() + ": holds shard " + std::to_string(shard) + "/" + std::to_string(shards) +
                           ", not " + std::to_string(opt.shard) + "/" + std::to_string(opt.shards));
      });
  std::vector<CampaignRow> rows;
  if (complete) {
    rep.complete = true;
    rep.skipped = rep.done = rep.total;
  } else if (opt.resume) {
    rows = read_rows(c, opt.out / kJobJournal, true);
    std::set<std::size_t> seen;
    for (const auto& r : rows) {
      if (r.index % opt.shards != opt.shard || !seen.insert(r.index).second)
        throw InputError((opt.out / kJobJournal).string() + ": run " + std::to_string(r.index) +
                         " is twice in the journal or not in this shard");
    }
  }
  return rows;
}

}  // namespace

CampaignReport run_campaign(const Campaign& c, const CampaignOptions& opt, const CampaignExecutor& exec) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.shards == 0 || opt.shard >= opt.shards)
    throw InputError("--shard " + std::to_string(opt.shard) + "/" + std::to_string(opt.shards) +
                     ": I/N with 0 ≤ I < N");
  CampaignReport rep;
  std::vector<std::size_t> mine;
  for (std::size_t i = opt.shard; i < c.run_count(); i += opt.shards) mine.push_back(i);
  rep.total = mine.size();
  std::vector<CampaignRow> rows = rows_before(c, opt, rep);
  if (rep.complete) return rep;
  std::set<std::size_t> done_before;
  for (const auto& r : rows) done_before.insert(r.index);
  rep.skipped = rows.size();
  for (const auto& r : rows) rep.failed += failed(r) ? 1 : 0;

  throw_if_interrupted();  // before anything is written
  JobFolder job(opt.out, opt.force || opt.resume, kCampaignJob, c.name);
  write_inputs(c, job.path());
  std::vector<std::string> kept;
  for (const auto& r : rows) kept.push_back(campaign_csv_row(c, r));
  job.start_journal(campaign_csv_header(c), kept);

  std::vector<std::size_t> todo;
  for (const std::size_t i : mine)
    if (!done_before.count(i)) todo.push_back(i);
  if (opt.progress)
    opt.progress->begin(
        "campaign " + c.name +
            (opt.shards > 1 ? " shard " + std::to_string(opt.shard) + "/" + std::to_string(opt.shards) : std::string()),
        static_cast<double>(todo.size()), "runs");
  // The staging folder as a resumable result (its state says incomplete; the journal is appended
  // a whole row at a time): once a run is journaled, a second Ctrl-C keeps it.
  job.write_state(state_text(c, opt, false, rows.size()));
  exec(c, todo, [&](const CampaignRow& r) {
    job.append(campaign_csv_row(c, r));
    rows.push_back(r);
    rep.failed += failed(r) ? 1 : 0;
    if (opt.progress) opt.progress->advance(std::to_string(rep.failed) + " failed");
  });
  const std::size_t ran = rows.size() - rep.skipped;
  if (opt.progress) opt.progress->end(ran == todo.size());  // at an interrupt: the runs done
  job.close_journal();
  rep.done = rows.size();
  // Interrupted before a run was done: nothing to keep (the staging folder goes, the target stays
  // as it was).
  if (ran == 0 && !todo.empty() && interrupt_requested()) throw Interrupted("interrupted before the first run ended");

  // Interrupted (or the last run was cut short): keep what is done as a resumable result.
  const auto keep_incomplete = [&] {
    for (const char* f : {kRuns, "summary.md", "summary.csv", "summary_faults.csv", "summary_false_alarms.csv"})
      fs::remove(job.path() / f);
    for (const char* d : {"figures", "worst"}) fs::remove_all(job.path() / d);
    job.keep_incomplete(state_text(c, opt, false, rows.size()));
    rep.complete = false;
  };
  if (rows.size() < mine.size()) {
    keep_incomplete();
  } else {
    try {
      rep.table = write_complete(c, rows, job.path(), opt);
      job.complete(state_text(c, opt, true, rows.size()));
      rep.complete = true;
    } catch (const Interrupted&) {
      keep_incomplete();  // every run is in the journal: --resume only writes the summary
    }
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text, const std::string& what) {
  const auto slash = text.find('/');
  const auto whole = [](const std::string& t) {
    return !t.empty() && t.size() < 10 &&
           std::all_of(t.begin(), t.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  };
  const std::string i = text.substr(0, slash), n = slash == std::string::npos ? "" : text.substr(slash + 1);
  if (slash == std::string::npos || !whole(i) || !whole(n) || std::stoul(n) == 0 || std::stoul(i) >= std::stoul(n))
    throw InputError(what + ": I/N with whole numbers 0 <= I < N, e.g. 0/4 (got '" + text + "')");
  return {std::stoul(i), std::stoul(n)};
}

}  // namespace pamctl
