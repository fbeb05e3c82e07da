/// @file figures.cpp
/// The figures of `pamctl reproduce`: the paper's Figures 4–13 from the study's logs, Figure 8
/// and the adapted surfaces from the adapted EAFSMC (its study hooks), and the overlays the
/// paper does not have; with the caption of each (report_figures). The logs' curves go into the
/// scripts as data blocks, thinned to the figure's pixel columns (report/plot_data.hpp): the
/// points of every_nth_row(..., N) that a script read from log.csv with `every N` before, of
/// which each column of 1/(2 × width) of the x range keeps its first, last, lowest and highest.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <thread>
#include <tuple>

#include "controller_figures.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/report/plot_data.hpp"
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

/// A curve of a log for a data block: time and one signal, the rows gnuplot's `every N` took.
struct Curve {
  std::vector<double> t, y;
  std::vector<std::size_t> rows;
};

Curve curve(const SignalLog& log, const std::string& sig, unsigned every) {
  Curve c{log.column("t"), log.column(sig), {}};
  c.rows = every_nth_row(c.t.size(), every);
  return c;
}

/// Data block `name`: the curve's points that a `width`-pixel figure can show (two columns of
/// thinning per pixel, over the whole run: a zoom on its last three quarters stays under one pixel).
std::string block(const std::string& name, const Curve& c, unsigned width) {
  return gnuplot_datablock(name, {&c.t, &c.y}, decimate_line(c.t, c.y, c.rows, 2 * std::size_t{width}));
}

/// Paper-style figure from one log: (a) above (b), and with a zoom, for a control input the
/// zoomed (a) between them, for a tracking figure the error after the transient with the claim's
/// band below (b).
void paper_figure(std::ostringstream& g, const fs::path& out_stem, const std::string& title, const SignalLog& log,
                  const std::string& input, const std::string& J, bool tracking, const std::optional<Zoom>& zoom,
                  std::vector<fs::path>& files) {
  const std::string in = (input == "tau" ? "{/Symbol t}" : input) + "_" + J;
  if (tracking)
    g << block("qd", curve(log, "qd" + J, 1), 900) << block("q", curve(log, "q" + J, 1), 900)
      << block("e", curve(log, "e" + J, 1), 900);
  else
    g << block("u", curve(log, input + J, 1), 900) << block("s", curve(log, "s" + J, 1), 900);
  for (const auto& [term, ext] : terms(zoom ? "900,980" : "900,700").list) {
    const fs::path out = fs::path(out_stem.string() + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out) << "\nset multiplot layout " << (zoom ? 3 : 2)
      << ",1 title " << gnuplot_quote(title)
      << " noenhanced\nset grid\nset key top right box opaque\nset xlabel 'time t [s]'\n";
    if (tracking) {
      g << "set title '(a) tracking, joint " << J << "'\nset ylabel 'q_" << J
        << " [rad]'\nplot $qd using 1:2 with lines dt 2 lw 2 lc rgb '#d62728' title 'desired (dash)', $q using 1:2 "
           "with lines lw 1.5 lc rgb '#1f77b4' title 'actual (solid)'\n"
        << "set title '(b) tracking error, joint " << J << "'\nset ylabel 'e_" << J << " = q_" << J << " - q^d_" << J
        << " [rad]'\nplot $e using 1:2 with lines lw 1.5 lc rgb '#1f77b4' title 'e_" << J << "'\n";
      if (zoom)  // after the transient, with the claim's band: the 0.5 rad start no longer sets the scale
        g << "set title '(c) tracking error after the transient, joint " << J << ", t ≥ " << fmt(zoom->t_from)
          << " s, with the claim''s ±" << fmt(kClaimBand) << " rad band'\nset xrange [" << zoom->t_from
          << ":*]\nset yrange [" << zoom->lo << ":" << zoom->hi << "]\nset object 2 rect from graph 0, first "
          << -kClaimBand << " to graph 1, first " << kClaimBand
          << " fc rgb '#2ca02c' fs transparent solid 0.12 noborder behind\nplot $e using 1:2 with lines lw 1.5 lc "
             "rgb '#1f77b4' title 'e_"
          << J << "', " << kClaimBand << " with lines dt 2 lw 1.5 lc rgb '#2ca02c' title '±" << fmt(kClaimBand)
          << " rad (claim)', " << -kClaimBand
          << " with lines dt 2 lw 1.5 lc rgb '#2ca02c' notitle\nunset object 2\nset autoscale xy\n";
    } else {
      const std::string plot_in = "$u using 1:2 with lines lw 1 lc rgb '#2ca02c' title '" + in + "'\n";
      g << "set title '(a) control input, joint " << J << "'\nset ylabel " << gnuplot_quote(input_axis_label(input, J))
        << "\nplot " << plot_in;
      if (zoom)
        g << "set title '(a, zoom) control input, joint " << J << ", t ≥ " << fmt(zoom->t_from)
          << " s (after the initial transient)'\nset xrange [" << zoom->t_from << ":*]\nset yrange [" << zoom->lo << ":"
          << zoom->hi << "]\nplot " << plot_in << "set autoscale xy\n";
      g << "set title '(b) sliding surface, joint " << J << "'\nset ylabel 's_" << J
        << " [rad/s]'\nplot $s using 1:2 with lines lw 1 lc rgb '#9467bd' title 's_" << J << "'\n";
    }
    g << "unset multiplot\nunset output\n";
  }
}

