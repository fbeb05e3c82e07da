/// @file campaign_result.cpp
/// A campaign's result folder (campaign_result.hpp): state, rows and the finished result.

#include "campaign_result.hpp"

#include <algorithm>
#include <map>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/campaign_plot.hpp"
#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/campaign_sampling.hpp"
#include "pamctl/study/campaign_summary.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/run.hpp"

namespace fs = std::filesystem;

namespace pamctl::campaign_detail {

namespace {

constexpr std::size_t kMaxLine = 1u << 20;

std::string rows_csv(const Campaign& c, std::vector<CampaignRow> rows) {
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  std::string s = campaign_csv_header(c) + "\n";
  for (const auto& r : rows) s += campaign_csv_row(c, r) + "\n";
  return s;
}

std::string g3(double v) { return format_number(v, 3); }

// Worst first: aborted, refused, safe state, then the largest worst-joint max |e|; ties: the
// lowest run index.
bool worse(const CampaignRow& a, const CampaignRow& b) {
  const auto rank = [](const CampaignRow& r) {
    return r.status == "aborted" ? 3 : r.status == "error" ? 2 : r.status == "safe state" ? 1 : 0;
  };
  if (rank(a) != rank(b)) return rank(a) > rank(b);
  const double ea = campaign_worst_joint(a.max_abs_e), eb = campaign_worst_joint(b.max_abs_e);
  if (ea != eb) return ea > eb;
  return a.index < b.index;
}

}  // namespace

nlohmann::ordered_json state_json(const Campaign& c, const CampaignOptions& opt, bool complete, std::size_t rows) {
  nlohmann::ordered_json j;
  j["campaign"] = c.name;
  j["fingerprint"] = c.fingerprint();
  j["complete"] = complete;
  j["shard"] = opt.shard;
  j["shards"] = opt.shards;
  j["runs_total"] = c.run_count();
  j["runs_here"] = rows;
  j["base_dir"] = c.base_dir.string();
  return j;
}

std::string state_text(const Campaign& c, const CampaignOptions& opt, bool complete, std::size_t rows) {
  return state_json(c, opt, complete, rows).dump(2) + "\n";
}

StoredState read_state(const fs::path& dir) {
  StoredState s;
  read_job_state(dir, kCampaignJob, [&](const nlohmann::json& j) {
    s.fingerprint = j.at("fingerprint").get<std::string>();
    s.name = j.at("campaign").get<std::string>();
    s.complete = j.at("complete").get<bool>();
    s.shard = j.at("shard").get<std::size_t>();
    s.shards = j.at("shards").get<std::size_t>();
  });
  return s;
}

std::vector<CampaignRow> read_rows(const Campaign& c, const fs::path& f, bool journal) {
  const std::string text = read_input_bytes(f, journal ? "campaign journal" : "campaign runs file", 1u << 30);
  std::vector<CampaignRow> rows;
  std::istringstream in(text);
  std::string line;
  std::size_t n = 0;
  const std::string header = campaign_csv_header(c);
  while (true) {
    const LineRead lr = read_line(in, line, kMaxLine);
    if (lr == LineRead::End) break;
    ++n;
    const std::string where = f.string() + ":" + std::to_string(n);
    if (lr == LineRead::TooLong) throw InputError(where + ": line longer than 1 MiB");
    if (n == 1) {
      if (line != header) throw InputError(where + ": the header is not this campaign's (" + header + ")");
      continue;
    }
    const bool last = in.peek() == std::char_traits<char>::eof();
    const bool cut = last && (text.empty() || text.back() != '\n');
    try {
      rows.push_back(parse_campaign_row(c, line, where));
    } catch (const InputError&) {
      if (journal && cut) break;
      throw;
    }
  }
  return rows;
}

std::string write_complete(const Campaign& c, std::vector<CampaignRow> rows, const fs::path& dir,
                           const CampaignOptions& opt) {
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  write_text_file(dir / kRuns, rows_csv(c, rows));
  if (opt.shards > 1) return "";  // a shard: merge makes the summary
  const std::vector<CampaignStats> stats = campaign_stats(c, rows);
  std::string worst_md;
  if (opt.worst_runs) {
    worst_md =
        "\n## Worst run of each controller, re-run with its log\n\n"
        "| controller | run | status | max \\|e\\| [rad] | folder | re-run equals its row |\n"
        "|---|---:|---|---:|---|---|\n";
    // Per controller, over every grid point: the run to look at first.
    std::map<std::string, const CampaignRow*> worst;
    for (const auto& r : rows) {
      auto& w = worst[r.controller];
      if (!w || worse(r, *w)) w = &r;
    }
    for (const auto& type : c.controllers) {
      if (!worst.count(type)) continue;
      const CampaignRow& w = *worst.at(type);
      const std::string folder = "worst/" + type;
      std::string same = "—";
      try {
        throw_if_interrupted();
        RunOptions ro;
        ro.plots = opt.plots && gnuplot_available();
        ro.lyapunov = false;
        ro.mat = opt.mat;
        const RunOutcome out = run_scenario_in(campaign_scenario(c, w.index), dir / folder, ro);
        CampaignRow again = w;
        again.rmse.clear();
        for (const auto& j : out.metrics.joints) again.rmse.push_back(j.rmse);
        same = again.rmse == w.rmse ? "yes" : "**no**";
      } catch (const InputError& e) {
        same = std::string("not re-run: ") + e.what();
      }
      worst_md += "| " + campaign_group_name(c, w.grid, w.controller) + " | " + std::to_string(w.index) + " | " +
                  w.status + " | " + (w.has_metrics() ? g3(campaign_worst_joint(w.max_abs_e)) : std::string("—")) +
                  " | [" + folder + "](" + folder + "/) | " + same + " |\n";
    }
  }
  std::string md = campaign_summary_markdown(c, stats) + (c.fdi ? campaign_fdi_markdown(c, rows) : std::string());
  if (opt.plots && gnuplot_available()) {
    fs::create_directories(dir / "figures");
    const PlotScript ps = campaign_plot_script(c, rows, stats, dir / "figures");
    run_gnuplot(ps.text, dir);
    md += "\n![box plots](figures/boxplots.png)\n\n![ECDF of max |e|](figures/ecdf_max_abs_e.png)\n";
  }
  write_text_file(dir / "summary.md", md + worst_md);
  write_text_file(dir / "summary.csv", campaign_summary_csv(c, stats));
  if (!c.fdi) return campaign_summary_table(c, stats);
  write_text_file(dir / "summary_faults.csv", campaign_fdi_csv(c, rows));
  write_text_file(dir / "summary_false_alarms.csv", campaign_false_alarms_csv(c, rows));
  return campaign_summary_table(c, stats) + "\n" + campaign_fdi_table(c, rows);
}

void write_inputs(const Campaign& c, const fs::path& dir) {
  write_text_file(dir / "campaign.yaml", c.file_text);
  write_text_file(dir / "base.yaml", c.base_yaml);
}

}  // namespace pamctl::campaign_detail
