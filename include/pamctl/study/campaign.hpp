#pragma once
/// @file campaign.hpp
/// Campaigns (docs/campaigns.md): many runs of one base scenario, several controllers, sampled
/// and swept scenario values; Monte Carlo robustness and parameter sweeps.
///
/// A campaign file names a base scenario, the controllers, fixed settings (`set`), random
/// parameters (uniform, normal, log-normal, choice) and grid parameters over scenario key paths,
/// the number of samples and one seed. Run `index` is (grid point, sample, controller) in that
/// order, controller fastest. Sample k's draws come from a generator seeded by
/// derive_seed(seed, k) alone, so a run's values (and its result) do not depend on how the
/// campaign is split; every controller and every grid point of sample k sees the same draws and
/// the same sensor noise (common random numbers: differences between controllers are the
/// controllers').
///
/// Every run's result is one CSV row whose numbers are written exactly (%.17g), so the rows
/// read back from a journal, a shard or an MPI message are the rows that were computed, and the
/// summary and figures made from them are the same whichever way the campaign ran.

#include <array>
#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/report/plot.hpp"

namespace pamctl {

class Progress;

/// One varied scenario key.
struct CampaignParameter {
  enum class Kind { Uniform, Normal, LogNormal, Choice, Grid };
  std::string path;  ///< scenario key path ("plant.muscle.force_scale", "controller.lambda[1]")
  Kind kind = Kind::Uniform;
  double a = 0, b = 0;              ///< uniform: [a, b]; normal: mean, std; log-normal: median, sigma (of ln x)
  double lo = -1e300, hi = 1e300;   ///< normal / log-normal: truncation bounds (inclusive)
  std::vector<std::string> values;  ///< choice / grid: YAML values
  int line = 0;                     ///< in the campaign file
};

struct Campaign {
  std::string name, description;
  std::string source;                    ///< the campaign file (messages)
  std::string file_text;                 ///< the campaign file as given
  std::string base_yaml;                 ///< the base scenario's effective configuration (every run starts here)
  std::string base_name;                 ///< the base scenario's name
  std::filesystem::path base_dir = ".";  ///< where the base's relative paths (reference.file) resolve
  std::vector<std::string> controllers;
  std::vector<std::pair<std::string, std::string>> fixed;  ///< `set`: path → YAML value
  std::vector<CampaignParameter> random, grid;
  std::size_t samples = 1;
  std::uint64_t seed = 1;
  bool per_sample_noise_seed = true;  ///< sensors.noise_seed = derived seed of the sample
  double tolerance = 0.01;            ///< [rad] a run is within tolerance when every joint's max |e| ≤ this
  std::size_t dof = 2;
  std::string input;  ///< the plant's command name ("tau", "u"): TV and energy are of it

  [[nodiscard]] std::size_t grid_points() const;
  [[nodiscard]] std::size_t run_count() const { return grid_points() * samples * controllers.size(); }
  /// Identifies the campaign for resume and merge: FNV-1a of the file text and the base.
  [[nodiscard]] std::string fingerprint() const;
};

/// Parses a campaign file's text; `base_dir` resolves `base:`. Validates every path and every
/// distribution's support against the scenario's schema (applies the extremes to the base for
/// every controller; of a list: its smallest and largest number, its first fraction and each
/// different word or list, so a long list costs a few scenario reads, not one per value), and
/// the limits (docs/campaigns.md: the name, counts of values, grid points and runs, magnitudes).
/// Throws InputError naming the file, line, key and what is allowed; Interrupted when an
/// interrupt is requested meanwhile.
Campaign parse_campaign(const std::string& text, const std::string& source, const std::filesystem::path& base_dir);
Campaign load_campaign(const std::filesystem::path& file);
/// The same with the base given as stored text (a result's base.yaml: merge, MPI ranks):
/// `base:` / `scenario:` are then not read again.
Campaign parse_campaign_with_base(const std::string& text, const std::string& source,
                                  const std::filesystem::path& base_dir, const std::string* stored_base_yaml,
                                  const std::filesystem::path* stored_base_dir);

/// Throws InputError when `path` is not a scenario key path (keys joined by '.', name[i] for a
/// list entry); whether the key exists is the scenario reader's to say.
void check_key_path(const std::string& path);
/// `s` with each key path set to its value (YAML text), read again by the scenario reader (which
/// names an unknown key or a value out of its range: InputError). `source` and `name` are the
/// new scenario's. Used by campaigns and by `pamctl tune`.
Scenario apply_scenario_settings(const Scenario& s, const std::vector<std::pair<std::string, std::string>>& settings,
                                 const std::string& source, const std::string& name);

/// splitmix64 of seed and index: the seed of sample `index`.
[[nodiscard]] std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index) noexcept;