/// End-effector position of a two-link arm with equal links, from the log's angle columns.
std::pair<double, double> tip(const SignalLog& log, std::size_t r, const char* q, double l) {
  const double a = log.at(r, log.index(std::string(q) + "1")), b = log.at(r, log.index(std::string(q) + "2"));
  return {l * std::cos(a) + l * std::cos(a + b), l * std::sin(a) + l * std::sin(a + b)};
}

/// The end-effector path of a log (angles `q`: "q" or "qd") at every sample.
struct Path {
  std::vector<double> x, y;
};
Path tip_path(const SignalLog& log, const char* q, double l) {
  Path p;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    const auto [x, y] = tip(log, r, q, l);
    p.x.push_back(x);
    p.y.push_back(y);
  }
  return p;
}

/// Figure 13 (b) and its error figure: the paths' data blocks ($p<i>, $pd: every 10th sample;
/// $z<i>, $zd: every sample near the zoom's box; $err<i>: |p - p_d| every 5th sample).
void ellipse_blocks(std::ostringstream& g, const std::vector<Path>& paths, const Path& desired,
                    const std::vector<double>& t, double zx, double zy, double w) {
  const std::size_t n = t.size();
  const std::vector<std::size_t> every10 = every_nth_row(n, 10), all = every_nth_row(n, 1);
  const double m = 1.05 * w;  // the box with a margin: a wide line just outside still shows
  auto path_blocks = [&](const std::string& name, const Path& p) {
    g << gnuplot_datablock("p" + name, {&p.x, &p.y}, every10)
      << gnuplot_datablock("z" + name, {&p.x, &p.y}, clip_path(p.x, p.y, all, zx - m, zx + m, zy - m, zy + m));
  };
  path_blocks("d", desired);
  for (std::size_t i = 0; i < paths.size(); ++i) {
    path_blocks(std::to_string(i), paths[i]);
    Curve c{t, std::vector<double>(n), every_nth_row(n, 5)};
    for (std::size_t r = 0; r < n; ++r)
      c.y[r] = std::sqrt(std::pow(paths[i].x[r] - desired.x[r], 2) + std::pow(paths[i].y[r] - desired.y[r], 2)) + 1e-12;
    g << block("err" + std::to_string(i), c, 900);
  }
}

