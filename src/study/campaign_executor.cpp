/// @file campaign_executor.cpp
/// Running a campaign's runs (campaign_executor.hpp): one run simulated into its row, and the
/// thread executor (parallel.hpp's pool).

#include "pamctl/study/campaign_executor.hpp"

#include <algorithm>
#include <mutex>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/study/campaign_fdi.hpp"
#include "pamctl/study/campaign_sampling.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {

CampaignRow run_campaign_index(const Campaign& c, std::size_t index) {
  const CampaignRunId id = campaign_run_id(c, index);
  CampaignRow row;
  row.index = index;
  row.grid = id.grid;
  row.sample = id.sample;
  row.controller = c.controllers[id.controller];
  for (const auto& kv : campaign_settings(c, index)) row.values.push_back(kv.second);
  try {
    const Scenario sc = campaign_scenario(c, index);
    const RunOutcome r = simulate_scenario(sc, false);
    row.status = r.sim.aborted ? "aborted" : r.sim.safe_state ? "safe state" : "ok";
    row.reason = r.sim.aborted ? r.sim.abort_reason : r.sim.safe_state ? r.sim.fault_reason : "";
    for (const auto& j : r.metrics.joints) {
      row.rmse.push_back(j.rmse);
      row.max_abs_e.push_back(j.max_abs_e);
      row.total_variation.push_back(j.total_variation);
      row.energy.push_back(j.energy);
    }
    row.saturated_share =
        r.sim.steps ? static_cast<double>(r.sim.saturated_samples) / static_cast<double>(r.sim.steps) : 0.0;
    if (c.fdi) campaign_fill_fdi(c, index, &r, row);
  } catch (const Interrupted&) {
    throw;
  } catch (const InputError& e) {  // a drawn value the scenario refuses: a result, kept
    row.status = "error";
    row.reason = e.what();
  } catch (const NumericalError& e) {
    row.status = "aborted";
    row.reason = e.what();
  }
  if (c.fdi && row.fault.empty()) campaign_fill_fdi(c, index, nullptr, row);  // aborted, refused: the fault texts
  for (char& ch : row.reason)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return row;
}

CampaignExecutor thread_executor(unsigned threads) {
  return [threads](const Campaign& c, const std::vector<std::size_t>& todo,
                   const std::function<void(const CampaignRow&)>& done) {
    std::mutex mu;  // done: one call at a time
    try {
      parallel_for(todo.size(), threads, [&](std::size_t k, unsigned) {
        const CampaignRow row = run_campaign_index(c, todo[k]);
        std::lock_guard lk(mu);
        done(row);
      });
    } catch (const Interrupted&) {
      // An interrupt ends the work without error (the run in progress is dropped).
    }
  };
}

std::vector<CampaignRow> run_campaign_rows(const Campaign& c, const CampaignExecutor& exec, Progress* progress) {
  std::vector<std::size_t> all(c.run_count());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::vector<CampaignRow> rows;
  std::size_t failures = 0;
  if (progress) progress->begin("campaign " + c.name, static_cast<double>(all.size()), "runs");
  exec(c, all, [&](const CampaignRow& r) {
    rows.push_back(r);
    failures += r.status != "ok" ? 1 : 0;
    if (progress) progress->advance(std::to_string(failures) + " failed");
  });
  if (progress) progress->end(rows.size() == all.size());
  throw_if_interrupted();
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return rows;
}

}  // namespace pamctl
