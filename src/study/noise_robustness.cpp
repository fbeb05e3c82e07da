/// @file noise_robustness.cpp
/// The noise-robustness study (study/noise_robustness.hpp): the grid of rig runs, in memory on a
/// small thread pool, its CSV and its figure script. The table and the report section are
/// report text (src/study/reproduction_report.cpp).

#include "pamctl/study/noise_robustness.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "pamctl/parallel.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {

namespace fs = std::filesystem;

namespace {

/// A double as YAML / CSV text that reads back to the same value.
std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// σ in counts as a label ("0.5").
std::string counts_text(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

NoiseRun measure(const std::string& controller, const std::string& reference, double counts, double sigma_rad,
                 const NoiseRobustnessOptions& opt) {
  const Scenario s =
      parse_scenario(noise_scenario_yaml(controller, reference, sigma_rad, opt),
                     "<noise robustness: " + controller + " on " + reference + ", " + counts_text(counts) + " counts>",
                     ".", "noise-robustness");
  // No Lyapunov re-run (it repeats the same trajectory) and no files: only the metrics count.
  const RunOutcome o = simulate_scenario(s, false);
  NoiseRun r;
  r.controller = controller;
  r.reference = reference;
  r.sigma_counts = counts;
  r.sigma_rad = sigma_rad;
  r.status = "ok";
  r.rules_per_joint = o.rule_count;
  r.step_ns = o.sim.controller_median_ns;
  if (o.sim.aborted) {
    r.status = "aborted";
    r.detail = o.sim.abort_reason;
  } else if (o.sim.safe_state) {
    r.status = "safe state";
    r.detail = o.sim.fault_reason;
  } else {
    for (const auto& j : o.metrics.joints) {
      r.rmse.push_back(j.rmse);
      r.max_abs_e.push_back(j.max_abs_e);
      r.tv.push_back(j.total_variation);
    }
  }
  return r;
}

double worst(const NoiseRun& r) { return *std::max_element(r.rmse.begin(), r.rmse.end()); }

}  // namespace

std::vector<std::string> noise_references() { return {"steps", "sinusoid"}; }

std::string noise_scenario_yaml(const std::string& controller, const std::string& reference, double sigma_rad,
                                const NoiseRobustnessOptions& opt) {
  std::string y = "plant: {type: pam-rig}\ncontroller: {type: " + controller +
                  "}\nsensors: {noise_std: " + exact(sigma_rad) + ", noise_seed: " + std::to_string(opt.noise_seed) +
                  "}\n";
  if (reference == "steps") {
    if (opt.steps_duration > 0) y += "simulation: {duration: " + exact(opt.steps_duration) + "}\n";
  } else if (reference == "sinusoid") {
    y += "reference: {type: sinusoid, amplitude: [0.6, 0.6], frequency: [0.1, 0.13]}\nsimulation: {duration: " +
         exact(opt.sinusoid_duration) + "}\nmetrics: {from: " + exact(opt.sinusoid_metrics_from) + "}\n";
  } else {
    throw std::invalid_argument("noise robustness: unknown reference '" + reference + "' (steps, sinusoid)");
  }
  return y;
}

double rig_encoder_resolution() {
  const double lsb = parse_scenario("plant: {type: pam-rig}\n", "<rig>").simulation.sensors.resolution();
  if (!(lsb > 0)) throw std::logic_error("noise robustness: the rig scenario has no encoder quantisation");
  return lsb;
}

NoiseRobustnessResult run_noise_robustness(const NoiseRobustnessOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  NoiseRobustnessResult res;
  res.controllers = opt.controllers.empty() ? tracking_controller_types() : opt.controllers;
  for (const auto& c : res.controllers) (void)controller_type(c);  // InputError naming the types
  res.references = noise_references();
  res.sigma_counts = opt.sigma_counts;
  res.resolution = rig_encoder_resolution();
  res.noise_seed = opt.noise_seed;
  {  // the windows as the scenarios have them (for the captions)
    const Scenario st = parse_scenario(noise_scenario_yaml(res.controllers.front(), "steps", 0, opt), "<steps>");
    res.steps_duration = st.simulation.duration;
    res.steps_metrics_from = st.metrics.t_from;
    res.steps_metrics_to = std::min(st.metrics.t_to, st.simulation.duration);
    const Scenario si = parse_scenario(noise_scenario_yaml(res.controllers.front(), "sinusoid", 0, opt), "<sinusoid>");
    res.sinusoid_duration = si.simulation.duration;
    res.sinusoid_metrics_from = si.metrics.t_from;
  }
  const std::size_t n = res.controllers.size() * res.references.size() * res.sigma_counts.size();
  res.runs.resize(n);
  if (opt.progress) opt.progress->begin("reproduce: noise robustness", static_cast<double>(n), "runs");
  res.threads = opt.threads ? opt.threads : std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
  // The longest runs first (the sinusoid's 60 s before the steps' 20 s), so that the pool's last
  // runs are short ones and no core waits long at the end; within a reference, σ by σ, every
  // controller of a (reference, σ) cell one after the other, so that their step times are taken
  // side by side (the rig's time-cost claim compares them cell by cell: rig_claims.cpp). Each
  // result at its own index, so the order changes no result.
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  const std::size_t cell = res.sigma_counts.size();
  auto simulated = [&](std::size_t i) {
    const std::string& ref = res.references[(i / cell) % res.references.size()];
    return ref == "sinusoid" ? res.sinusoid_duration : res.steps_duration;
  };
  auto key = [&](std::size_t i) {  // (−duration, reference, σ, controller)
    const std::size_t cr = i / cell;
    return std::make_tuple(-simulated(i), cr % res.references.size(), i % cell, cr / res.references.size());
  };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  try {
    parallel_for(n, res.threads, [&](std::size_t o, unsigned) {
      const std::size_t i = order[o];
      const std::size_t k = i % res.sigma_counts.size(), cr = i / res.sigma_counts.size();
      const std::string& c = res.controllers[cr / res.references.size()];
      const std::string& ref = res.references[cr % res.references.size()];
      const double counts = res.sigma_counts[k];
      res.runs[i] = measure(c, ref, counts, counts * res.resolution, opt);
      if (opt.progress) opt.progress->advance(c + " on " + ref + ", " + counts_text(counts) + " counts");
    });
  } catch (...) {
    if (opt.progress) opt.progress->end();
    throw;
  }
  if (opt.progress) opt.progress->end();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::string noise_robustness_csv(const NoiseRobustnessResult& r) {
  std::ostringstream c;
  c << "controller,reference,sigma_counts,sigma_rad,rmse_j1,rmse_j2,status\n";
  for (const auto& run : r.runs) {
    c << run.controller << "," << run.reference << "," << exact(run.sigma_counts) << "," << exact(run.sigma_rad);
    for (std::size_t j = 0; j < 2; ++j) c << "," << (j < run.rmse.size() ? exact(run.rmse[j]) : std::string());
    c << "," << run.status << "\n";
  }
  return c.str();
}

PlotScript noise_robustness_plot_script(const NoiseRobustnessResult& r, const fs::path& fig_dir) {
  PlotScript ps;
  std::ostringstream g;
  // One data block per reference and controller with a completed run: σ [counts], worst-joint
  // RMSE [rad] of the runs that completed. A controller without one is a key entry only.
  std::vector<std::vector<bool>> has(r.references.size(), std::vector<bool>(r.controllers.size(), false));
  for (std::size_t ri = 0; ri < r.references.size(); ++ri)
    for (std::size_t c = 0; c < r.controllers.size(); ++c) {
      std::ostringstream d;
      for (std::size_t k = 0; k < r.sigma_counts.size(); ++k)
        if (const NoiseRun& run = r.at(c, ri, k); run.status == "ok") {
          d << exact(run.sigma_counts) << " " << exact(std::max(worst(run), 1e-12)) << "\n";
          has[ri][c] = true;
        }
      if (has[ri][c]) g << "$d" << ri << "_" << c << " << EOD\n" << d.str() << "EOD\n";
    }
  double xmax = 0;
  for (const double s : r.sigma_counts) xmax = std::max(xmax, s);
  const std::string pad = exact(0.05 * std::max(xmax, 1.0));
  std::string xtics;
  for (const double v : r.sigma_counts) xtics += (xtics.empty() ? "" : ", ") + exact(v);
  for (const auto& [term, ext] : {std::pair<std::string, std::string>{"pngcairo size 1300,560 font 'Sans,10'", ".png"},
                                  {"svg size 1300,560 font 'Sans,10' dynamic", ".svg"}}) {
    const fs::path out = fig_dir / (std::string(kNoiseFigureStem) + ext);
    ps.outputs.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out)
      << "\nset multiplot layout 1,2 title 'Noise robustness on the PAM rig: RMSE against angle noise' noenhanced\n"
      << "set grid\nset logscale y\nset xrange [-" << pad << ":" << exact(xmax) << "+" << pad
      << "]\nset xlabel 'angle noise {/Symbol s} [encoder counts]'\nset ylabel 'RMSE, worst joint [rad]'\n"
      << "set xtics (" << xtics << ")\n";
    for (std::size_t ri = 0; ri < r.references.size(); ++ri) {
      const bool any = std::find(has[ri].begin(), has[ri].end(), true) != has[ri].end();
      g << "set title " << gnuplot_quote("(" + std::string(1, static_cast<char>('a' + ri)) + ") " + r.references[ri])
        << " noenhanced\n"
        << (any ? "set autoscale y\n" : "set yrange [1e-4:1]\n")
        // one key, beside the last panel (the controllers are the same in both)
        << (ri + 1 == r.references.size() ? "set key outside right noenhanced\n" : "unset key\n") << "plot ";
      for (std::size_t c = 0; c < r.controllers.size(); ++c) {
        const std::string style = overlay_style(c) + " pt " + std::to_string(c % 13 + 1);
        g << (c ? ", " : "");
        if (has[ri][c])
          g << "$d" << ri << "_" << c << " using 1:2 with linespoints " << style << " title "
            << gnuplot_quote(r.controllers[c]);
        else
          g << "keyentry with linespoints " << style << " title "
            << gnuplot_quote(r.controllers[c] + " (no run completed)");
      }
      g << "\n";
    }
    g << "unset multiplot\nunset output\nset autoscale y\nset xtics autofreq\n";
  }
  ps.text = g.str();
  return ps;
}

}  // namespace pamctl
