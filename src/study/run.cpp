#include "pamctl/study/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "controller_figures.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fdi/summary_json.hpp"
#include "pamctl/fuzzy/export.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "pamctl/io/mat.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"

namespace pamctl {

RunOutcome simulate_scenario(const Scenario& s, bool lyapunov, SimObserver* observer) {
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  std::shared_ptr<Controller> ctrl = make_controller(s);
  RunOutcome r;
  r.sim = simulate(*plant, *ref, *ctrl, s.simulation, observer);
  if (lyapunov && !r.sim.aborted) {
    // Lyapunov monitor (eq 38) a posteriori: θ* is the final θ, so the run is repeated with
    // θ* known. The loop is deterministic: the second run is the same trajectory.
    if (LyapunovRerun again = lyapunov_rerun_of(*ctrl); again.controller) {
      r.sim = simulate(*plant, *ref, *again.controller, s.simulation, observer);
      if (!introspect(*again.controller).ended_at_lyapunov_reference())
        throw NumericalError("Lyapunov monitor: the repeated run is not identical (non-deterministic loop)");
      r.lyapunov = check_lyapunov(r.sim.log, again.s_bound);
      ctrl = std::move(again.controller);
    }
  }
  r.final_controller = ctrl;
  r.controller = std::string(ctrl->name());
  r.rule_count = introspect(*ctrl).rule_count();
  if (!r.sim.aborted) {
    MetricsConfig mc = s.metrics;
    r.metrics = compute_metrics(r.sim.log, mc, plant->input_name());
  }
  return r;
}

std::string metrics_json(const Scenario& s, const RunOutcome& r) {
  nlohmann::ordered_json j;
  j["scenario"] = s.name;
  j["controller"] = r.controller;
  j["status"] = r.sim.aborted ? "aborted" : "ok";
  if (r.sim.aborted) {
    j["abort_time_s"] = r.sim.abort_time;
    j["abort_reason"] = r.sim.abort_reason;
  }
  j["supervisor"] = {{"safe_state", r.sim.safe_state},
                     {"safe_state_time_s", r.sim.safe_state ? nlohmann::ordered_json(r.sim.safe_state_time)
                                                            : nlohmann::ordered_json(nullptr)},
                     {"fault", r.sim.fault_reason},
                     {"saturated_samples", r.sim.saturated_samples},
                     {"frozen_samples", r.sim.frozen_samples}};
  if (r.sim.fdi.enabled) j["fdi"] = fdi::summary_json(r.sim.fdi);
  j["rule_count"] = r.rule_count;
  j["samples"] = r.sim.steps;
  j["period_s"] = s.simulation.period;
  j["wall_time_s"] = r.sim.wall_time_s;
  j["controller_median_ns"] = r.sim.controller_median_ns;
  if (r.lyapunov.available) {
    j["lyapunov"] = {{"theta_star", "final adapted consequents (a posteriori)"},
                     {"s_bound", r.lyapunov.s_bound},
                     {"violation_fraction", r.lyapunov.violation_fraction},
                     {"increase_fraction", r.lyapunov.increase_fraction},
                     {"V_start", r.lyapunov.V0},
                     {"V_end", r.lyapunov.Vend}};
  }
  if (!r.sim.aborted) {
    j["window"] = {{"from_s", r.metrics.window_from},
                   {"to_s", r.metrics.window_to},
                   {"samples", r.metrics.samples},
                   {"hf_cutoff_hz", r.metrics.config.hf_cutoff_hz}};
    auto& js = j["joints"];
    js = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < r.metrics.joints.size(); ++i) {
      const auto& m = r.metrics.joints[i];
      js.push_back({{"joint", i + 1},
                    {"rmse_rad", m.rmse},
                    {"max_abs_e_rad", m.max_abs_e},
                    {"iae_rad_s", m.iae},
                    {"itae_rad_s2", m.itae},
                    {"control_energy", m.energy},
                    {"total_variation", m.total_variation},
                    {"total_variation_rate", m.tv_rate},
                    {"hf_ratio", m.hf_ratio},
                    {"rms_s", m.rms_s}});
    }
  }
  return j.dump(2) + "\n";
}

void write_text_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}

void write_text_file_atomic(const std::filesystem::path& p, const std::string& text) {
  const std::filesystem::path tmp = p.string() + ".partial";
  write_text_file(tmp, text);
  std::filesystem::rename(tmp, p);
}