void ellipse_figures(std::ostringstream& g, const fs::path& fig,
                     const std::vector<std::pair<std::string, std::string>>& who,
                     const std::map<std::string, RunOutcome>& outs, double l, std::vector<fs::path>& files) {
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
  const double L = std::strtod(fmt(l).c_str(), nullptr);  // the link length as the figure's text gives it
  std::vector<Path> paths;
  for (const auto& [label, title] : who) paths.push_back(tip_path(outs.at(label).sim.log, "q", L));
  const SignalLog& first = outs.at(who[0].first).sim.log;
  ellipse_blocks(g, paths, tip_path(first, "qd", L), first.column("t"), zx, zy, w);
  auto curves = [&](const char* set) {  // the desired path first, below the others
    std::ostringstream c;
    c << "$" << set << "d using 1:2 with lines dt 2 lw 2 lc rgb 'black' title 'desired (black, dashed)'";
    for (std::size_t i = 0; i < who.size(); ++i)
      c << ", $" << set << i << " using 1:2 with lines " << overlay_style(i) << " title '" << who[i].second << "'";
    return c.str();
  };
  for (const auto& [term, ext] : terms("1300,620").list) {
    const fs::path out = fig / ("fig13_ellipse" + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out)
      << "\nset multiplot layout 1,2 title 'Figure 13: ellipse tracking in the task plane' noenhanced\nset grid\n"
      << "set size ratio -1\nset key below\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n"
      << "set title '(a) the whole path; the box is the zoom (b)'\nset object 1 rect from " << zx - w << "," << zy - w
      << " to " << zx + w << "," << zy + w << " fs empty border lc rgb 'black' lw 1.5 front\nplot " << curves("p")
      << "\nunset object 1\nunset key\nset title '(b) zoom where the paths differ most (" << fmt(2 * w * 1e3)
      << " mm square, every sample)'\nset xrange [" << zx - w << ":" << zx + w << "]\nset yrange [" << zy - w << ":"
      << zy + w << "]\nplot " << curves("z")
      << "\nunset multiplot\nunset output\nset autoscale xy\nset size noratio\nset key default\n";
  }
  for (const auto& [term, ext] : terms("900,420").list) {
    const fs::path out = fig / ("fig13b_ellipse_error" + ext);
    files.push_back(out);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(out)
      << "\nset title 'Figure 13 (b): end-effector position error' noenhanced\nset grid\nset key top right\n"
      << "set logscale y\nset format y '10^{%T}'\nset xlabel 'time t [s]'\nset ylabel '|p - p_d| [m]'\nplot ";
    for (std::size_t i = 0; i < who.size(); ++i)
      g << (i ? ", " : "") << "$err" << i << " using 1:2 with lines " << overlay_style(i) << " title '" << who[i].second
        << "'";
    g << "\nunset output\nunset logscale y\nset format y '% h'\n";
  }
}

void overlay_errors(std::ostringstream& g, const fs::path& fig, const std::string& ref,
                    const std::vector<StudyController>& scs, const std::vector<Table2Row>& rows,
                    const std::map<std::string, RunOutcome>& outs, std::vector<fs::path>& files) {
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < scs.size(); ++i)
    if (rows[i].status == "ok") labels.push_back(scs[i].label);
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
    std::string plot = "plot ";
    for (std::size_t i = 0; i < labels.size(); ++i) {  // every 5th sample, as the overlays of `pamctl compare`
      g << block("o" + std::to_string(i), curve(outs.at(labels[i]).sim.log, "e" + J, 5), 1000);
      plot += (i ? ", $o" : "$o") + std::to_string(i) + " using 1:2 with lines " + overlay_style(i) + " title " +
              gnuplot_quote(labels[i]);
    }
    for (const auto& [term, ext] : terms("1000,440").list) {
      const fs::path out = fig / ("compare_" + ref + "_error_" + J + ext);
      files.push_back(out);
      g << "set terminal " << term << "\nset output " << gnuplot_quote(out) << "\nset title "
        << gnuplot_quote(ref + ": tracking error, joint " + J + ", every controller")
        << " noenhanced\nset grid\nset key outside right noenhanced samplen 6 spacing 1.25\nset xlabel 'time t "
           "[s]'\nset ylabel 'e_"
        << J << " [rad]'\nset yrange [" << -range << ":" << range << "]\n"
        << plot << "\nunset output\nset autoscale y\n";
    }
  }
}

}  // namespace

