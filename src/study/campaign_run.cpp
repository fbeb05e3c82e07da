/// @file campaign_run.cpp
/// Running a campaign: the thread pool, the journal (resume), shards, merge, and the result
/// folder (runs.csv, summary, figures, worst runs). docs/campaigns.md.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/campaign.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

constexpr const char* kState = "campaign.json";
constexpr const char* kJournal = "journal.csv";
constexpr const char* kRuns = "runs.csv";
constexpr std::size_t kMaxLine = 1u << 20;

std::string read_text(const fs::path& p, const std::string& what) {
  check_input_file(p, what, 1u << 30);
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot open " + what);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct StoredState {
  std::string fingerprint, name;
  std::size_t shard = 0, shards = 1;
  bool complete = false;
};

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

StoredState read_state(const fs::path& dir) {
  const fs::path f = dir / kState;
  StoredState s;
  try {
    const auto j = nlohmann::json::parse(read_text(f, "campaign state"));
    s.fingerprint = j.at("fingerprint").get<std::string>();
    s.name = j.at("campaign").get<std::string>();
    s.complete = j.at("complete").get<bool>();
    s.shard = j.at("shard").get<std::size_t>();
    s.shards = j.at("shards").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(f.string() + ": not a campaign state file (" + e.what() + ")");
  }
  return s;
}

// The rows of a runs.csv or journal.csv. A journal's last line may be cut short (the process was
// killed while writing it): that run is simply not done.
std::vector<CampaignRow> read_rows(const Campaign& c, const fs::path& f, bool journal) {
  const std::string text = read_text(f, journal ? "campaign journal" : "campaign runs file");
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

std::string rows_csv(const Campaign& c, std::vector<CampaignRow> rows) {
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  std::string s = campaign_csv_header(c) + "\n";
  for (const auto& r : rows) s += campaign_csv_row(c, r) + "\n";
  return s;
}

bool failed(const CampaignRow& r) { return r.status != "ok"; }

// `p` absolute, with symbolic links and "." / ".." resolved as far as it exists.
fs::path resolved_path(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  while (!r.has_filename() && r.has_relative_path()) r = r.parent_path();  // "a/b/" → "a/b"
  return r;
}

// True when `inner` is `outer` or a path inside it (both resolved).
bool path_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

double worst_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
double sum_of(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return s;
}
double metric_of(const CampaignRow& r, std::size_t m) {
  switch (m) {
    case 0:
      return worst_of(r.rmse);
    case 1:
      return worst_of(r.max_abs_e);
    case 2:
      return sum_of(r.total_variation);
    default:
      return sum_of(r.energy);
  }
}

// Numbers for people (summary.md): 3 significant digits, no "e+05".
std::string g3(double v) { return format_number(v, 3); }
std::string num(double v) { return format_number(v, 12); }
std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string grid_label(const Campaign& c, std::size_t g) {
  std::string s;
  std::vector<std::string> gv(c.grid.size());
  for (std::size_t p = c.grid.size(); p-- > 0;) {
    gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
    g /= c.grid[p].values.size();
  }
  for (std::size_t p = 0; p < c.grid.size(); ++p) s += (p ? ", " : "") + c.grid[p].path + " = " + gv[p];
  return s;
}

std::string group_name(const Campaign& c, std::size_t grid, const std::string& controller) {
  return c.grid.empty() ? controller : controller + " @ " + grid_label(c, grid);
}

// Worst first: aborted, refused, safe state, then the largest worst-joint max |e|; ties: the
// lowest run index.
bool worse(const CampaignRow& a, const CampaignRow& b) {
  const auto rank = [](const CampaignRow& r) {
    return r.status == "aborted" ? 3 : r.status == "error" ? 2 : r.status == "safe state" ? 1 : 0;
  };
  if (rank(a) != rank(b)) return rank(a) > rank(b);
  const double ea = worst_of(a.max_abs_e), eb = worst_of(b.max_abs_e);
  if (ea != eb) return ea > eb;
  return a.index < b.index;
}

std::string distribution_text(const CampaignParameter& p) {
  const auto list = [&] {
    std::string s;
    for (const auto& v : p.values) s += (s.empty() ? "" : ", ") + v;
    return s;
  };
  const auto bounds = [&](double lo_default) {
    std::string s;
    if (p.lo > lo_default) s += ", min " + num(p.lo);
    if (p.hi < 1e300) s += ", max " + num(p.hi);
    return s;
  };
  switch (p.kind) {
    case CampaignParameter::Kind::Uniform:
      return "uniform [" + num(p.a) + ", " + num(p.b) + "]";
    case CampaignParameter::Kind::Normal:
      return "normal, mean " + num(p.a) + ", std " + num(p.b) + bounds(-1e300);
    case CampaignParameter::Kind::LogNormal:
      return "log-normal, median " + num(p.a) + ", sigma " + num(p.b) + bounds(0.0);
    case CampaignParameter::Kind::Choice:
      return "choice of " + list();
    case CampaignParameter::Kind::Grid:
      return "grid: " + list();
  }
  return "";
}

}  // namespace