std::vector<PlotScript> controller_figure_scripts(const Controller& ctrl, const std::filesystem::path& dir,
                                                  const std::string& title, bool svg) {
  const auto memberships = introspect(ctrl).membership_figures();
  const auto outs = ctrl.dof() == 2 ? introspect(ctrl).adapted_surface_names() : std::vector<std::string>{};
  std::vector<PlotScript> scripts;
  if (memberships.empty() && outs.empty()) return scripts;
  const auto plots = dir / "plots";
  std::filesystem::create_directories(plots);
  // Membership functions (EAFSMC: Figure 8, the grid system and the single-input systems).
  auto mf_csv = [&](const fuzzy::InputPartition& p, const std::string& file) {
    std::ofstream f(dir / file);
    std::vector<std::string> names;
    f << "s";
    for (const auto& mf : p.mfs()) {
      f << "," << mf.name;
      names.push_back(mf.name);
    }
    f << "\n";
    for (int i = 0; i <= 800; ++i) {
      const double s = -2.0 + 4.0 * i / 800.0;
      f << s;
      for (const auto& mf : p.mfs()) f << "," << mf.eval(s);
      f << "\n";
    }
    if (!f) throw std::runtime_error("cannot write " + (dir / file).string());
    return names;
  };
  for (const auto& m : memberships) {
    const auto names = mf_csv(*m.partition, m.stem + ".csv");
    scripts.push_back(membership_plot_script(dir / (m.stem + ".csv"), plots, names, m.title, m.stem, svg));
  }
  // Adapted estimates (EAFSMC: F̂_j(s), b̂_jk(s)) over the (s1, s2) plane (2-joint controllers).
  if (outs.empty()) return scripts;
  {
    std::ofstream f(dir / "surfaces.csv");
    f << "s1,s2";
    for (const auto& o : outs) f << "," << o;
    f << "\n";
    Eigen::VectorXd sv(2);
    std::vector<double> v(outs.size());
    for (int i = 0; i <= 40; ++i) {
      for (int k = 0; k <= 40; ++k) {
        sv << -2.0 + 0.1 * i, -2.0 + 0.1 * k;
        introspect(ctrl).adapted_surface(sv, v.data());
        f << sv[0] << "," << sv[1];
        for (const double x : v) f << "," << x;
        f << "\n";
      }
      f << "\n";
    }
    if (!f) throw std::runtime_error("cannot write surfaces.csv");
  }
  scripts.push_back(surfaces_plot_script(dir / "surfaces.csv", plots, outs, title, svg));
  return scripts;
}

std::vector<std::filesystem::path> write_controller_figures(const Controller& ctrl, const std::filesystem::path& dir,
                                                            const std::string& title, bool svg) {
  std::vector<std::filesystem::path> written;
  for (const PlotScript& ps : controller_figure_scripts(ctrl, dir, title, svg)) {
    run_gnuplot(ps.text, dir / "plots");
    written.insert(written.end(), ps.outputs.begin(), ps.outputs.end());
  }
  return written;
}

std::vector<std::size_t> check_fuzzy_snapshots(const Scenario& s, const std::vector<double>& times) {
  std::vector<std::size_t> k;
  const double T = s.simulation.duration, dt = s.simulation.period;
  for (const double t : times) {
    if (!(std::isfinite(t) && t > 0.0 && t <= T)) {
      char b[200];
      std::snprintf(b, sizeof b, "--fuzzy-snapshots: %g s is outside the run of scenario '%s': allowed (0, %g] s", t,
                    s.name.c_str(), T);
      throw InputError(b);
    }
    const auto sample = static_cast<std::size_t>(std::llround(t / dt));
    if (sample == 0) {
      char b[240];
      std::snprintf(b, sizeof b,
                    "--fuzzy-snapshots: %g s is nearer to t = 0 than to the first sample after it (the period of "
                    "scenario '%s' is %g s): allowed [%g, %g] s",
                    t, s.name.c_str(), dt, dt / 2, T);
      throw InputError(b);
    }
    k.push_back(sample);
  }
  std::sort(k.begin(), k.end());
  if (const auto twice = std::adjacent_find(k.begin(), k.end()); twice != k.end()) {
    char b[240];
    std::snprintf(b, sizeof b,
                  "--fuzzy-snapshots: two of the times fall on the same sample, t = %.10g s (the period of scenario "
                  "'%s' is %g s): give each time once",
                  static_cast<double>(*twice) * dt, s.name.c_str(), dt);
    throw InputError(b);
  }
  return k;
}

