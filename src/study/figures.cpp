/// @file figures.cpp
/// The figures of `pamctl reproduce`: the paper's Figures 4–13 from the study's logs, Figure 8
/// and the adapted surfaces from the adapted EAFSMC (its study hooks), and the overlays the
/// paper does not have; with the caption of each (report_figures).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <thread>
#include <tuple>

#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/progress.hpp"
#include "reproduce_parts.hpp"

namespace pamctl::reproduce_detail {

namespace fs = std::filesystem;

namespace {

std::string fmt(double v) { return format_number(v); }

// ---- figures ---------------------------------------------------------------------------------

struct Terms {
  std::vector<std::pair<std::string, std::string>> list;
};

Terms terms(const std::string& size) {
  return {{{"pngcairo size " + size + " font 'Sans,10'", ".png"},
           {"svg size " + size + " font 'Sans,10' dynamic", ".svg"}}};
}

/// The zoom of a control-input figure: the signal from t_from on, with the y-range it spans
/// there (the initial transient of an adaptive controller, ~480 N m, flattens the rest).
struct Zoom {
  double t_from = 0.5, lo = 0, hi = 0;
};

Zoom zoom_after(const SignalLog& log, const std::string& sig, double t_from) {
  Zoom z{t_from, 0, 0};
  const std::size_t c = log.index(sig);
  bool first = true;
  for (std::size_t r = 0; r < log.rows(); ++r)
    if (log.at(r, 0) >= t_from) {
      const double v = log.at(r, c);
      z.lo = first ? v : std::min(z.lo, v);
      z.hi = first ? v : std::max(z.hi, v);
      first = false;
    }
  const double pad = 0.05 * std::max(z.hi - z.lo, 1e-9);
  z.lo -= pad;
  z.hi += pad;
  return z;
}

/// The band of the precision claim (Figures 9, 11: errors within ±0.005 rad), drawn on the error figures.
constexpr double kClaimBand = 0.005;

/// The zoom of an error figure: e_j from t_from on, its range there widened to show the claim's band.
Zoom error_zoom(const SignalLog& log, const std::string& sig, double t_from) {
  Zoom z = zoom_after(log, sig, t_from);
  z.lo = std::min(z.lo, -1.6 * kClaimBand);
  z.hi = std::max(z.hi, 1.6 * kClaimBand);
  return z;
}

/// Paper-style figure from one log: (a) above (b), and with a zoom, for a control input the
/// zoomed (a) between them, for a tracking figure the error after the transient with the claim's
/// band below (b).
void paper_figure(std::ostringstream& g, const fs::path& out_stem, const std::string& title, const fs::path& csv,
                  const std::string& input, const std::string& J, bool tracking, const std::optional<Zoom>& zoom,
                  std::vector<fs::path>& files) {
  const std::string in = (input == "tau" ? "{/Symbol t}" : input) + "_" + J;
  for (const auto& [term, ext] : terms(zoom ? "900,980" : "900,700").list) {
    const fs::path out = fs::path(out_stem.string() + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out) << "\nset multiplot layout " << (zoom ? 3 : 2)
      << ",1 title " << gnuplot_quote(title)
      << " noenhanced\nset grid\nset key top right box opaque\nset xlabel 'time t [s]'\n";
    if (tracking) {
      g << "set title '(a) tracking, joint " << J << "'\nset ylabel 'q_" << J << " [rad]'\nplot " << gnuplot_quote(csv)
        << " using 't':'qd" << J << "' with lines dt 2 lw 2 lc rgb '#d62728' title 'desired (dash)', "
        << gnuplot_quote(csv) << " using 't':'q" << J << "' with lines lw 1.5 lc rgb '#1f77b4' title 'actual (solid)'\n"
        << "set title '(b) tracking error, joint " << J << "'\nset ylabel 'e_" << J << " = q_" << J << " - q^d_" << J
        << " [rad]'\nplot " << gnuplot_quote(csv) << " using 't':'e" << J
        << "' with lines lw 1.5 lc rgb '#1f77b4' title 'e_" << J << "'\n";
      if (zoom)  // after the transient, with the claim's band: the 0.5 rad start no longer sets the scale
        g << "set title '(c) tracking error after the transient, joint " << J << ", t ≥ " << fmt(zoom->t_from)
          << " s, with the claim''s ±" << fmt(kClaimBand) << " rad band'\nset xrange [" << zoom->t_from
          << ":*]\nset yrange [" << zoom->lo << ":" << zoom->hi << "]\nset object 2 rect from graph 0, first "
          << -kClaimBand << " to graph 1, first " << kClaimBand
          << " fc rgb '#2ca02c' fs transparent solid 0.12 noborder behind\nplot " << gnuplot_quote(csv)
          << " using 't':'e" << J << "' with lines lw 1.5 lc rgb '#1f77b4' title 'e_" << J << "', " << kClaimBand
          << " with lines dt 2 lw 1.5 lc rgb '#2ca02c' title '±" << fmt(kClaimBand) << " rad (claim)', " << -kClaimBand
          << " with lines dt 2 lw 1.5 lc rgb '#2ca02c' notitle\nunset object 2\nset autoscale xy\n";
    } else {
      const std::string plot_in =
          gnuplot_quote(csv) + " using 't':'" + input + J + "' with lines lw 1 lc rgb '#2ca02c' title '" + in + "'\n";
      g << "set title '(a) control input, joint " << J << "'\nset ylabel " << gnuplot_quote(input_axis_label(input, J))
        << "\nplot " << plot_in;
      if (zoom)
        g << "set title '(a, zoom) control input, joint " << J << ", t ≥ " << fmt(zoom->t_from)
          << " s (after the initial transient)'\nset xrange [" << zoom->t_from << ":*]\nset yrange [" << zoom->lo << ":"
          << zoom->hi << "]\nplot " << plot_in << "set autoscale xy\n";
      g << "set title '(b) sliding surface, joint " << J << "'\nset ylabel 's_" << J << " [rad/s]'\nplot "
        << gnuplot_quote(csv) << " using 't':'s" << J << "' with lines lw 1 lc rgb '#9467bd' title 's_" << J << "'\n";
    }
    g << "unset multiplot\nunset output\n";
  }
}

/// End-effector position of a two-link arm with equal links, from the log's angle columns.
std::pair<double, double> tip(const SignalLog& log, std::size_t r, const char* q, double l) {
  const double a = log.at(r, log.index(std::string(q) + "1")), b = log.at(r, log.index(std::string(q) + "2"));
  return {l * std::cos(a) + l * std::cos(a + b), l * std::sin(a) + l * std::sin(a + b)};
}

void ellipse_figures(std::ostringstream& g, const fs::path& fig, const fs::path& runs,
                     const std::vector<std::pair<std::string, std::string>>& who,
                     const std::map<std::string, RunOutcome>& outs, double l, std::vector<fs::path>& files) {
  const std::string L = fmt(l);
  const std::string xd = "(" + L + "*cos(column('qd1'))+" + L + "*cos(column('qd1')+column('qd2')))";
  const std::string yd = "(" + L + "*sin(column('qd1'))+" + L + "*sin(column('qd1')+column('qd2')))";
  const std::string x = "(" + L + "*cos(column('q1'))+" + L + "*cos(column('q1')+column('q2')))";
  const std::string y = "(" + L + "*sin(column('q1'))+" + L + "*sin(column('q1')+column('q2')))";
  // The zoom: around the desired point where a plotted path is farthest from it, 2.5 times that far.
  double worst_d = 0, zx = 0, zy = 0;
  for (const auto& [label, title] : who) {
    const SignalLog& log = outs.at(label).sim.log;
    for (std::size_t r = 0; r < log.rows(); r += 10) {
      const auto [px, py] = tip(log, r, "q", l);
      const auto [dx, dy] = tip(log, r, "qd", l);
      if (std::hypot(px - dx, py - dy) > worst_d)
        std::tie(worst_d, zx, zy) = std::tuple(std::hypot(px - dx, py - dy), dx, dy);
    }
  }
  const double w = std::max(2.5 * worst_d, 1e-3);
  auto curves = [&](unsigned every) {  // the desired path first, below the others
    std::ostringstream c;
    c << gnuplot_quote(runs / who[0].first / "log.csv") << " every " << every << " using " << xd << ":" << yd
      << " with lines dt 2 lw 2 lc rgb 'black' title 'desired (black, dashed)'";
    for (std::size_t i = 0; i < who.size(); ++i)
      c << ", " << gnuplot_quote(runs / who[i].first / "log.csv") << " every " << every << " using " << x << ":" << y
        << " with lines " << overlay_style(i) << " title '" << who[i].second << "'";
    return c.str();
  };
  for (const auto& [term, ext] : terms("1300,620").list) {
    const fs::path out = fig / ("fig13_ellipse" + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out)
      << "\nset multiplot layout 1,2 title 'Figure 13: ellipse tracking in the task plane' noenhanced\nset grid\n"
      << "set size ratio -1\nset key below\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n"
      << "set title '(a) the whole path; the box is the zoom (b)'\nset object 1 rect from " << zx - w << "," << zy - w
      << " to " << zx + w << "," << zy + w << " fs empty border lc rgb 'black' lw 1.5 front\nplot " << curves(10)
      << "\nunset object 1\nunset key\nset title '(b) zoom where the paths differ most (" << fmt(2 * w * 1e3)
      << " mm square, every sample)'\nset xrange [" << zx - w << ":" << zx + w << "]\nset yrange [" << zy - w << ":"
      << zy + w << "]\nplot " << curves(1)
      << "\nunset multiplot\nunset output\nset autoscale xy\nset size noratio\nset key default\n";
  }
  for (const auto& [term, ext] : terms("900,420").list) {
    const fs::path out = fig / ("fig13b_ellipse_error" + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out)
      << "\nset title 'Figure 13 (b): end-effector position error' noenhanced\nset grid\nset key top right\n"
      << "set logscale y\nset format y '10^{%T}'\nset xlabel 'time t [s]'\nset ylabel '|p - p_d| [m]'\nplot ";
    for (std::size_t i = 0; i < who.size(); ++i)
      g << (i ? ", " : "") << gnuplot_quote(runs / who[i].first / "log.csv") << " every 5 using 't':(sqrt((" << x << "-"
        << xd << ")**2+(" << y << "-" << yd << ")**2)+1e-12) with lines " << overlay_style(i) << " title '"
        << who[i].second << "'";
    g << "\nunset output\nunset logscale y\nset format y '% h'\n";
  }
}

void overlay_errors(std::ostringstream& g, const fs::path& fig, const fs::path& runs, const std::string& ref,
                    const std::vector<StudyController>& scs, const std::vector<Table2Row>& rows,
                    std::vector<fs::path>& files) {
  std::vector<OverlaySeries> series;
  for (std::size_t i = 0; i < scs.size(); ++i)
    if (rows[i].status == "ok") series.push_back({runs / scs[i].label / "log.csv", scs[i].label, std::nullopt});
  for (int j = 1; j <= 2; ++j) {
    const std::string J = std::to_string(j);
    // paper-steps: ±0.06 rad (its 0.5 rad start would flatten the rest); the ellipse starts on the
    // path: its largest error of every completed run, so the curves do not sit on one line at 0.
    double range = 0.06;
    if (ref != "paper-steps") {
      range = 0;
      for (const auto& r : rows)
        if (r.status == "ok") range = std::max(range, 1.1 * r.max_e[static_cast<std::size_t>(j - 1)]);
      range = std::max(range, 1e-4);
    }
    for (const auto& [term, ext] : terms("1000,440").list) {
      const fs::path out = fig / ("compare_" + ref + "_error_" + J + ext);
      files.push_back(out);
      g << "set terminal " << term << "\nset output " << gnuplot_quote(out) << "\nset title "
        << gnuplot_quote(ref + ": tracking error, joint " + J + ", every controller")
        << " noenhanced\nset grid\nset key outside right noenhanced samplen 6 spacing 1.25\nset xlabel 'time t "
           "[s]'\nset ylabel 'e_"
        << J << " [rad]'\nset yrange [" << -range << ":" << range << "]\n"
        << overlay_plot(series, "e" + J, "", 5) << "unset output\nset autoscale y\n";
    }
  }
}

}  // namespace

std::vector<fs::path> draw_figures(const FigureRuns& runs, Progress* progress) {
  const fs::path& root = runs.root;
  const auto& scs = *runs.controllers;
  const auto& res = *runs.result;
  const auto& steps_out = *runs.steps;
  const auto& ellipse_out = *runs.ellipse;
  std::vector<fs::path> figs;
  const fs::path F = root / "figures";
  // Independent gnuplot scripts, rendered concurrently; log columns by number (faster).
  std::vector<std::string> scripts;
  std::ostringstream g;
  auto flush = [&] {
    scripts.push_back(numeric_log_columns("set datafile separator ','\n" + g.str(), 2));
    g.str("");
  };
  const fs::path smc_csv = root / "runs/paper-steps/smc/log.csv", ea_csv = root / "runs/paper-steps/eafsmc/log.csv";
  const std::tuple<const char*, const char*, const fs::path*, const char*, bool> paper_figs[] = {
      {"fig04_smc_tracking_joint1", "Figure 4: SMC, joint 1", &smc_csv, "1", true},
      {"fig05_smc_control_joint1", "Figure 5: SMC, joint 1", &smc_csv, "1", false},
      {"fig06_smc_tracking_joint2", "Figure 6: SMC, joint 2", &smc_csv, "2", true},
      {"fig07_smc_control_joint2", "Figure 7: SMC, joint 2", &smc_csv, "2", false},
      {"fig09_eafsmc_tracking_joint1", "Figure 9: EAFSMC, joint 1", &ea_csv, "1", true},
      {"fig10_eafsmc_control_joint1", "Figure 10: EAFSMC, joint 1", &ea_csv, "1", false},
      {"fig11_eafsmc_tracking_joint2", "Figure 11: EAFSMC, joint 2", &ea_csv, "2", true},
      {"fig12_eafsmc_control_joint2", "Figure 12: EAFSMC, joint 2", &ea_csv, "2", false}};
  const std::string input = log_input_name(steps_out.at("smc").sim.log.names());  // "tau": torque plants
  const double kErrorZoomFrom = 5.0;  // the ±0.005 rad claim's window (Table2Row::late_from of paper-steps)
  for (const auto& [stem, title, csv, J, tracking] : paper_figs) {
    // Figures 10 and 12: the EAFSMC's initial transient (~480 N m) gets a zoomed panel.
    std::optional<Zoom> zoom;
    if (!tracking && csv == &ea_csv) zoom = zoom_after(steps_out.at("eafsmc").sim.log, input + J, 0.5);
    // Figures 4, 6, 9 and 11: the error after the transient (the claim's window), with its band.
    if (tracking)
      zoom = error_zoom(steps_out.at(csv == &ea_csv ? "eafsmc" : "smc").sim.log, std::string("e") + J, kErrorZoomFrom);
    paper_figure(g, F / stem, title, *csv, input, J, tracking, zoom, figs);
    flush();
  }
  ellipse_figures(g, F, root / "runs/paper-ellipse",
                  {{"eafsmc", "EAFSMC"}, {"asofsmc", "ASOFSMC (Chang, reconstruction)"}, {"smc", "SMC"}}, ellipse_out,
                  runs.ellipse_scenario->reference.ellipse.link_length, figs);
  flush();
  overlay_errors(g, F, root / "runs/paper-steps", "paper-steps", scs, res.steps, figs);
  flush();
  overlay_errors(g, F, root / "runs/paper-ellipse", "paper-ellipse", scs, res.ellipse, figs);
  flush();
  for (const PlotScript& ps : runs.extra) {  // self-contained scripts (their data inline)
    scripts.push_back(ps.text);
    figs.insert(figs.end(), ps.outputs.begin(), ps.outputs.end());
  }
  // One unit per script, and one for Figure 8 with the adapted surfaces (drawn after them).
  if (progress) progress->begin("reproduce: figures", static_cast<double>(scripts.size() + 1), "figure scripts");
  run_gnuplot_parallel(scripts, F, std::max(2u, std::thread::hardware_concurrency()), [&] {
    if (progress) progress->advance();
  });
  // Figure 8 and the adapted surfaces, from the adapted EAFSMC object (its study hooks).
  const Controller* ea = steps_out.at("eafsmc").final_controller.get();
  if (!ea) throw std::runtime_error("reproduce: EAFSMC run did not produce a controller");
  const auto memberships = introspect(*ea).membership_figures();
  for (const auto& f : write_controller_figures(*ea, root / "runs/paper-steps/eafsmc", "EAFSMC, paper-steps", true)) {
    const std::string stem = f.stem().string();
    const bool fig8 = !memberships.empty() && stem == memberships.front().stem;  // the grid systems' MFs
    if (!fig8 && stem.rfind("adapted_", 0) != 0) continue;
    const fs::path dst = F / ((fig8 ? std::string("fig08_membership") : stem) + f.extension().string());
    fs::copy_file(f, dst, fs::copy_options::overwrite_existing);
    figs.push_back(dst);
  }
  if (progress) {
    progress->advance("Figure 8 and the adapted surfaces");
    progress->end();
  }
  return figs;
}

std::vector<FigureCaption> report_figures(const Controller& eafsmc) {
  std::vector<FigureCaption> out;
  const std::string steps = " on paper-steps. ";
  // Figures n..n+3: tracking and control input of joint 1, then of joint 2.
  auto four = [&](int n, const std::string& key, const std::string& who, bool zoom) {
    for (int j = 1; j <= 2; ++j, n += 2) {
      const std::string J = std::to_string(j), tail = "_joint" + J;
      // Sub- and superscripts as the axes draw them: q₁, the desired angle qᵈ₁ (axes: q^d_1).
      const std::string sub = j == 1 ? "₁" : "₂", dsub = j == 1 ? "ᵈ₁" : "ᵈ₂";
      char num[8];
      std::snprintf(num, sizeof num, "%02d", n);
      out.push_back({"fig" + std::string(num) + "_" + key + "_tracking" + tail, "Figure " + std::to_string(n),
                     who + ", joint " + J + steps + "(a) desired angle q" + dsub + " (red, dashed) and actual angle q" +
                         sub + " (blue, solid) [rad]; (b) tracking error e" + sub + " = q" + sub + " − q" + dsub +
                         " [rad]; (c) the same error from t = 5 s on (the claim's window), scaled to its range there, "
                         "with the claim's ±0.005 rad band (green)."});
      std::snprintf(num, sizeof num, "%02d", n + 1);
      out.push_back({"fig" + std::string(num) + "_" + key + "_control" + tail, "Figure " + std::to_string(n + 1),
                     who + ", joint " + J + steps + "(a) control torque τ" + sub + " [N m] over the whole run" +
                         (zoom ? "; (a, zoom) the same torque from t = 0.5 s on, scaled to its range there, so the "
                                 "initial transient does not flatten the rest"
                               : "") +
                         "; (b) sliding surface s" + sub + " [rad/s]."});
    }
  };
  four(4, "smc", "SMC (eq 19, Φ = 0.05)", false);
  out.push_back({"fig08_membership", "Figure 8",
                 "membership functions of the sliding surface s_j of the EAFSMC's grid systems F̂ and B̂ (eq 46), one "
                 "curve per fuzzy set."});
  four(9, "eafsmc", "EAFSMC (tuned gains, errata E3/E4, G1)", true);
  out.push_back({"fig13_ellipse", "Figure 13",
                 "paper-ellipse, end-effector path in the task plane: desired path (black, dashed) and the paths under "
                 "EAFSMC, ASOFSMC (Chang, reconstruction) and SMC (colours and dash patterns in the key); (a) the "
                 "whole path, (b) a zoom on the box drawn in (a), around the point where a path is farthest from the "
                 "desired one."});
  out.push_back({"fig13b_ellipse_error", "Figure 13 (b)",
                 "not in the paper: end-effector position error |p − p_d| [m] over time on paper-ellipse, log scale, "
                 "same controllers and line styles as Figure 13."});
  for (const std::string& e : introspect(eafsmc).adapted_surface_names()) {  // F1, F2, B11, B12, B21, B22
    const std::string hat = e.substr(0, 1) + "̂" + e.substr(1);
    out.push_back({"adapted_" + e, "Adapted " + hat,
                   "not in the paper: the tuned EAFSMC's estimate " + hat +
                       "(s1, s2) at the end of the paper-steps run, over the plane of the sliding surfaces [rad/s]."});
  }
  for (const char* ref : {"paper-steps", "paper-ellipse"})
    for (const char* J : {"1", "2"})
      out.push_back({std::string("compare_") + ref + "_error_" + J,
                     std::string("Every controller, ") + ref + ", joint " + J,
                     std::string("not in the paper: tracking error e") + J +
                         " [rad] of every controller that completed "
                         "the " +
                         ref +
                         (std::string(ref) == "paper-steps"
                              ? " run (y-range ±0.06 rad: the 0.5 rad start is cut; colours and dash patterns in the "
                                "key)."
                              : " run (y-range ±1.1 × the largest |e| of these runs; colours and dash patterns in the "
                                "key).")});
  return out;
}

}  // namespace pamctl::reproduce_detail