// ---- figures --------------------------------------------------------------------------------------

PlotScript campaign_plot_script(const Campaign& c, const std::vector<CampaignRow>& rows,
                                const std::vector<CampaignStats>& stats, const fs::path& fig,
                                const std::string& prefix) {
  PlotScript ps;
  std::ostringstream g;
  const std::size_t n = stats.size();
  std::map<std::pair<std::size_t, std::string>, std::size_t> group_of;
  std::vector<std::vector<const CampaignRow*>> members(n);
  for (std::size_t k = 0; k < n; ++k) group_of[{stats[k].grid, stats[k].controller}] = k;
  for (const auto& r : rows) members[group_of.at({r.grid, r.controller})].push_back(&r);
  for (std::size_t k = 0; k < n; ++k) {
    g << "$g" << k << " << EOD\n";
    for (const auto* r : members[k])
      if (r->has_metrics()) {
        for (std::size_t m = 0; m < 4; ++m) g << (m ? " " : "") << exact(std::max(metric_of(*r, m), 1e-12));
        g << "\n";
      }
    g << "EOD\n";
    // ECDF of the worst-joint max |e|: a run without metrics counts as never within any bound.
    std::vector<double> e;
    for (const auto* r : members[k])
      if (r->has_metrics()) e.push_back(std::max(worst_of(r->max_abs_e), 1e-12));
    std::sort(e.begin(), e.end());
    g << "$e" << k << " << EOD\n";
    for (std::size_t i = 0; i < e.size(); ++i)
      g << exact(e[i]) << " " << exact(static_cast<double>(i + 1) / static_cast<double>(members[k].size())) << "\n";
    g << "EOD\n";
  }
  std::string xtics;
  for (std::size_t k = 0; k < n; ++k)
    xtics += (k ? ", " : "") + gnuplot_quote(group_name(c, stats[k].grid, stats[k].controller)) + " " +
             std::to_string(k + 1);
  const char* titles[] = {"RMSE, worst joint [rad]", "max |e|, worst joint [rad]", "TV of the command, sum of joints",
                          "energy of the command, sum of joints"};
  const double width = std::max(900.0, 90.0 * static_cast<double>(n) * 2 + 200);
  for (const bool svg : {false, true}) {
    const std::string ext = svg ? ".svg" : ".png";
    const fs::path box = fig / (prefix + "boxplots" + ext), ecdf = fig / (prefix + "ecdf_max_abs_e" + ext);
    ps.outputs.push_back(box);
    ps.outputs.push_back(ecdf);
    g << "reset\nset terminal " << (svg ? "svg dynamic" : "pngcairo") << " size " << static_cast<int>(width)
      << ",900 font 'Sans,10'\nset output " << gnuplot_quote(box) << "\nset multiplot layout 2,2 title "
      << gnuplot_quote("Campaign " + c.name + ": " + std::to_string(c.samples) + " samples per box") << " noenhanced\n"
      << "set style boxplot outliers pointtype 7\nset style data boxplot\nset style fill solid 0.25 border -1\n"
      << "set boxwidth 0.5\nset logscale y\nset grid ytics\nunset key\nset xtics (" << xtics
      << ") rotate by -30 noenhanced\nset xrange [0.3:" << n << ".7]\n";
    for (std::size_t m = 0; m < 4; ++m) {
      g << "set title " << gnuplot_quote(titles[m]) << "\nplot ";
      bool any = false;
      for (std::size_t k = 0; k < n; ++k)
        if (stats[k].runs > stats[k].aborted + stats[k].errors) {
          g << (any ? ", " : "") << "$g" << k << " using (" << k + 1 << "):" << m + 1 << " lc " << (k % 8 + 1);
          any = true;
        }
      if (!any) g << "keyentry title 'no run completed'";
      g << "\n";
    }
    g << "unset multiplot\nunset output\n";
    g << "set terminal " << (svg ? "svg dynamic" : "pngcairo") << " size 1000,640 font 'Sans,10'\nset output "
      << gnuplot_quote(ecdf) << "\nreset\nset title "
      << gnuplot_quote("Campaign " + c.name + ": ECDF of the worst-joint max |e|")
      << " noenhanced\nset logscale x\nset grid\nset yrange [0:1.02]\nset xlabel 'max |e| [rad]'\n"
      << "set ylabel 'share of runs with max |e| at most x'\nset key outside right noenhanced\n"
      << "set arrow from " << exact(c.tolerance) << ", graph 0 to " << exact(c.tolerance)
      << ", graph 1 nohead dt 2 lc rgb '#888888'\nplot ";
    bool any = false;
    for (std::size_t k = 0; k < n; ++k) {
      const bool has = stats[k].runs > stats[k].aborted + stats[k].errors;
      g << (any || k ? ", " : "");
      if (has)
        g << "$e" << k << " using 1:2 with steps " << overlay_style(k) << " title "
          << gnuplot_quote(group_name(c, stats[k].grid, stats[k].controller));
      else
        g << "keyentry with steps " << overlay_style(k) << " title "
          << gnuplot_quote(group_name(c, stats[k].grid, stats[k].controller) + " (no run completed)");
      any = true;
    }
    g << "\nunset output\n";
  }
  ps.text = g.str();
  return ps;
}

