/// @file report.cpp
/// What `pamctl identify` writes (identify.hpp): rig.yaml, identification.json/.md, the fit
/// figures; and the command itself.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pamctl/error.hpp"
#include "pamctl/identify/identify.hpp"
#include "pamctl/params.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"

namespace pamctl::identify {

namespace fs = std::filesystem;

namespace {

std::string num(double v) { return std::isfinite(v) ? number_text(v) : std::string(".nan"); }

std::string g(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}

std::string unit_of(const std::string& name) {
  for (const auto& i : fittable_parameters())
    if (i.name == name) return i.unit;
  return "";
}

/// "train/log.csv": the file and its folder (logs are often all called log.csv).
std::string short_name(const std::string& path) {
  const fs::path p(path);
  return p.has_parent_path() ? (p.parent_path().filename() / p.filename()).string() : p.string();
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

std::string rig_yaml(const PamRigConfig& r, const IdentifyResult* res) {
  std::ostringstream o;
  o << "# The PAM rig identified by `pamctl identify` (docs/identification.md). A scenario uses it as its\n"
       "# plant section: copy the `plant:` mapping into the scenario (initial_q etc. belong to the scenario).\n";
  if (res) {
    o << "# Identified parameters (estimate +- Jacobian-based standard error):\n";
    for (const auto& p : res->parameters)
      o << "#   " << p.spec.name << " = " << num(p.estimate) << " +- " << g(p.std_error) << "  (" << p.note << ")\n";
  }
  const PamJointConfig& j = r.joints.at(0);
  o << "plant:\n  type: pam-rig\n";
  o << "  P1: " << num(r.arm.P1) << "\n  P2: " << num(r.arm.P2) << "\n  length: " << num(r.arm.length)
    << "\n  gravity: " << (r.arm.gravity ? "true" : "false") << "\n  g: " << num(r.arm.g) << "\n";
  o << "  payload: " << num(r.payload) << "\n  supply_pressure: " << num(r.supply_pressure) << "\n";
  if (!r.supply_schedule.empty()) {
    o << "  supply_schedule: {t: [";
    for (std::size_t i = 0; i < r.supply_schedule.t.size(); ++i) o << (i ? ", " : "") << num(r.supply_schedule.t[i]);
    o << "], p: [";
    for (std::size_t i = 0; i < r.supply_schedule.v.size(); ++i) o << (i ? ", " : "") << num(r.supply_schedule.v[i]);
    o << "]}\n";
  }
  o << "  atmospheric_pressure: " << num(r.atmospheric_pressure) << "\n  temperature: " << num(r.temperature)
    << "\n  polytropic_index: " << num(r.polytropic_index) << "\n  initial_pressure: " << num(r.initial_pressure)
    << "\n  initial_mode: " << (r.initial_mode == InitialPressure::Balanced ? "balanced" : "equal") << "\n";
  o << "  pulley_radius: " << num(j.pulley_radius) << "\n  kappa0: " << num(j.kappa0) << "\n";
  const auto& m = j.muscle;
  o << "  muscle:\n    l0: " << num(m.l0) << "\n    r0: " << num(m.r0) << "\n    alpha0_deg: " << num(m.alpha0_deg)
    << "\n    eps_max: " << num(m.eps_max) << "\n    dead_volume: " << num(m.dead_volume) << "\n    volume_model: "
    << (m.volume_model == MuscleVolumeModel::EnergyConsistent ? "energy-consistent" : "braid-cylinder")
    << "\n    wall_stiffness: " << num(m.wall_stiffness) << "\n    wall_damping: " << num(m.wall_damping)
    << "\n    force_scale: " << num(m.force_scale) << "\n";
  const auto& v = j.valve;
  o << "  valve:\n    sonic_conductance: " << num(v.sonic_conductance)
    << "\n    critical_ratio: " << num(v.critical_ratio) << "\n    laminar_ratio: " << num(v.laminar_ratio)
    << "\n    leakage_conductance: " << num(v.leakage_conductance) << "\n    bandwidth: " << num(v.bandwidth_hz)
    << "\n    dead_band: " << num(v.dead_band) << "\n    blend: " << num(v.blend)
    << "\n    invert: " << (v.invert ? "true" : "false") << "\n";
  const auto& f = j.friction;
  o << "  friction:\n    coulomb: " << num(f.coulomb) << "\n    stiction: " << num(f.stiction)
    << "\n    stribeck_velocity: " << num(f.stribeck_velocity) << "\n    viscous: " << num(f.viscous)
    << "\n    smoothing_velocity: " << num(f.smoothing_velocity) << "\n";
  const auto& h = j.hysteresis;
  o << "  hysteresis:\n    enabled: " << (h.enabled ? "true" : "false") << "\n    elements: " << h.elements
    << "\n    width: " << num(h.width) << "\n    p_ref: " << num(h.p_ref) << "\n    slip_range: " << num(h.slip_range)
    << "\n    sharpness: " << h.sharpness << "\n";
  return o.str();
}

std::string identification_json(const IdentifyResult& r, const IdentifyConfig& cfg) {
  nlohmann::json j;
  j["base_model"] = cfg.base_source;
  j["declaration"] = cfg.source;
  j["initial_pressures"] = r.pressures_fitted ? "fitted per segment (nuisance)" : "logged";
  j["segment_s"] = cfg.segment;
  j["segments"] = r.segments;
  j["residuals"] = r.residuals;
  j["nuisance_parameters"] = r.nuisance;
  j["iterations"] = r.iterations;
  j["initial_cost"] = r.initial_cost;
  j["final_cost"] = r.final_cost;
  j["residual_variance"] = finite_or_null(r.sigma2);
  j["termination"] = r.termination;
  j["solution_usable"] = r.usable;
  j["covariance"] = r.covariance;
  j["wall_time_s"] = r.seconds;
  j["max_relative_std"] = cfg.max_relative_std;
  auto& ps = j["parameters"] = nlohmann::json::array();
  for (const auto& p : r.parameters)
    ps.push_back({{"name", p.spec.name},
                  {"unit", unit_of(p.spec.name)},
                  {"initial", p.spec.initial},
                  {"min", p.spec.min},
                  {"max", p.spec.max},
                  {"estimate", p.estimate},
                  {"std_error", finite_or_null(p.std_error)},
                  {"relative_std", finite_or_null(p.relative_std)},
                  {"identifiable", p.identifiable},
                  {"at_bound", p.at_bound},
                  {"note", p.note}});
  auto errs = [](const std::vector<LogError>& v) {
    auto a = nlohmann::json::array();
    for (const auto& e : v) {
      auto ri = nlohmann::json::array(), rd = nlohmann::json::array();
      for (double x : e.rmse_identified) ri.push_back(finite_or_null(x));
      for (double x : e.rmse_initial) rd.push_back(finite_or_null(x));
      a.push_back({{"log", e.log}, {"rmse_q_identified_rad", ri}, {"rmse_q_default_rad", rd}});
    }
    return a;
  };
  j["fit"] = errs(r.fit);
  j["held_out"] = errs(r.held_out);
  return j.dump(2) + "\n";
}

std::string identification_markdown(const IdentifyResult& r, const IdentifyConfig& cfg) {
  std::ostringstream o;
  o << "# Identification\n\n";
  o << "Model: " << cfg.base_source << ", with the parameters below fitted (declaration: " << cfg.source
    << "). Output error over " << r.segments << " segments of " << g(cfg.segment) << " s (each started from the "
    << "logged angles; initial pressures "
    << (r.pressures_fitted ? "fitted per segment as nuisance parameters" : "logged") << "), " << r.residuals
    << " residuals, " << r.nuisance << " nuisance parameters. Ceres: " << r.iterations << " iterations, cost "
    << g(r.initial_cost) << " -> " << g(r.final_cost) << " (" << r.termination << "). "
    << "Covariance: " << r.covariance << ".\n\n";
  o << "| parameter | unit | initial | bounds | estimate | std. error | rel. | identifiable |\n";
  o << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : r.parameters)
    o << "| " << p.spec.name << " | " << unit_of(p.spec.name) << " | " << g(p.spec.initial) << " | [" << g(p.spec.min)
      << ", " << g(p.spec.max) << "] | " << g(p.estimate, 5) << " | " << g(p.std_error, 3) << " | "
      << (std::isfinite(p.relative_std) ? g(100.0 * p.relative_std, 3) + " %" : "n/a") << " | "
      << (p.identifiable ? "yes" : "**no**") << " |\n";
  o << "\n";
  bool any = false;
  for (const auto& p : r.parameters)
    if (!p.identifiable || p.at_bound) {
      if (!any) o << "Notes:\n\n";
      any = true;
      o << "* **" << p.spec.name << "**: " << p.note << (p.at_bound && p.identifiable ? "" : "")
        << (p.identifiable ? "" : "; its estimate is not supported by the data and rig.yaml carries it only as a value")
        << ".\n";
    }
  if (any) o << "\n";
  o << "The standard errors are sqrt(diag((J^T J)^-1) * s^2), s^2 = sum r^2 / (m - p) = " << g(r.sigma2)
    << " (in units of the residual weights weight_q = " << g(cfg.weight_q) << " rad, weight_p = " << g(cfg.weight_p)
    << " Pa): they assume independent residuals of equal variance; output-error residuals are correlated in time, "
       "so read them as a lower bound on the uncertainty.\n\n";
  auto table = [&](const char* title, const std::vector<LogError>& v) {
    if (v.empty()) return;
    o << "## " << title
      << "\n\nAngle RMSE of the segment-wise simulation [rad] (default = the model before "
         "identification):\n\n| log | joint | default | identified |\n|---|---|---|---|\n";
    for (const auto& e : v)
      for (std::size_t j = 0; j < e.rmse_identified.size(); ++j)
        o << "| " << short_name(e.log) << " | " << j + 1 << " | " << g(e.rmse_initial[j]) << " | "
          << g(e.rmse_identified[j]) << " |\n";
    o << "\n";
  };
  table("Fit (training logs)", r.fit);
  table("Held-out prediction", r.held_out);
  if (r.held_out.empty()) o << "No held-out logs (use --held-out LOG... or --split F).\n\n";
  return o.str();
}

namespace {

/// A log cut in two at fraction (1 − split) of its rows.
std::pair<RunLog, RunLog> split_log(const RunLog& l, double split) {
  const std::size_t cut = static_cast<std::size_t>(std::llround((1.0 - split) * static_cast<double>(l.rows())));
  if (cut < 2 || l.rows() - cut < 2)
    throw InputError(l.source + ": --split " + g(split) + " leaves fewer than 2 rows on one side");
  auto part = [&](std::size_t a, std::size_t b, const std::string& tag) {
    RunLog o;
    o.source = l.source + tag;
    o.n = l.n;
    auto sl = [&](const std::vector<double>& v) {
      return std::vector<double>(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(b));
    };
    o.t = sl(l.t);
    o.line.assign(l.line.begin() + static_cast<long>(a), l.line.begin() + static_cast<long>(b));
    for (std::size_t j = 0; j < l.n; ++j) {
      o.u.push_back(sl(l.u[j]));
      o.q.push_back(sl(l.q[j]));
      if (l.has_pressures()) {
        o.pag.push_back(sl(l.pag[j]));
        o.pan.push_back(sl(l.pan[j]));
      }
    }
    return o;
  };
  return {part(0, cut, " (first part)"), part(cut, l.rows(), " (held-out part)")};
}

/// Writes fit_<stem>.csv for every log and, with `plots` and gnuplot, fit_<stem>_q<j>.png.
/// Returns whether the figures were drawn (identification.md links them only then).
bool write_figures(const std::vector<const RunLog*>& logs, const std::vector<std::string>& stems,
                   const IdentifyResult& r, const fs::path& dir, bool plots, std::vector<std::string>& notes) {
  std::string script;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const RunLog& l = *logs[i];
    const LogError& e = i < r.fit.size() ? r.fit[i] : r.held_out[i - r.fit.size()];
    const auto &qd = e.q_initial, &qi = e.q_identified;
    std::ostringstream csv;
    csv << "t";
    for (std::size_t j = 1; j <= l.n; ++j) csv << ",q_log" << j << ",q_default" << j << ",q_identified" << j;
    csv << "\n";
    for (std::size_t k = 0; k < l.rows(); ++k) {
      csv << number_text(l.t[k]);
      for (std::size_t j = 0; j < l.n; ++j)
        csv << "," << number_text(l.q[j][k]) << "," << num(qd[j][k]) << "," << num(qi[j][k]);
      csv << "\n";
    }
    const std::string name = "fit_" + stems[i];
    write_text(dir / (name + ".csv"), csv.str());
    for (std::size_t j = 1; j <= l.n; ++j) {
      const std::string J = std::to_string(j);
      script += "set output " + gnuplot_quote(dir / (name + "_q" + J + ".png")) + "\n";
      script +=
          "set title " + gnuplot_quote(short_name(l.source) + ", joint " + J + " (segment-wise simulation)") + "\n";
      script +=
          "plot " + gnuplot_quote(dir / (name + ".csv")) + " using 1:" + std::to_string(3 * j - 1) +
          " with lines lw 2 lc rgb '#000000' title 'logged', '' using 1:" + std::to_string(3 * j) +
          " with lines lw 1.5 dt 2 lc rgb '#d95f02' title 'default model', '' using 1:" + std::to_string(3 * j + 1) +
          " with lines lw 1.5 lc rgb '#1b9e77' title 'identified'\n";
    }
  }
  if (!plots) return false;
  if (!gnuplot_available()) {
    notes.push_back("figures skipped: gnuplot not found (the fit_*.csv files hold the curves)");
    return false;
  }
  run_gnuplot(
      "set terminal pngcairo size 1000,420 enhanced font ',10'\nset datafile separator ','\n"
      "set key top right\nset grid\nset xlabel 'time [s]'\nset ylabel 'joint angle [rad]'\n"
      "set datafile missing 'NaN'\n" +
          script,
      dir);
  return true;
}

}  // namespace

int run_identify(const IdentifyCommand& c) {
  // Everything is read and checked before anything is written.
  if (c.logs.empty()) throw InputError("identify: give at least one log file");
  if (c.config.empty()) throw InputError("identify: --params FILE is required (the declared parameters and bounds)");
  if (!(c.split >= 0.0 && c.split < 1.0)) throw InputError("--split: expected a fraction in [0, 1)");
  if (c.split > 0.0 && !c.held_out.empty()) throw InputError("--split and --held-out exclude each other");
  IdentifyConfig cfg = read_identify_config(c.config);
  if (!c.columns.empty()) cfg.columns = read_column_map(c.columns);
  std::vector<RunLog> logs, held;
  for (const auto& p : c.logs) logs.push_back(read_run_log(p, cfg.columns, cfg.base.atmospheric_pressure));
  for (const auto& p : c.held_out) held.push_back(read_run_log(p, cfg.columns, cfg.base.atmospheric_pressure));
  if (c.split > 0.0) {
    std::vector<RunLog> train;
    for (const auto& l : logs) {
      auto [a, b] = split_log(l, c.split);
      train.push_back(std::move(a));
      held.push_back(std::move(b));
    }
    logs = std::move(train);
  }
  const fs::path dir = c.out.empty() ? fs::path("results") / "identify" : fs::path(c.out);
  OutputDir out(dir, c.force, "identify", fs::path(c.config).stem().string());
  const IdentifyResult r = identify(logs, cfg, held);
  std::vector<std::string> notes;
  std::vector<const RunLog*> all;
  std::vector<std::string> stems;
  for (std::size_t i = 0; i < logs.size(); ++i)
    all.push_back(&logs[i]), stems.push_back("train" + std::to_string(i + 1));
  for (std::size_t i = 0; i < held.size(); ++i)
    all.push_back(&held[i]), stems.push_back("heldout" + std::to_string(i + 1));
  const bool drawn = write_figures(all, stems, r, out.path(), c.plots, notes);
  write_text(out.path() / "rig.yaml", rig_yaml(r.identified, &r));
  write_text(out.path() / "identification.json", identification_json(r, cfg));
  std::string md = identification_markdown(r, cfg);
  md += "## Figures\n\n";
  if (drawn) {
    for (std::size_t i = 0; i < all.size(); ++i)
      for (std::size_t j = 1; j <= all[i]->n; ++j)
        md += "![" + stems[i] + " joint " + std::to_string(j) + "](fit_" + stems[i] + "_q" + std::to_string(j) +
              ".png)\n";
  } else {
    // Only what is in the folder: the curves' CSV files (no figure was drawn to link).
    md += std::string(c.plots ? "Not drawn" : "Not drawn (--no-plots)") + "; the curves (logged, default and " +
          "identified angles per joint) are in";
    for (std::size_t i = 0; i < all.size(); ++i)
      md += std::string(i ? "," : "") + " [fit_" + stems[i] + ".csv](fit_" + stems[i] + ".csv)";
    md += ".\n";
  }
  for (const auto& n : notes) md += "\n" + n + "\n";
  write_text(out.path() / "identification.md", md);
  out.commit();
  if (!c.quiet) {
    std::printf("identify: %zu parameters, %zu segments, %d iterations, cost %.4g -> %.4g (%.1f s)\n",
                r.parameters.size(), r.segments, r.iterations, r.initial_cost, r.final_cost, r.seconds);
    for (const auto& p : r.parameters)
      std::printf("  %-28s %-12s +- %-10s %s\n", p.spec.name.c_str(), g(p.estimate, 5).c_str(),
                  g(p.std_error, 3).c_str(), p.note.c_str());
    for (const auto& e : r.held_out)
      std::printf("  held-out %s: RMSE q default %s rad, identified %s rad (mean over joints)\n", e.log.c_str(),
                  g(mean(e.rmse_initial)).c_str(), g(mean(e.rmse_identified)).c_str());
    for (const auto& n : notes) std::printf("  %s\n", n.c_str());
    std::printf("written: %s (rig.yaml, identification.json, identification.md, fit_*.csv%s)\n", dir.c_str(),
                drawn ? ", fit figures" : "");
  }
  return 0;
}

}  // namespace pamctl::identify
