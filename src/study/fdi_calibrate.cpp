/// @file fdi_calibrate.cpp
/// `pamctl fdi calibrate` (fdi_calibrate.hpp): thresholds from a campaign's healthy runs.

#include "pamctl/study/fdi_calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "campaign_result.hpp"
#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/io/key_override.hpp"
#include "pamctl/params.hpp"
#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_summary.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

using namespace campaign_detail;

constexpr const char* kKinds[] = {"encoder", "chamber", "torque"};

// Up to 3 significant digits, never below v.
double round_up3(double v) {
  if (!(v > 0)) return v;
  const int e = static_cast<int>(std::floor(std::log10(v))) - 2;
  const double p = std::pow(10.0, std::abs(e));  // exact: a whole power of ten
  return e < 0 ? std::ceil(v * p * (1 - 1e-12)) / p : std::ceil(v / p * (1 - 1e-12)) * p;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// The campaign of a result folder, as merge reads it back.
Campaign stored_campaign(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw InputError(dir.string() + ": not a campaign result (no such folder): give the folder pamctl campaign wrote");
  if (!fs::exists(dir / kCampaignJob.state_file))
    throw InputError(dir.string() + ": not a campaign result (no " + kCampaignJob.state_file +
                     "): give the folder pamctl campaign wrote (-o)");
  const StoredState st = read_state(dir);
  const auto text = [&](const char* f, const char* what) { return read_input_bytes(dir / f, what, 1u << 30); };
  const std::string file = text("campaign.yaml", "campaign file"), base = text("base.yaml", "base scenario");
  fs::path base_dir = ".";
  try {
    base_dir = nlohmann::json::parse(text(kCampaignJob.state_file, "campaign state")).value("base_dir", ".");
  } catch (const nlohmann::json::exception&) {
  }
  const Campaign c = parse_campaign_with_base(file, (dir / "campaign.yaml").string(), dir, &base, &base_dir);
  if (c.fingerprint() != st.fingerprint)
    throw InputError(dir.string() + ": its campaign.yaml and base.yaml do not match its " + kCampaignJob.state_file);
  if (!fs::exists(dir / kRuns))
    throw InputError(dir.string() + ": an interrupted campaign (no " + kRuns +
                     "): finish it with pamctl campaign FILE -o " + dir.string() + " --resume");
  return c;
}

}  // namespace

TailFit fit_threshold(std::vector<double> peaks, double p, const FdiCalibrationOptions& o) {
  TailFit f;
  f.runs = peaks.size();
  if (peaks.empty()) return f;
  std::sort(peaks.begin(), peaks.end());
  const std::size_t n = peaks.size();
  f.largest = peaks.back();
  const auto k =
      std::max(o.min_exceedances, static_cast<std::size_t>(std::ceil(o.tail_share * static_cast<double>(n))));
  // A tail: at most tail_share of the peaks and at least min_exceedances of them (100 runs by default).
  if (static_cast<double>(n) * o.tail_share >= static_cast<double>(o.min_exceedances) && k < n) {
    f.u = peaks[n - k - 1];
    double excess = 0;
    for (std::size_t i = n - k; i < n; ++i) excess += peaks[i] - f.u;
    f.beta = excess / static_cast<double>(k);
    if (f.beta > 0) {
      f.exceedances = k;
      const double zeta = static_cast<double>(k) / static_cast<double>(n);
      f.h_fit = p < zeta ? f.u + f.beta * std::log(zeta / p) : sorted_quantile(peaks, 1.0 - p);
    }
  }
  f.h = round_up3(std::max(f.h_fit, o.margin * f.largest));
  return f;
}