namespace {

// ---- the finished result -----------------------------------------------------------------------

// Writes runs.csv, summary.md, summary.csv, figures/ and worst/ into `dir` from the rows (sorted
// or not). Made only from the rows and the campaign, so every way of running gives these bytes.
// Returns summary.md's result table (empty for a shard).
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
      worst_md += "| " + group_name(c, w.grid, w.controller) + " | " + std::to_string(w.index) + " | " + w.status +
                  " | " + (w.has_metrics() ? g3(worst_of(w.max_abs_e)) : std::string("—")) + " | [" + folder + "](" +
                  folder + "/) | " + same + " |\n";
    }
  }
  std::string md = campaign_summary_markdown(c, stats);
  if (opt.plots && gnuplot_available()) {
    fs::create_directories(dir / "figures");
    const PlotScript ps = campaign_plot_script(c, rows, stats, dir / "figures");
    run_gnuplot(ps.text, dir);
    md += "\n![box plots](figures/boxplots.png)\n\n![ECDF of max |e|](figures/ecdf_max_abs_e.png)\n";
  }
  write_text_file(dir / "summary.md", md + worst_md);
  write_text_file(dir / "summary.csv", campaign_summary_csv(c, stats));
  return campaign_summary_table(c, stats);
}

void write_inputs(const Campaign& c, const fs::path& dir) {
  write_text_file(dir / "campaign.yaml", c.file_text);
  write_text_file(dir / "base.yaml", c.base_yaml);
}

}  // namespace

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
  } catch (const Interrupted&) {
    throw;
  } catch (const InputError& e) {  // a drawn value the scenario refuses: a result, kept
    row.status = "error";
    row.reason = e.what();
  } catch (const NumericalError& e) {
    row.status = "aborted";
    row.reason = e.what();
  }
  for (char& ch : row.reason)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return row;
}