struct CampaignRunId {
  std::size_t index = 0, grid = 0, sample = 0, controller = 0;
};
[[nodiscard]] CampaignRunId campaign_run_id(const Campaign& c, std::size_t index);

/// The values (YAML text) run `index` gives each varied key: random parameters then grid
/// parameters, in file order (then sensors.noise_seed when per-sample).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> campaign_settings(const Campaign& c, std::size_t index);
/// The scenario of run `index` (named <campaign>-<index>).
[[nodiscard]] Scenario campaign_scenario(const Campaign& c, std::size_t index);

struct CampaignRow {
  std::size_t index = 0, grid = 0, sample = 0;
  std::string controller;
  std::vector<std::string> values;  ///< one per varied key (campaign_settings order)
  std::string status;               ///< ok | safe state | aborted | error
  std::string reason;               ///< why (abort, fault, input error); empty when ok
  /// Per joint; empty when the run has no metrics (aborted, error).
  std::vector<double> rmse, max_abs_e, total_variation, energy;
  double saturated_share = 0;  ///< samples with a saturated command / samples
  [[nodiscard]] bool has_metrics() const { return !rmse.empty(); }
};

/// Simulates run `index` (no Lyapunov re-run, nothing written). A run that aborts, reaches the
/// safe state or whose scenario is refused is a row with that status. Throws Interrupted.
CampaignRow run_campaign_index(const Campaign& c, std::size_t index);

/// runs.csv's header and one row (no newline), and the row read back (throws InputError naming
/// `where` ("FILE:LINE") and the column for a row no run writes: a malformed row, values that are
/// not the campaign's for that run, a completed run's metric that is not finite and ≥ 0, metrics
/// of an aborted or refused run, a saturated share outside [0, 1]).
[[nodiscard]] std::string campaign_csv_header(const Campaign& c);
[[nodiscard]] std::string campaign_csv_row(const Campaign& c, const CampaignRow& r);
CampaignRow parse_campaign_row(const Campaign& c, const std::string& line, const std::string& where);

/// Runs the indices it is given, calling `done` with each row as it completes (from any thread,
/// one call at a time). Stops early, without error, when an interrupt is requested.
using CampaignExecutor = std::function<void(const Campaign&, const std::vector<std::size_t>& todo,
                                            const std::function<void(const CampaignRow&)>& done)>;
/// A pool of `threads` workers (0: every hardware thread) taking indices from a shared counter.
CampaignExecutor thread_executor(unsigned threads);

/// The queue an executor's threads share: the indices in `todo` taken in order by any number of
/// threads running work(); `done` is called under `mu`. An interrupt ends the work (the run in
/// progress is dropped); the first error stops every thread and is kept in `error`.
struct CampaignQueue {
  CampaignQueue(const Campaign& c, const std::vector<std::size_t>& t, std::function<void(const CampaignRow&)> d)
      : campaign(c), todo(t), done(std::move(d)) {}
  const Campaign& campaign;
  const std::vector<std::size_t>& todo;
  std::function<void(const CampaignRow&)> done;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::exception_ptr error;
  /// The position in `todo` of the next run, or todo.size() when none is left (or stopped).
  std::size_t take();
  void fail(std::exception_ptr e);
  /// Takes and runs until none is left.
  void work();
};

