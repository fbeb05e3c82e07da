#include "pamctl/study/run.hpp"

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "pamctl/report/plot.hpp"

namespace pamctl {

StagedDirectory::StagedDirectory(std::filesystem::path target) : target_(std::move(target)) {
  const auto parent = target_.parent_path().empty() ? std::filesystem::path(".") : target_.parent_path();
  std::filesystem::create_directories(parent);
  std::random_device rd;
  for (int i = 0; i < 100; ++i) {
    auto cand = parent / ("." + target_.filename().string() + ".tmp-" + std::to_string(rd() % 1000000));
    if (std::filesystem::create_directory(cand)) {
      tmp_ = cand;
      return;
    }
  }
  throw std::runtime_error("cannot create a staging folder beside " + target_.string());
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(tmp_, ec);
  }
}

void StagedDirectory::commit() {
  std::error_code ec;
  if (std::filesystem::exists(target_)) std::filesystem::remove_all(target_);
  std::filesystem::rename(tmp_, target_, ec);
  if (ec) throw std::runtime_error("cannot move results into " + target_.string() + ": " + ec.message());
  committed_ = true;
}

RunOutcome simulate_scenario(const Scenario& s) {
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  RunOutcome r;
  r.sim = simulate(*plant, *ref, *ctrl, s.simulation);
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
  j["rule_count"] = r.rule_count;
  j["samples"] = r.sim.steps;
  j["period_s"] = s.simulation.period;
  j["wall_time_s"] = r.sim.wall_time_s;
  j["controller_median_ns"] = r.sim.controller_median_ns;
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

namespace {
void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + p.string());
}
}  // namespace

RunOutcome run_scenario(const Scenario& s, const std::filesystem::path& dir, const RunOptions& opt) {
  RunOutcome r = simulate_scenario(s);
  StagedDirectory stage(dir);
  write_text(stage.path() / "config.yaml", s.effective_yaml);
  if (r.sim.aborted) {
    r.sim.log.write_csv(stage.path() / "log.aborted.csv");
    write_text(stage.path() / "aborted.json", metrics_json(s, r));
  } else {
    r.sim.log.write_csv(stage.path() / "log.csv");
    write_text(stage.path() / "metrics.json", metrics_json(s, r));
    if (opt.plots) {
      std::filesystem::create_directory(stage.path() / "plots");
      RunPlotSpec ps;
      ps.csv = stage.path() / "log.csv";
      ps.out_dir = stage.path() / "plots";
      ps.title = r.controller + ", " + s.name;
      ps.dof = r.metrics.joints.size();
      ps.svg = opt.svg;
      plot_run(ps);
    }
  }
  stage.commit();
  r.dir = dir;
  return r;
}

}  // namespace pamctl