std::size_t CampaignQueue::take() {
  if (stop || interrupt_requested()) return todo.size();
  const std::size_t k = next++;
  return k < todo.size() ? k : todo.size();
}

void CampaignQueue::fail(std::exception_ptr e) {
  std::lock_guard lk(mu);
  if (!error) error = std::move(e);
  stop = true;
}

void CampaignQueue::work() {
  for (std::size_t k; (k = take()) < todo.size();) {
    try {
      const CampaignRow row = run_campaign_index(campaign, todo[k]);
      std::lock_guard lk(mu);
      done(row);
    } catch (const Interrupted&) {
      return;
    } catch (...) {
      fail(std::current_exception());
      return;
    }
  }
}

CampaignExecutor thread_executor(unsigned threads) {
  return [threads](const Campaign& c, const std::vector<std::size_t>& todo,
                   const std::function<void(const CampaignRow&)>& done) {
    CampaignQueue q(c, todo, done);
    unsigned n = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
    n = static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(todo.size(), 1)));
    {
      std::vector<std::thread> pool;
      for (unsigned t = 1; t < n; ++t) pool.emplace_back([&q] { q.work(); });
      q.work();
      for (auto& t : pool) t.join();
    }
    if (q.error) std::rethrow_exception(q.error);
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
    failures += failed(r) ? 1 : 0;
    if (progress) progress->advance(std::to_string(failures) + " failed");
  });
  if (progress) progress->end(rows.size() == all.size());
  throw_if_interrupted();
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return rows;
}