std::string fuzzy_snapshot_folder(double t) {
  char b[64];
  std::snprintf(b, sizeof b, "at-%.10gs", t);
  return b;
}

namespace {

/// A run's observer: takes the controller's fuzzy systems at the snapshot samples, forwards
/// progress and, in the first run only (not the Lyapunov repeat), every sample to `live`
/// (RunOptions::live).
class RunObserver final : public SimObserver {
 public:
  RunObserver(std::vector<std::size_t> samples, double period, SimObserver* progress, SimObserver* live)
      : samples_(std::move(samples)), period_(period), progress_(progress), live_(live) {}
  void on_progress(double t, double duration) override {
    if (t == 0.0) ++runs_;
    if (progress_) progress_->on_progress(t, duration);
  }
  [[nodiscard]] bool wants_samples() const override { return live_ != nullptr && live_->wants_samples(); }
  void on_sample(double t, const double* row, const Supervisor& supervisor) override {
    if (runs_ <= 1) live_->on_sample(t, row, supervisor);
  }
  [[nodiscard]] std::vector<std::size_t> snapshot_samples() const override { return samples_; }
  void on_snapshot(std::size_t k, double /*t*/, const Controller& c) override {
    taken_[k] = introspect(c).fuzzy_systems();  // the Lyapunov repeat takes the same ones again
  }
  /// Writes DIR/fuzzy/at-<T>s/ for every snapshot; returns the files.
  std::vector<std::filesystem::path> write_snapshots(const std::filesystem::path& dir) const {
    std::vector<std::filesystem::path> all;
    for (const auto& [k, systems] : taken_)
      for (auto& p :
           fuzzy::write_fuzzy_systems(systems, dir / "fuzzy" / fuzzy_snapshot_folder(static_cast<double>(k) * period_)))
        all.push_back(std::move(p));
    return all;
  }

 private:
  std::vector<std::size_t> samples_;
  double period_;
  SimObserver* progress_;
  SimObserver* live_;
  int runs_ = 0;
  std::map<std::size_t, std::vector<fuzzy::FuzzySystem>> taken_;
};

}  // namespace

RunOutcome run_scenario(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt) {
  check_log_budget(s);  // limits before work, with the file's name
  (void)check_fuzzy_snapshots(s, opt.fuzzy_snapshots);
  OutputDir out(dir, opt.force, opt.command, s.name);
  RunOutcome r = run_scenario_in(s, out.path(), opt);
  out.commit();
  r.dir = dir;
  return r;
}

RunOutcome run_scenario_in(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt) {
  std::unique_ptr<SimProgress> progress;
  if (opt.progress) progress = std::make_unique<SimProgress>(*opt.progress);
  RunObserver observer(check_fuzzy_snapshots(s, opt.fuzzy_snapshots), s.simulation.period, progress.get(), opt.live);
  RunOutcome r = simulate_scenario(s, opt.lyapunov, &observer);
  std::filesystem::create_directories(dir);
  write_text_file(dir / "config.yaml", s.effective_yaml);
  if (r.sim.aborted) {
    r.sim.log.write_csv(dir / "log.aborted.csv");
    if (opt.mat) write_log_mat(dir / "log.aborted.mat", r.sim.log, nullptr, s.effective_yaml, s.name);
    write_text_file(dir / "aborted.json", metrics_json(s, r));
  } else {
    r.sim.log.write_csv(dir / "log.csv");
    if (opt.mat) write_log_mat(dir / "log.mat", r.sim.log, &r.metrics, s.effective_yaml, s.name);
    write_text_file(dir / "metrics.json", metrics_json(s, r));
    if (opt.plots) {
      std::filesystem::create_directory(dir / "plots");
      RunPlotSpec ps;
      ps.csv = dir / "log.csv";
      ps.out_dir = dir / "plots";
      ps.title = r.controller + ", " + s.name;
      ps.dof = r.metrics.joints.size();
      ps.svg = opt.svg;
      plot_run(ps);
      write_controller_figures(*r.final_controller, dir, ps.title, opt.svg);
    }
    // The adapted fuzzy systems as FLL and FIS (EAFSMC: F̂_j, b̂_jk, ĥ_j at the end of the run).
    (void)fuzzy::write_fuzzy_systems(introspect(*r.final_controller).fuzzy_systems(), dir / "fuzzy");
    (void)observer.write_snapshots(dir);
  }
  r.dir = dir;
  return r;
}

}  // namespace pamctl