std::vector<PlotScript> paper_figure_scripts(const FigureRuns& runs) {
  const fs::path& root = runs.root;
  const auto& scs = *runs.controllers;
  const auto& res = *runs.result;
  const auto& steps_out = *runs.steps;
  const auto& ellipse_out = *runs.ellipse;
  const fs::path F = root / "figures";
  // Independent gnuplot scripts, their data in them.
  std::vector<PlotScript> scripts;
  std::ostringstream g;
  std::vector<fs::path> files;
  auto flush = [&] {
    scripts.push_back({g.str(), files});
    g.str("");
    files.clear();
  };
  const SignalLog &smc = steps_out.at("smc").sim.log, &ea = steps_out.at("eafsmc").sim.log;
  const std::tuple<const char*, const char*, const SignalLog*, const char*, bool> paper_figs[] = {
      {"fig04_smc_tracking_joint1", "Figure 4: SMC, joint 1", &smc, "1", true},
      {"fig05_smc_control_joint1", "Figure 5: SMC, joint 1", &smc, "1", false},
      {"fig06_smc_tracking_joint2", "Figure 6: SMC, joint 2", &smc, "2", true},
      {"fig07_smc_control_joint2", "Figure 7: SMC, joint 2", &smc, "2", false},
      {"fig09_eafsmc_tracking_joint1", "Figure 9: EAFSMC, joint 1", &ea, "1", true},
      {"fig10_eafsmc_control_joint1", "Figure 10: EAFSMC, joint 1", &ea, "1", false},
      {"fig11_eafsmc_tracking_joint2", "Figure 11: EAFSMC, joint 2", &ea, "2", true},
      {"fig12_eafsmc_control_joint2", "Figure 12: EAFSMC, joint 2", &ea, "2", false}};
  const std::string input = log_input_name(smc.names());  // "tau": torque plants
  const double kErrorZoomFrom = 5.0;  // the ±0.005 rad claim's window (Table2Row::late_from of paper-steps)
  for (const auto& [stem, title, log, J, tracking] : paper_figs) {
    // Figures 10 and 12: the EAFSMC's initial transient (~480 N m) gets a zoomed panel.
    std::optional<Zoom> zoom;
    if (!tracking && log == &ea) zoom = zoom_after(ea, input + J, 0.5);
    // Figures 4, 6, 9 and 11: the error after the transient (the claim's window), with its band.
    if (tracking) zoom = error_zoom(*log, std::string("e") + J, kErrorZoomFrom);
    paper_figure(g, F / stem, title, *log, input, J, tracking, zoom, files);
    flush();
  }
  ellipse_figures(g, F, {{"eafsmc", "EAFSMC"}, {"asofsmc", "ASOFSMC (Chang, reconstruction)"}, {"smc", "SMC"}},
                  ellipse_out, runs.ellipse_scenario->reference.ellipse.link_length, files);
  flush();
  overlay_errors(g, F, "paper-steps", scs, res.steps, steps_out, files);
  flush();
  overlay_errors(g, F, "paper-ellipse", scs, res.ellipse, ellipse_out, files);
  flush();
  return scripts;
}

std::vector<fs::path> draw_figures(const FigureRuns& runs, unsigned workers, Progress* progress) {
  const fs::path& root = runs.root;
  const fs::path F = root / "figures";
  std::vector<PlotScript> scripts = paper_figure_scripts(runs);
  // Figure 8 and the adapted surfaces, from the adapted EAFSMC object (its study hooks): drawn
  // into its run's plots/ with the others, then copied.
  const Controller* ea = runs.steps->at("eafsmc").final_controller.get();
  if (!ea) throw std::runtime_error("reproduce: EAFSMC run did not produce a controller");
  const fs::path ea_dir = root / "runs/paper-steps/eafsmc";
  const std::size_t controller_first = scripts.size();
  for (PlotScript& ps : controller_figure_scripts(*ea, ea_dir, "EAFSMC, paper-steps", true))
    scripts.push_back(std::move(ps));
  const std::size_t controller_end = scripts.size();
  for (const PlotScript& ps : runs.extra) scripts.push_back(ps);  // self-contained scripts (their data inline)
  std::vector<std::string> texts;
  for (const auto& ps : scripts) texts.push_back(ps.text);
  if (progress) progress->begin("reproduce: figures", static_cast<double>(texts.size()), "figure scripts");
  run_gnuplot_parallel(texts, F, workers, [&] {
    if (progress) progress->advance();
  });
  if (progress) progress->end();
  std::vector<fs::path> figs;
  const auto memberships = introspect(*ea).membership_figures();
  for (std::size_t i = 0; i < scripts.size(); ++i) {
    if (i < controller_first || i >= controller_end) {
      figs.insert(figs.end(), scripts[i].outputs.begin(), scripts[i].outputs.end());
      continue;
    }
    for (const fs::path& f : scripts[i].outputs) {
      const std::string stem = f.stem().string();
      const bool fig8 = !memberships.empty() && stem == memberships.front().stem;  // the grid systems' MFs
      if (!fig8 && stem.rfind("adapted_", 0) != 0) continue;
      const fs::path dst = F / ((fig8 ? std::string("fig08_membership") : stem) + f.extension().string());
      fs::copy_file(f, dst, fs::copy_options::overwrite_existing);
      figs.push_back(dst);
    }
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