CampaignReport run_campaign(const Campaign& c, const CampaignOptions& opt, const CampaignExecutor& exec) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.shards == 0 || opt.shard >= opt.shards)
    throw InputError("--shard " + std::to_string(opt.shard) + "/" + std::to_string(opt.shards) +
                     ": I/N with 0 ≤ I < N");
  CampaignReport rep;
  std::vector<std::size_t> mine;
  for (std::size_t i = opt.shard; i < c.run_count(); i += opt.shards) mine.push_back(i);
  rep.total = mine.size();

  // What is at the target: nothing, an earlier (complete or interrupted) result of this campaign.
  std::vector<CampaignRow> rows;
  const bool has_state = fs::is_regular_file(fs::symlink_status(opt.out / kState)) &&
                         fs::is_regular_file(fs::symlink_status(opt.out / kResultMarker));
  if (opt.resume) {
    if (!has_state)
      throw InputError(opt.out.string() + ": --resume continues an interrupted campaign, but this is not a " +
                       "pamctl campaign result (no " + kState + ")");
    const StoredState st = read_state(opt.out);
    if (st.fingerprint != c.fingerprint())
      throw InputError(opt.out.string() + ": holds campaign '" + st.name +
                       "' with other settings (file or base scenario changed): --resume continues only the same "
                       "campaign; run it anew with --force");
    if (st.shard != opt.shard || st.shards != opt.shards)
      throw InputError(opt.out.string() + ": holds shard " + std::to_string(st.shard) + "/" +
                       std::to_string(st.shards) + ", not " + std::to_string(opt.shard) + "/" +
                       std::to_string(opt.shards));
    if (st.complete) {
      rep.complete = true;
      rep.skipped = rep.done = rep.total;
      return rep;
    }
    rows = read_rows(c, opt.out / kJournal, true);
    std::set<std::size_t> seen;
    for (const auto& r : rows) {
      if (r.index % opt.shards != opt.shard || !seen.insert(r.index).second)
        throw InputError((opt.out / kJournal).string() + ": run " + std::to_string(r.index) +
                         " is twice in the journal or not in this shard");
    }
  } else if (has_state && !opt.force) {
    const StoredState st = read_state(opt.out);
    if (!st.complete)
      throw InputError(opt.out.string() + ": holds an interrupted campaign ('" + st.name +
                       "'): continue it with --resume, or replace it with --force");
  }
  std::set<std::size_t> done_before;
  for (const auto& r : rows) done_before.insert(r.index);
  rep.skipped = rows.size();
  for (const auto& r : rows) rep.failed += failed(r) ? 1 : 0;

  throw_if_interrupted();  // before anything is written
  OutputDir out(opt.out, opt.force || opt.resume, "campaign", c.name);
  write_inputs(c, out.path());
  std::ofstream journal(out.path() / kJournal, std::ios::binary);
  journal << campaign_csv_header(c) << "\n";
  for (const auto& r : rows) journal << campaign_csv_row(c, r) << "\n";
  journal.flush();
  if (!journal) throw std::runtime_error((out.path() / kJournal).string() + ": cannot write the journal");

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
  write_text_file_atomic(out.path() / kState, state_json(c, opt, false, rows.size()).dump(2) + "\n");
  exec(c, todo, [&](const CampaignRow& r) {
    journal << campaign_csv_row(c, r) << "\n" << std::flush;
    if (!journal) throw std::runtime_error((out.path() / kJournal).string() + ": cannot write the journal");
    out.keep_on_fast_exit(true);
    rows.push_back(r);
    rep.failed += failed(r) ? 1 : 0;
    if (opt.progress) opt.progress->advance(std::to_string(rep.failed) + " failed");
  });
  const std::size_t ran = rows.size() - rep.skipped;
  if (opt.progress) opt.progress->end(ran == todo.size());  // at an interrupt: the runs done
  journal.close();
  rep.done = rows.size();
  // Interrupted before a run was done: nothing to keep (the staging folder goes, the target stays
  // as it was).
  if (ran == 0 && !todo.empty() && interrupt_requested()) throw Interrupted("interrupted before the first run ended");

  // Interrupted (or the last run was cut short): keep what is done as a resumable result.
  const auto keep_incomplete = [&] {
    for (const char* f : {kRuns, "summary.md", "summary.csv"}) fs::remove(out.path() / f);
    for (const char* d : {"figures", "worst"}) fs::remove_all(out.path() / d);
    write_text_file_atomic(out.path() / kState, state_json(c, opt, false, rows.size()).dump(2) + "\n");
    out.commit();
    rep.complete = false;
  };
  if (rows.size() < mine.size()) {
    keep_incomplete();
  } else {
    try {
      rep.table = write_complete(c, rows, out.path(), opt);
      // The state first, then the journal goes: stopped in between, the result is complete.
      write_text_file_atomic(out.path() / kState, state_json(c, opt, true, rows.size()).dump(2) + "\n");
      fs::remove(out.path() / kJournal);
      out.commit();
      rep.complete = true;
    } catch (const Interrupted&) {
      keep_incomplete();  // every run is in the journal: --resume only writes the summary
    }
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

CampaignReport merge_campaign(const std::vector<fs::path>& shards, const CampaignOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (shards.empty()) throw InputError("campaign merge: name the shard folders to join");
  // The merge goes to a folder of its own: -o naming a shard (or a folder inside one, or one that
  // holds one) would replace a shard it reads, in any spelling (symbolic links, "..", "./").
  const fs::path out_real = resolved_path(opt.out);
  for (const auto& d : shards) {
    const fs::path in = resolved_path(d);
    const bool same = out_real == in, out_inside = !same && path_within(out_real, in),
               holds = !same && !out_inside && path_within(in, out_real);
    if (same || out_inside || holds)
      throw InputError("campaign merge: -o " + opt.out.string() + " is " +
                       (same         ? std::string("the shard ")
                        : out_inside ? std::string("inside the shard ")
                                     : std::string("a folder that holds the shard ")) +
                       d.string() + " (" + in.string() +
                       "), which the merge reads: give the merged result a folder of its own");
  }
  const fs::path first = shards.front();
  const StoredState s0 = read_state(first);
  const std::string text = read_text(first / "campaign.yaml", "campaign file");
  const std::string base = read_text(first / "base.yaml", "base scenario");
  fs::path base_dir = ".";
  try {
    base_dir = nlohmann::json::parse(read_text(first / kState, "campaign state")).value("base_dir", ".");
  } catch (const nlohmann::json::exception&) {
  }
  const Campaign c = parse_campaign_with_base(text, (first / "campaign.yaml").string(), first, &base, &base_dir);
  if (c.fingerprint() != s0.fingerprint)
    throw InputError(first.string() + ": its campaign.yaml and base.yaml do not match its " + kState);
  std::map<std::size_t, fs::path> owner;
  std::vector<CampaignRow> rows;
  for (const auto& d : shards) {
    const StoredState st = read_state(d);
    if (st.fingerprint != s0.fingerprint)
      throw InputError(d.string() + ": a shard of another campaign ('" + st.name + "', or other settings) than " +
                       first.string());
    if (!st.complete)
      throw InputError(d.string() + ": an interrupted shard: finish it with pamctl campaign FILE -o " + d.string() +
                       " --shard " + std::to_string(st.shard) + "/" + std::to_string(st.shards) + " --resume");
    for (auto& r : read_rows(c, d / kRuns, false)) {
      if (const auto it = owner.find(r.index); it != owner.end())
        throw InputError(d.string() + ": run " + std::to_string(r.index) + " is also in " + it->second.string() +
                         " (a shard given twice, or shards of different splits)");
      owner[r.index] = d;
      rows.push_back(std::move(r));
    }
  }
  if (rows.size() != c.run_count()) {
    std::string missing;
    std::size_t count = 0;
    for (std::size_t i = 0; i < c.run_count(); ++i)
      if (!owner.count(i) && ++count <= 5) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    throw InputError("campaign merge: " + std::to_string(count) + " of " + std::to_string(c.run_count()) +
                     " runs are in none of the shards given (runs " + missing + (count > 5 ? ", …" : "") +
                     "): give every shard");
  }
  CampaignOptions o = opt;
  o.shard = 0;
  o.shards = 1;
  OutputDir out(opt.out, opt.force, "campaign", c.name);
  write_inputs(c, out.path());
  CampaignReport rep;
  rep.table = write_complete(c, rows, out.path(), o);
  write_text_file(out.path() / kState, state_json(c, o, true, rows.size()).dump(2) + "\n");
  out.commit();
  rep.total = rep.done = rows.size();
  for (const auto& r : rows) rep.failed += failed(r) ? 1 : 0;
  rep.complete = true;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

// ---- statistics ---------------------------------------------------------------------------------

double sorted_quantile(const std::vector<double>& v, double p) {
  const double h = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::vector<CampaignStats> campaign_stats(const Campaign& c, const std::vector<CampaignRow>& rows) {
  std::vector<CampaignStats> out;
  std::map<std::pair<std::size_t, std::string>, std::size_t> at;
  for (std::size_t g = 0; g < c.grid_points(); ++g)
    for (const auto& t : c.controllers) {
      at[{g, t}] = out.size();
      CampaignStats s;
      s.controller = t;
      s.grid = g;
      out.push_back(std::move(s));
    }
  std::vector<std::array<std::vector<double>, 4>> values(out.size());
  for (const auto& r : rows) {
    const auto it = at.find({r.grid, r.controller});
    if (it == at.end()) continue;
    CampaignStats& s = out[it->second];
    ++s.runs;
    if (r.status == "ok") ++s.ok;
    if (r.status == "safe state") ++s.safe_state;
    if (r.status == "aborted") ++s.aborted;
    if (r.status == "error") ++s.errors;
    if (r.status == "ok" && worst_of(r.max_abs_e) <= c.tolerance) ++s.within;
    if (r.has_metrics())
      for (std::size_t m = 0; m < 4; ++m) values[it->second][m].push_back(metric_of(r, m));
  }
  for (std::size_t k = 0; k < out.size(); ++k)
    for (std::size_t m = 0; m < 4; ++m) {
      auto& v = values[k][m];
      std::sort(v.begin(), v.end());
      out[k].quantiles.push_back(v.empty() ? std::array<double, 4>{NAN, NAN, NAN, NAN}
                                           : std::array<double, 4>{sorted_quantile(v, 0.05), sorted_quantile(v, 0.5),
                                                                   sorted_quantile(v, 0.95), v.back()});
    }
  return out;
}

std::string campaign_summary_markdown(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream m;
  m << "# Campaign " << c.name << "\n\n";
  if (!c.description.empty()) m << c.description << "\n\n";
  std::size_t runs = 0;
  for (const auto& s : stats) runs += s.runs;
  m << "Base scenario **" << c.base_name << "**; " << c.controllers.size() << " controller"
    << (c.controllers.size() == 1 ? "" : "s") << " × " << c.samples << " sample" << (c.samples == 1 ? "" : "s");
  if (!c.grid.empty()) m << " × " << c.grid_points() << " grid points";
  m << " = " << c.run_count() << " runs (" << runs << " here); campaign seed " << c.seed << "; sensor noise seed "
    << (c.per_sample_noise_seed ? "per sample" : "from the base") << ".\n\n";
  if (!c.fixed.empty() || !c.random.empty() || !c.grid.empty()) {
    m << "| key | varied as |\n|---|---|\n";
    for (const auto& [k, v] : c.fixed) m << "| `" << k << "` | fixed: " << v << " |\n";
    for (const auto* ps : {&c.random, &c.grid})
      for (const auto& p : *ps) m << "| `" << p.path << "` | " << distribution_text(p) << " |\n";
    m << "\n";
  }
  m << "Within tolerance: completed (status ok) with max |e| ≤ " << num(c.tolerance)
    << " rad on every joint in the metrics window. "
    << (c.samples == 1 ? "One run per row"
                       : "Quantiles (p5 / p50 / p95 / max) are over the runs with metrics (ok and safe state)")
    << "; RMSE and max |e| of the worst joint, TV and energy of the command (" << c.input
    << ") summed over the joints.\n\n"
    << campaign_summary_table(c, stats);
  return m.str();
}

std::string campaign_summary_table(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream m;
  m << "| controller | runs | within tol. | safe state | aborted / refused | RMSE [rad] | max \\|e\\| [rad] | TV | "
       "energy |\n|---|---:|---:|---:|---:|---|---|---|---|\n";
  const auto share = [](std::size_t k, std::size_t n) {
    return n ? g3(100.0 * static_cast<double>(k) / static_cast<double>(n)) + " %" : std::string("—");
  };
  for (const auto& s : stats) {
    m << "| " << group_name(c, s.grid, s.controller) << " | " << s.runs << " | " << share(s.within, s.runs) << " | "
      << share(s.safe_state, s.runs) << " | " << s.aborted << " / " << s.errors << " |";
    for (const auto& q : s.quantiles)
      m << " "
        << (std::isnan(q[0]) ? std::string("—")
            : c.samples == 1 ? g3(q[3])
                             : g3(q[0]) + " / " + g3(q[1]) + " / " + g3(q[2]) + " / " + g3(q[3]))
        << " |";
    m << "\n";
  }
  return m.str();
}

std::string campaign_summary_csv(const Campaign& c, const std::vector<CampaignStats>& stats) {
  std::ostringstream o;
  o << "controller,grid";
  for (const auto& p : c.grid) o << "," << p.path;
  o << ",runs,ok,safe_state,aborted,refused,within_tolerance_share,safe_state_share";
  for (const char* name : kCampaignMetricNames)
    for (const char* q : {"p5", "p50", "p95", "max"}) o << "," << name << "_" << q;
  o << "\n";
  for (const auto& s : stats) {
    o << s.controller << "," << s.grid;
    std::size_t g = s.grid;
    std::vector<std::string> gv(c.grid.size());
    for (std::size_t p = c.grid.size(); p-- > 0;) {
      gv[p] = c.grid[p].values[g % c.grid[p].values.size()];
      g /= c.grid[p].values.size();
    }
    for (const auto& v : gv) o << ",\"" << v << "\"";
    const double n = static_cast<double>(std::max<std::size_t>(s.runs, 1));
    o << "," << s.runs << "," << s.ok << "," << s.safe_state << "," << s.aborted << "," << s.errors << ","
      << exact(static_cast<double>(s.within) / n) << "," << exact(static_cast<double>(s.safe_state) / n);
    for (const auto& q : s.quantiles)
      for (const double v : q) o << "," << (std::isnan(v) ? std::string() : exact(v));
    o << "\n";
  }
  return o.str();
}

}  // namespace pamctl