struct CampaignOptions {
  std::filesystem::path out;
  bool force = false;
  bool resume = false;                ///< continue an interrupted campaign at `out`
  std::size_t shard = 0, shards = 1;  ///< run the indices i with i % shards == shard
  bool plots = true;
  bool worst_runs = true;  ///< re-run each controller's worst run with its log
  bool mat = false;        ///< the worst runs' log.mat beside their log.csv
  Progress* progress = nullptr;
};

struct CampaignReport {
  std::size_t total = 0, done = 0, failed = 0, skipped = 0;  ///< skipped: done before (resume)
  bool complete = false;                                     ///< false: interrupted
  double wall_s = 0;
  /// A complete result (not a shard): summary.md's result table (campaign_summary_table), for
  /// the tool to print. Empty otherwise (and when a complete campaign was only resumed).
  std::string table;
};

/// Runs (the campaign's runs in `shard`) and writes `out` (docs/campaigns.md: runs.csv,
/// summary.md, summary.csv, figures/, worst/; a shard writes runs.csv only). An interrupt ends the
/// campaign cleanly as an incomplete result that `resume` continues; an interrupt before a run
/// has ended writes nothing and throws Interrupted. Throws InputError when the target is refused
/// or (resume) holds another campaign.
CampaignReport run_campaign(const Campaign& c, const CampaignOptions& opt, const CampaignExecutor& exec);

/// Joins shard results into one complete result at `opt.out` (every index exactly once; the
/// same campaign). Throws InputError naming the folder at fault, and when `opt.out` is a shard,
/// inside one or holds one (resolved paths).
CampaignReport merge_campaign(const std::vector<std::filesystem::path>& shards, const CampaignOptions& opt);

/// Every run of the campaign, in memory (nothing written; `pamctl reproduce`'s robustness
/// section): the rows by index. Throws Interrupted when interrupted.
std::vector<CampaignRow> run_campaign_rows(const Campaign& c, const CampaignExecutor& exec, Progress* progress);

/// Summary statistics (exposed for tests and the reproduce report).
struct CampaignStats {
  std::string controller;
  std::size_t grid = 0;  ///< grid point
  std::size_t runs = 0, ok = 0, safe_state = 0, aborted = 0, errors = 0, within = 0;
  /// Per metric (worst-joint RMSE, worst-joint max |e|, TV summed over joints, energy summed):
  /// p5, p50, p95, max over the runs with metrics.
  std::vector<std::array<double, 4>> quantiles;
};
inline constexpr const char* kCampaignMetricNames[] = {"rmse", "max_abs_e", "tv", "energy"};
[[nodiscard]] std::vector<CampaignStats> campaign_stats(const Campaign& c, const std::vector<CampaignRow>& rows);
[[nodiscard]] std::string campaign_summary_markdown(const Campaign& c, const std::vector<CampaignStats>& s);
/// summary.md's result table alone (header, rule and one row per controller and grid point):
/// what `pamctl campaign` prints at the end.
[[nodiscard]] std::string campaign_summary_table(const Campaign& c, const std::vector<CampaignStats>& s);
[[nodiscard]] std::string campaign_summary_csv(const Campaign& c, const std::vector<CampaignStats>& s);
/// The figures as one gnuplot script (data inline): `fig_dir`/<prefix>boxplots.png (RMSE, max |e|,
/// TV and energy per controller) and <prefix>ecdf_max_abs_e.png.
[[nodiscard]] PlotScript campaign_plot_script(const Campaign& c, const std::vector<CampaignRow>& rows,
                                              const std::vector<CampaignStats>& stats,
                                              const std::filesystem::path& fig_dir, const std::string& prefix = "");
/// Linear-interpolation quantile (type 7) of a sorted, non-empty sample.
[[nodiscard]] double sorted_quantile(const std::vector<double>& sorted, double p);

}  // namespace pamctl
