#pragma once
/// @file campaign_file.hpp
/// The campaign file (docs/campaigns.md): many runs of one base scenario, several controllers, sampled
/// and swept scenario values; Monte Carlo robustness and parameter sweeps.
///
/// A campaign file names a base scenario, the controllers, fixed settings (`set`), random
/// parameters (uniform, normal, log-normal, choice) and grid parameters over scenario key paths,
/// the number of samples and one seed. Run `index` is (grid point, sample, controller) in that
/// order, controller fastest (with a `faults:` section: grid point, fault point, sample,
/// controller). Sample k's draws come from a generator seeded by
/// derive_seed(seed, k) alone, so a run's values (and its result) do not depend on how the
/// campaign is split; every controller and every grid point of sample k sees the same draws and
/// the same sensor noise (common random numbers: differences between controllers are the
/// controllers').
///
/// Every run's result is one CSV row whose numbers are written exactly (%.17g), so the rows
/// read back from a journal, a shard or an MPI message are the rows that were computed, and the
/// summary and figures made from them are the same whichever way the campaign ran.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/io/scenario.hpp"

namespace pamctl {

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

/// One case of a fault campaign's `faults:` section (docs/campaigns.md "Fault campaigns"): a
/// scenario fault (loop/faults.hpp; the scenario's `faults:` keys) at each of its magnitudes, with
/// its onset drawn per sample, or `none` (a healthy run).
struct CampaignFault {
  std::string type;                 ///< a scenario fault type ("valve-stuck", …) or "none"
  std::size_t joint = 1;            ///< 1-based
  std::string muscle;               ///< muscle-leak / muscle-burst: agonist | antagonist; else empty
  std::vector<std::string> values;  ///< the magnitudes (the scenario's `value`); empty: the type's default
  double ramp = -1.0;               ///< muscle-leak: seconds to the full leak (< 0: not given)
  CampaignParameter onset;          ///< the onset's distribution (path "onset"; none: unused)
  int line = 0;                     ///< in the campaign file
  [[nodiscard]] std::size_t points() const { return values.empty() ? 1 : values.size(); }
};

struct CampaignBases;  // campaign_sampling.hpp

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
  std::string input;                  ///< the plant's command name ("tau", "u"): TV and energy are of it
  std::vector<CampaignFault> faults;  ///< the `faults:` section (an extra run axis); empty: none
  /// runs.csv has the fault and diagnosis columns: a `faults:` section, or fdi.enabled in the
  /// base or `set` (campaign_rows.hpp).
  bool fdi = false;
  bool base_faults = false;  ///< no `faults:` section, and the base (with `set`) injects faults of its own
  /// The base with each controller switched in, made once by parse_campaign (every run starts
  /// from one; campaign_scenario() makes it afresh where these fields have changed since).
  std::shared_ptr<const CampaignBases> bases;

  [[nodiscard]] std::size_t grid_points() const;
  /// The fault axis: the magnitudes of every case summed (1 without a `faults:` section).
  [[nodiscard]] std::size_t fault_points() const;
  [[nodiscard]] std::size_t run_count() const { return grid_points() * fault_points() * samples * controllers.size(); }
  /// Identifies the campaign for resume and merge: FNV-1a of the file text and the base.
  [[nodiscard]] std::string fingerprint() const;
};

/// How parse_campaign checks the distributions' support against the scenario (below): on
/// `threads` threads (parallel.hpp's parallel_for over the controllers; 0: every hardware thread;
/// the same complaint, the first in controller order, whatever the count), or not at all
/// (`support` false: a copy of a campaign already checked where it came from, an MPI rank's).
struct CampaignCheck {
  unsigned threads = 1;
  bool support = true;
};

/// Parses a campaign file's text; `base_dir` resolves `base:`. Validates every path and every
/// distribution's support against the scenario's schema (applies the extremes to the base for
/// every controller; of a list: its smallest and largest number, its first fraction and each
/// different word or list, so a long list costs a few scenario reads, not one per value), and
/// the limits (docs/campaigns.md: the name, counts of values, grid points and runs, magnitudes).
/// Throws InputError naming the file, line, key and what is allowed; Interrupted when an
/// interrupt is requested meanwhile.
Campaign parse_campaign(const std::string& text, const std::string& source, const std::filesystem::path& base_dir,
                        const CampaignCheck& check = {});
Campaign load_campaign(const std::filesystem::path& file, const CampaignCheck& check = {});
/// The same with the base given as stored text (a result's base.yaml: merge, MPI ranks):
/// `base:` / `scenario:` are then not read again.
Campaign parse_campaign_with_base(const std::string& text, const std::string& source,
                                  const std::filesystem::path& base_dir, const std::string* stored_base_yaml,
                                  const std::filesystem::path* stored_base_dir, const CampaignCheck& check = {});

}  // namespace pamctl