FdiCalibration calibrate_fdi(const fs::path& dir, const FdiCalibrationOptions& o) {
  if (!(o.rate_per_hour > 0) || !std::isfinite(o.rate_per_hour))
    throw InputError("fdi calibrate: --rate is a false-alarm rate per hour > 0");
  const Campaign c = stored_campaign(dir);
  FdiCalibration cal;
  cal.campaign = c.name;
  cal.source = dir.string();
  if (!c.fdi)
    throw InputError(dir.string() + ": campaign '" + c.name +
                     "' has no fault-diagnosis columns (fdi_peak_*): run it with the diagnosis on, e.g. set: "
                     "{fdi.enabled: true, fdi.act: false}, and a healthy case (faults: [{type: none}]) or no faults");
  const Scenario sc = apply_scenario_settings(
      with_controller(parse_scenario(c.base_yaml, "base", c.base_dir, c.base_name), c.controllers.front()), c.fixed,
      "the scenario", c.name);
  const auto& fdi = sc.simulation.fdi;
  if (!fdi.enabled)
    throw InputError(
        dir.string() + ": the fault diagnosis was off in campaign '" + c.name +
        "' (fdi.enabled false): its statistics are zero; run it with set: {fdi.enabled: true, fdi.act: false}");
  cal.act = fdi.act;
  cal.drift = {fdi.encoder.drift, fdi.chamber.drift, fdi.torque.drift};
  cal.threshold_before = {fdi.encoder.threshold, fdi.chamber.threshold, fdi.torque.threshold};
  for (const auto* ps : {&c.random, &c.grid})
    for (const auto& p : *ps)
      if (p.path.rfind("fdi.", 0) == 0) cal.varied_fdi.push_back(p.path);
  std::array<std::vector<double>, 3> peaks;
  for (const auto& r : read_rows(c, dir / kRuns, false)) {
    if (r.fault != "none") continue;
    if (!r.has_metrics()) {
      ++cal.skipped;
      continue;
    }
    ++cal.healthy_runs;
    cal.hours += r.fdi.healthy_s / 3600.0;
    const double v[3] = {r.fdi.peak_encoder, r.fdi.peak_chamber, r.fdi.peak_torque};
    for (std::size_t k = 0; k < 3; ++k) {
      peaks[k].push_back(v[k]);
      cal.alarms_before[k] += v[k] > cal.threshold_before[k] ? 1 : 0;
    }
  }
  if (cal.healthy_runs == 0)
    throw InputError(dir.string() + ": campaign '" + c.name + "' has no healthy runs (fault none, with metrics" +
                     (cal.skipped ? ": " + std::to_string(cal.skipped) + " aborted or refused" : std::string()) +
                     "): add {type: none} to its faults, or run the healthy campaign with the diagnosis on");
  cal.run_hours = cal.hours / static_cast<double>(cal.healthy_runs);
  cal.per_run_p = o.rate_per_hour / 3.0 * cal.run_hours;
  for (std::size_t k = 0; k < 3; ++k) cal.fit[k] = fit_threshold(peaks[k], cal.per_run_p, o);
  return cal;
}

std::string fdi_calibration_yaml(const FdiCalibration& c, const FdiCalibrationOptions& o) {
  std::ostringstream y;
  y << "# pamctl fdi calibrate " << c.source << " (campaign " << c.campaign << ")\n"
    << "# " << c.healthy_runs << " healthy runs (fault none), " << num(c.hours) << " h simulated ("
    << num(3600.0 * c.run_hours) << " s each)";
  if (c.skipped) y << "; " << c.skipped << " healthy runs without metrics left out";
  y << "\n";
  if (c.act)
    y << "# NOTE: the runs had fdi.act: true: a false alarm put the loop in the safe state, and the statistics after\n"
         "# it are not a healthy loop's. Calibrate on runs with fdi.act: false (set: {fdi.act: false}).\n";
  for (const auto& p : c.varied_fdi) y << "# NOTE: the campaign varies " << p << ": the drifts below are the base's.\n";
  y << "# target: " << num(o.rate_per_hour) << " false alarms per hour, " << num(o.rate_per_hour / 3.0)
    << " per residual kind: a run's peak beyond h with probability p = " << num(c.per_run_p) << "\n"
    << "# tail: P(peak > x) = zeta exp(-(x - u) / beta) fitted to the largest " << num(100.0 * o.tail_share)
    << " % (at least " << o.min_exceedances << ") of the peaks; h = u + beta ln(zeta / p),\n"
    << "# at least " << num(o.margin) << " x the largest peak; white unit residuals would give beta = 1 / (2 drift)\n";
  for (std::size_t k = 0; k < 3; ++k) {
    const TailFit& f = c.fit[k];
    y << "# " << kKinds[k] << ": largest peak " << num(f.largest) << " (threshold as run " << num(c.threshold_before[k])
      << ", exceeded in " << c.alarms_before[k] << " runs); ";
    if (f.largest <= 0)
      y << "no statistic above 0 (the residual never passed its drift, or is not computed on this plant): "
           "threshold kept\n";
    else if (f.exceedances == 0)
      y << "too few runs to fit a tail: h = margin x largest = " << num(f.h) << "\n";
    else
      y << f.exceedances << " peaks above u = " << num(f.u) << ", beta = " << num(f.beta)
        << " (white: " << num(1.0 / (2.0 * c.drift[k])) << "), fitted h " << num(f.h_fit) << ", margin x largest "
        << num(o.margin * f.largest) << " -> h = " << num(f.h) << "\n";
  }
  const auto threshold = [&](std::size_t k) { return c.fit[k].largest > 0 ? c.fit[k].h : c.threshold_before[k]; };
  y << "# in a campaign's set:";
  for (std::size_t k = 0; k < 3; ++k) y << " fdi." << kKinds[k] << "_threshold: " << number_text(threshold(k)) << ",";
  y << " (and fdi.enabled: true)\nfdi:\n  enabled: true\n";
  for (std::size_t k = 0; k < 3; ++k)
    y << "  " << kKinds[k] << "_drift: " << number_text(c.drift[k]) << "\n  " << kKinds[k]
      << "_threshold: " << number_text(threshold(k)) << "\n";
  return y.str();
}

}  // namespace pamctl
