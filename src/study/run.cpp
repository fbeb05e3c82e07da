#include "pamctl/study/run.hpp"

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"

namespace pamctl {

namespace {
LyapunovCheck check_lyapunov(const SignalLog& log, const EafsmcConfig& c) {
  LyapunovCheck out;
  out.available = true;
  out.s_bound = c.lyapunov_s_bound;
  for (std::size_t j = 1; log.has("ctrl.V" + std::to_string(j)); ++j) {
    const auto V = log.column("ctrl.V" + std::to_string(j));
    const auto sj = log.column("s" + std::to_string(j));
    std::size_t inc = 0, viol = 0;
    for (std::size_t k = 1; k < V.size(); ++k) {
      if (V[k] > V[k - 1]) {
        ++inc;
        if (std::abs(sj[k - 1]) > c.lyapunov_s_bound) ++viol;
      }
    }
    const double n = V.size() > 1 ? static_cast<double>(V.size() - 1) : 1.0;
    out.increase_fraction.push_back(static_cast<double>(inc) / n);
    out.violation_fraction.push_back(static_cast<double>(viol) / n);
    out.V0.push_back(V.empty() ? 0.0 : V.front());
    out.Vend.push_back(V.empty() ? 0.0 : V.back());
  }
  return out;
}
}  // namespace

RunOutcome simulate_scenario(const Scenario& s, bool lyapunov, SimObserver* observer) {
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  std::shared_ptr<Controller> ctrl = make_controller(s);
  RunOutcome r;
  r.sim = simulate(*plant, *ref, *ctrl, s.simulation, observer);
  if (auto* ea = dynamic_cast<Eafsmc*>(ctrl.get());
      ea && lyapunov && !r.sim.aborted && s.controller.get<EafsmcConfig>().log_lyapunov) {
    // Lyapunov monitor (eq 38) a posteriori: θ* is the final θ, so the run is repeated with
    // θ* known. The loop is deterministic: the second run is the same trajectory.
    const EafsmcState theta_star = ea->state();
    auto again = std::make_shared<Eafsmc>(s.controller.get<EafsmcConfig>());
    again->set_lyapunov_reference(theta_star);
    r.sim = simulate(*plant, *ref, *again, s.simulation, observer);
    if ((again->state().grid - theta_star.grid).cwiseAbs().maxCoeff() != 0.0)
      throw NumericalError("Lyapunov monitor: the repeated run is not identical (non-deterministic loop)");
    r.lyapunov = check_lyapunov(r.sim.log, s.controller.get<EafsmcConfig>());
    ctrl = again;
  }
  r.final_controller = ctrl;
  r.controller = std::string(ctrl->name());
  r.rule_count = ctrl->rule_count();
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

void write_eafsmc_figures(const Eafsmc& ea, const std::filesystem::path& dir, const std::string& title, bool svg) {
  const auto plots = dir / "plots";
  std::filesystem::create_directories(plots);
  // Figure 8: membership functions of the grid system and of the single-input systems.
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
  const auto names = mf_csv(ea.config().mf_grid, "membership_grid.csv");
  plot_membership(dir / "membership_grid.csv", plots, names, "membership functions of s_j (grid systems F, B; eq 46)",
                  "membership_grid", svg);
  const auto names1 = mf_csv(ea.config().mf_single, "membership_single.csv");
  plot_membership(dir / "membership_single.csv", plots, names1, "membership functions of s_j (single-input H_j)",
                  "membership_single", svg);
  // Adapted F̂_j(s), b̂_jk(s) over the (s1, s2) plane (2-joint controllers).
  if (ea.dof() != 2) return;
  std::vector<std::string> outs{"F1", "F2", "B11", "B12", "B21", "B22"};
  {
    std::ofstream f(dir / "surfaces.csv");
    f << "s1,s2,F1,F2,B11,B12,B21,B22\n";
    Eigen::VectorXd F, H, sv(2);
    Eigen::MatrixXd B;
    for (int i = 0; i <= 40; ++i) {
      for (int k = 0; k <= 40; ++k) {
        sv << -2.0 + 0.1 * i, -2.0 + 0.1 * k;
        ea.evaluate(sv, F, B, H);
        f << sv[0] << "," << sv[1] << "," << F[0] << "," << F[1] << "," << B(0, 0) << "," << B(0, 1) << "," << B(1, 0)
          << "," << B(1, 1) << "\n";
      }
      f << "\n";
    }
    if (!f) throw std::runtime_error("cannot write surfaces.csv");
  }
  plot_surfaces(dir / "surfaces.csv", plots, outs, title, svg);
}

RunOutcome run_scenario(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt) {
  check_log_budget(s);  // limits before work, with the file's name
  OutputDir out(dir, opt.force, opt.command, s.name);
  RunOutcome r = run_scenario_in(s, out.path(), opt);
  out.commit();
  r.dir = dir;
  return r;
}

RunOutcome run_scenario_in(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt) {
  std::unique_ptr<SimProgress> observer;
  if (opt.progress) observer = std::make_unique<SimProgress>(*opt.progress);
  RunOutcome r = simulate_scenario(s, opt.lyapunov, observer.get());
  std::filesystem::create_directories(dir);
  write_text_file(dir / "config.yaml", s.effective_yaml);
  if (r.sim.aborted) {
    r.sim.log.write_csv(dir / "log.aborted.csv");
    write_text_file(dir / "aborted.json", metrics_json(s, r));
  } else {
    r.sim.log.write_csv(dir / "log.csv");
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
      if (const auto* ea = dynamic_cast<const Eafsmc*>(r.final_controller.get()))
        write_eafsmc_figures(*ea, dir, ps.title, opt.svg);
    }
  }
  r.dir = dir;
  return r;
}

}  // namespace pamctl
