#include "pamctl/study/reproduce.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <tuple>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"
#include "pamctl/report/html.hpp"
#include "pamctl/report/markdown.hpp"
#include "pamctl/report/plot.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/progress.hpp"

namespace pamctl {

namespace fs = std::filesystem;

std::vector<StudyController> study_controllers() {
  return {
      {"smc", "{type: smc}", "paper eq 19 (Φ = 0.05)"},
      {"eafsmc", "{type: eafsmc}", "paper eq 26-31, errata E3/E4, G1, tuned"},
      {"eafsmc-printed-gains", "{type: eafsmc, parameter_set: paper-corrected}",
       "paper eq 26-31 with printed gains, errata E3/E4, G1"},
      {"fsmc", "{type: fsmc}", "reconstruction (static FSMC, s-ṡ inputs)"},
      {"sofsmc", "{type: sofsmc}", "reconstruction (self-organising FSMC)"},
      {"asofsmc", "{type: asofsmc}", "reconstruction of Chang [27] (s-ṡ inputs)"},
      {"asofsmc-all", "{type: asofsmc, input_set: e-de-all}",
       "reconstruction of Chang [27] (e, ė of all joints: Table 2's m k^(2m))"},
      {"fcmac-smc", "{type: fcmac-smc}", "reconstruction of Shi & Shen [28] (fuzzy CMAC + SMC)"},
      {"pid", "{type: pid}", "baseline"},
      {"ctc", "{type: ctc}", "baseline (computed torque, p̂1 = 1.5, p̂2 = 3)"},
  };
}

Scenario study_scenario(const std::string& reference, const StudyController& sc) {
  return with_controller_section(builtin_scenario(reference), sc.controller);
}

namespace {

std::string fmt(double v) { return format_number(v); }
std::string pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f %%", 100.0 * v);
  return b;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

double max_after(const SignalLog& log, const std::string& sig, double t0) {
  double m = 0;
  const std::size_t c = log.index(sig);
  for (std::size_t r = 0; r < log.rows(); ++r)
    if (log.at(r, 0) >= t0) m = std::max(m, std::abs(log.at(r, c)));
  return m;
}

Table2Row make_row(const StudyController& sc, const std::string& reference, const RunOutcome& o) {
  Table2Row row;
  row.label = sc.label;
  row.source = sc.source;
  row.reference = reference;
  row.adapts = o.final_controller ? std::string(o.final_controller->adapts()) : "";
  row.rules_per_joint = o.rule_count;
  row.rules_total = o.final_controller ? o.final_controller->rules_total() : 0;
  row.step_ns = o.sim.controller_median_ns;
  if (o.sim.aborted) {
    row.status = "aborted";
    row.abort_reason = o.sim.abort_reason;
    return row;
  }
  row.status = "ok";
  for (std::size_t j = 0; j < o.metrics.joints.size(); ++j) {
    const auto& m = o.metrics.joints[j];
    row.rmse.push_back(m.rmse);
    row.max_e.push_back(m.max_abs_e);
    row.tv.push_back(m.total_variation);
    row.hfr.push_back(m.hf_ratio);
    row.max_e_after5.push_back(max_after(o.sim.log, "e" + std::to_string(j + 1), 5.0));
  }
  return row;
}

const Table2Row* find(const std::vector<Table2Row>& rows, const std::string& label) {
  for (const auto& r : rows)
    if (r.label == label && r.status == "ok") return &r;
  return nullptr;
}

double worst(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}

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

/// Paper-style figure from one log: (a) above (b), and for a control input with a zoom, the
/// zoomed (a) between them.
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
        << "set title '(b) tracking error, joint " << J << "'\nset ylabel 'e_" << J << " = q_" << J << " - q_{d" << J
        << "} [rad]'\nplot " << gnuplot_quote(csv) << " using 't':'e" << J
        << "' with lines lw 1.5 lc rgb '#1f77b4' title 'e_" << J << "'\n";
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
      << "set logscale y\nset xlabel 'time t [s]'\nset ylabel '|p - p_d| [m]'\nplot ";
    for (std::size_t i = 0; i < who.size(); ++i)
      g << (i ? ", " : "") << gnuplot_quote(runs / who[i].first / "log.csv") << " every 5 using 't':(sqrt((" << x << "-"
        << xd << ")**2+(" << y << "-" << yd << ")**2)+1e-12) with lines " << overlay_style(i) << " title '"
        << who[i].second << "'";
    g << "\nunset output\nunset logscale y\n";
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
    for (const auto& [term, ext] : terms("1000,440").list) {
      const fs::path out = fig / ("compare_" + ref + "_error_" + J + ext);
      files.push_back(out);
      g << "set terminal " << term << "\nset output " << gnuplot_quote(out) << "\nset title "
        << gnuplot_quote(ref + ": tracking error, joint " + J + ", every controller")
        << " noenhanced\nset grid\nset key outside right noenhanced\nset xlabel 'time t [s]'\nset ylabel 'e_" << J
        << " [rad]'\nset yrange [-0.06:0.06]\n"
        << overlay_plot(series, "e" + J, "", 5) << "unset output\nset autoscale y\n";
    }
  }
}

/// The report's figures in the paper's order (Figure 8 after 7), then the ones the paper does
/// not have: file stem, name, and what the figure shows.
struct ReportFigure {
  std::string stem, name, text;
};

std::vector<ReportFigure> report_figures() {
  std::vector<ReportFigure> out;
  const std::string steps = " on paper-steps. ";
  // Figures n..n+3: tracking and control input of joint 1, then of joint 2.
  auto four = [&](int n, const std::string& key, const std::string& who, bool zoom) {
    for (int j = 1; j <= 2; ++j, n += 2) {
      const std::string J = std::to_string(j), tail = "_joint" + J;
      char num[8];
      std::snprintf(num, sizeof num, "%02d", n);
      out.push_back({"fig" + std::string(num) + "_" + key + "_tracking" + tail, "Figure " + std::to_string(n),
                     who + ", joint " + J + steps + "(a) desired angle q_d" + J + " (red, dashed) and actual angle q" +
                         J + " (blue, solid) [rad]; (b) tracking error e" + J + " = q" + J + " − q_d" + J + " [rad]."});
      std::snprintf(num, sizeof num, "%02d", n + 1);
      out.push_back({"fig" + std::string(num) + "_" + key + "_control" + tail, "Figure " + std::to_string(n + 1),
                     who + ", joint " + J + steps + "(a) control torque τ" + J + " [N m] over the whole run" +
                         (zoom ? "; (a, zoom) the same torque from t = 0.5 s on, scaled to its range there, so the "
                                 "initial transient does not flatten the rest"
                               : "") +
                         "; (b) sliding surface s" + J + " [rad/s]."});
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
  for (const char* est : {"F1", "F2", "B11", "B12", "B21", "B22"}) {
    const std::string e = est, hat = e.substr(0, 1) + "̂" + e.substr(1);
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
                         ref + " run (y-range ±0.06 rad; colours and dash patterns in the key)."});
  return out;
}

}  // namespace

std::string table2_markdown(const std::vector<Table2Row>& rows) {
  const std::vector<std::string> header{"controller",
                                        "source",
                                        "tuning (what adapts)",
                                        "rules per joint",
                                        "rules total",
                                        "TV(τ) j1 / j2 [N m]",
                                        "HFR(τ) j1 / j2",
                                        "step [ns]",
                                        "RMSE j1 / j2 [rad]",
                                        "max |e| j1 / j2 [rad]",
                                        "max |e|, t ≥ 5 s [rad]"};
  std::string md = markdown_header(header);
  for (const auto& r : rows) {
    std::vector<std::string> cells{r.label, r.source, r.adapts, std::to_string(r.rules_per_joint),
                                   std::to_string(r.rules_total)};
    if (r.status != "ok") {
      cells.push_back("aborted: " + r.abort_reason);
      cells.resize(header.size(), "–");
    } else {
      auto pair = [](const std::vector<double>& v, std::string (*f)(double)) { return f(v[0]) + " / " + f(v[1]); };
      const auto share = [](double v) { return format_share(v); };
      for (std::string c : {pair(r.tv, fmt), pair(r.hfr, share), fmt(r.step_ns), pair(r.rmse, fmt), pair(r.max_e, fmt),
                            pair(r.max_e_after5, fmt)})
        cells.push_back(std::move(c));
    }
    md += markdown_row(cells);
  }
  return md;
}

std::string table2_csv(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse) {
  std::ostringstream c;
  c.precision(17);
  c << "reference,controller,status,rules_per_joint,rules_total,step_median_ns,joint,rmse_rad,max_abs_e_rad,"
       "max_abs_e_after5_rad,total_variation,hf_ratio\n";
  for (const auto* rows : {&steps, &ellipse}) {
    for (const auto& r : *rows) {
      if (r.status != "ok") {
        c << r.reference << "," << r.label << ",aborted," << r.rules_per_joint << "," << r.rules_total << ",,,,,,,\n";
        continue;
      }
      for (std::size_t j = 0; j < r.rmse.size(); ++j)
        c << r.reference << "," << r.label << ",ok," << r.rules_per_joint << "," << r.rules_total << "," << r.step_ns
          << "," << j + 1 << "," << r.rmse[j] << "," << r.max_e[j] << "," << r.max_e_after5[j] << "," << r.tv[j] << ","
          << r.hfr[j] << "\n";
    }
  }
  return c.str();
}

std::vector<Claim> evaluate_claims(const std::vector<Table2Row>& steps, const std::vector<Table2Row>& ellipse,
                                   const RunOutcome& literal, const RunOutcome& eafsmc_steps) {
  std::vector<Claim> out;
  const Table2Row* ea = find(steps, "eafsmc");
  const Table2Row* eap = find(steps, "eafsmc-printed-gains");
  const Table2Row* smc = find(steps, "smc");
  const Table2Row* aso = find(steps, "asofsmc");
  const Table2Row* aso_all = find(steps, "asofsmc-all");
  const Table2Row* fsmc = find(steps, "fsmc");
  const Table2Row* fcmac = find(steps, "fcmac-smc");
  {
    Claim c{"EAFSMC tracking errors stay within ±0.005 rad (Figures 9, 11)", "", ""};
    if (ea) {
      const double w = worst(ea->max_e_after5);
      c.evidence = "tuned EAFSMC, paper-steps: max |e| for t ≥ 5 s = " + fmt(ea->max_e_after5[0]) + " / " +
                   fmt(ea->max_e_after5[1]) + " rad";
      if (eap) c.evidence += "; with the printed gains (corrected laws): " + fmt(worst(eap->max_e_after5)) + " rad";
      c.verdict = w <= 0.005 ? (eap && worst(eap->max_e_after5) > 0.005 ? "partly (tuned gains only)" : "confirmed")
                             : "not confirmed";
    } else {
      c.evidence = "EAFSMC run aborted";
      c.verdict = "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC removes chattering (Figures 10, 12; Table 2 'strongly attenuated')", "", ""};
    if (ea && smc) {
      const double ratio = worst(ea->tv) / std::max(1e-300, worst(smc->tv));
      c.evidence = "TV(τ) EAFSMC " + fmt(ea->tv[0]) + " / " + fmt(ea->tv[1]) + " N m vs SMC (Φ = 0.05) " +
                   fmt(smc->tv[0]) + " / " + fmt(smc->tv[1]) + " (ratio " + fmt(ratio) + "); HFR " +
                   format_share(worst(ea->hfr)) + " vs " + format_share(worst(smc->hfr));
      c.verdict = ratio < 0.01 && worst(ea->hfr) < 0.5 * worst(smc->hfr) ? "confirmed" : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC needs fewer fuzzy rules: (m+1)k^m + k against m k^(2m) (Table 2)", "", ""};
    if (ea && aso_all && aso) {
      c.evidence = "rules per joint, counted from the objects: EAFSMC " + std::to_string(ea->rules_per_joint) +
                   "; ASOFSMC with (e, ė) of all joints " + std::to_string(aso_all->rules_per_joint) + " (total " +
                   std::to_string(aso_all->rules_total) + " = m k^(2m)); ASOFSMC with (s, ṡ) per joint " +
                   std::to_string(aso->rules_per_joint);
      if (fcmac) c.evidence += "; fuzzy-CMAC cells per joint " + std::to_string(fcmac->rules_per_joint);
      const bool vs_all = ea->rules_per_joint < aso_all->rules_per_joint;
      const bool vs_sds = ea->rules_per_joint < aso->rules_per_joint;
      c.verdict = vs_all && vs_sds ? "confirmed"
                  : vs_all         ? "partly (true against the all-joint input set only)"
                                   : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC has a lower ('medium') time cost than the comparators ('high') (Table 2)", "", ""};
    if (ea) {
      c.evidence = "median controller step: EAFSMC " + fmt(ea->step_ns) + " ns";
      bool faster_all = true, faster_any = false;
      for (const Table2Row* r : {aso_all, aso, fsmc, fcmac}) {
        if (!r) continue;
        c.evidence += "; " + r->label + " " + fmt(r->step_ns) + " ns";
        faster_all = faster_all && ea->step_ns < r->step_ns;
        faster_any = faster_any || ea->step_ns < r->step_ns;
      }
      if (smc) c.evidence += "; SMC " + fmt(smc->step_ns) + " ns";
      c.verdict = faster_all ? "confirmed" : faster_any ? "partly" : "not confirmed";
    }
    out.push_back(c);
  }
  {
    Claim c{"EAFSMC is more precise than SMC and FSMC on the ellipse (Figure 13; Table 2 'high')", "", ""};
    const Table2Row* e_ea = find(ellipse, "eafsmc");
    const Table2Row* e_smc = find(ellipse, "smc");
    const Table2Row* e_aso = find(ellipse, "asofsmc");
    if (e_ea && e_smc && e_aso) {
      c.evidence = "ellipse RMSE j1 / j2: EAFSMC " + fmt(e_ea->rmse[0]) + " / " + fmt(e_ea->rmse[1]) + ", SMC " +
                   fmt(e_smc->rmse[0]) + " / " + fmt(e_smc->rmse[1]) + ", ASOFSMC " + fmt(e_aso->rmse[0]) + " / " +
                   fmt(e_aso->rmse[1]) + " rad";
      const bool b_smc = worst(e_ea->rmse) < worst(e_smc->rmse), b_aso = worst(e_ea->rmse) < worst(e_aso->rmse);
      c.verdict = b_smc && b_aso ? "confirmed" : (b_smc || b_aso) ? "partly" : "not confirmed";
    }
    if (ea && smc && aso)
      c.evidence += "; paper-steps RMSE (worst joint): EAFSMC " + fmt(worst(ea->rmse)) + ", SMC " +
                    fmt(worst(smc->rmse)) + ", ASOFSMC " + fmt(worst(aso->rmse));
    out.push_back(c);
  }
  {
    Claim c{"The printed adaptation law (eq 31) with the printed gains is stable (Lyapunov proof, eq 36-40)", "", ""};
    c.evidence = literal.sim.aborted ? "paper-literal run: " + literal.sim.abort_reason
                                     : "paper-literal run completed without divergence";
    c.verdict = literal.sim.aborted ? "not confirmed (errata E3, E4 applied)" : "confirmed";
    out.push_back(c);
  }
  {
    Claim c{"V_j of eq 38 decreases along the closed loop (eq 40)", "", ""};
    if (eafsmc_steps.lyapunov.available) {
      const auto& L = eafsmc_steps.lyapunov;
      c.evidence = "tuned EAFSMC, θ* = final θ: V_j increases on " + pct(L.increase_fraction[0]) + " / " +
                   pct(L.increase_fraction[1]) + " of samples, with |s_j| > " + fmt(L.s_bound) + " rad/s on " +
                   pct(L.violation_fraction[0]) + " / " + pct(L.violation_fraction[1]) + "; V from " + fmt(L.V0[0]) +
                   " to " + fmt(L.Vend[0]) + " (joint 1)";
      c.verdict = worst(L.violation_fraction) < 0.01   ? "confirmed (outside a boundary layer)"
                  : worst(L.violation_fraction) < 0.05 ? "partly"
                                                       : "not confirmed";
    }
    out.push_back(c);
  }
  return out;
}

ReproduceResult reproduce(const fs::path& dir, const ReproduceOptions& opt) {
  using clock = std::chrono::steady_clock;
  ReproduceResult res;
  OutputDir stage(dir, opt.force, "reproduce", "paper study");
  const fs::path root = stage.path();
  const auto t0 = clock::now();
  const auto scs = study_controllers();
  const Scenario steps = builtin_scenario("paper-steps");
  const Scenario ellipse = builtin_scenario("paper-ellipse");
  std::map<std::string, RunOutcome> steps_out, ellipse_out;
  RunOptions no_plots;
  no_plots.plots = false;
  // Every (reference, controller) run is independent and deterministic: run them on all cores.
  struct Job {
    std::string ref;
    const StudyController* sc;
    RunOutcome out;
    std::exception_ptr error;
  };
  std::vector<Job> jobs;
  for (const std::string ref : {"paper-steps", "paper-ellipse"})
    for (const auto& sc : scs) jobs.push_back({ref, &sc, {}, nullptr});
  Scenario lit = steps;  // the printed law, expected to diverge (one more run)
  lit.name = "paper-eafsmc-literal";
  lit = with_controller_section(lit, "{type: eafsmc, parameter_set: paper-literal}");
  if (opt.progress) opt.progress->begin("reproduce: simulations", static_cast<double>(jobs.size() + 1), "runs");
  {
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        try {
          const Scenario s = study_scenario(jobs[i].ref, *jobs[i].sc);
          // Every EAFSMC run with its V_j columns gets the a-posteriori Lyapunov check, as
          // `pamctl run` of its config.yaml does, so re-running that config gives the same log.
          jobs[i].out = run_scenario_in(s, root / "runs" / jobs[i].ref / jobs[i].sc->label, no_plots);
          if (opt.progress) opt.progress->advance(jobs[i].sc->label + " on " + jobs[i].ref);
        } catch (...) {
          jobs[i].error = std::current_exception();
          next = jobs.size();  // stop the other workers too
        }
      }
    };
    const unsigned n = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < n; ++k) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
  }
  for (auto& j : jobs) {
    if (j.error) std::rethrow_exception(j.error);
    auto& rows = j.ref == "paper-steps" ? res.steps : res.ellipse;
    auto& outs = j.ref == "paper-steps" ? steps_out : ellipse_out;
    rows.push_back(make_row(*j.sc, j.ref, j.out));
    outs[j.sc->label] = std::move(j.out);
  }
  const RunOutcome literal = run_scenario_in(lit, root / "runs" / "paper-steps" / "eafsmc-paper-literal", no_plots);
  if (opt.progress) {
    opt.progress->advance("paper-literal EAFSMC");
    opt.progress->end();
  }
  res.claims = evaluate_claims(res.steps, res.ellipse, literal, steps_out["eafsmc"]);
  write_text_file(root / "table2.md", table2_markdown(res.steps));
  write_text_file(root / "table2-ellipse.md", table2_markdown(res.ellipse));
  write_text_file(root / "table2.csv", table2_csv(res.steps, res.ellipse));
  res.compute_s = std::chrono::duration<double>(clock::now() - t0).count();

  // ---- figures
  const auto t1 = clock::now();
  std::vector<fs::path> figs;
  const fs::path F = root / "figures";
  fs::create_directories(F);
  if (opt.figures) {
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
    const std::string input = log_input_name(steps_out["smc"].sim.log.names());  // "tau": torque plants
    for (const auto& [stem, title, csv, J, tracking] : paper_figs) {
      // Figures 10 and 12: the EAFSMC's initial transient (~480 N m) gets a zoomed panel.
      std::optional<Zoom> zoom;
      if (!tracking && csv == &ea_csv) zoom = zoom_after(steps_out["eafsmc"].sim.log, input + J, 0.5);
      paper_figure(g, F / stem, title, *csv, input, J, tracking, zoom, figs);
      flush();
    }
    ellipse_figures(g, F, root / "runs/paper-ellipse",
                    {{"eafsmc", "EAFSMC"}, {"asofsmc", "ASOFSMC (Chang, reconstruction)"}, {"smc", "SMC"}}, ellipse_out,
                    ellipse.reference.ellipse.link_length, figs);
    flush();
    overlay_errors(g, F, root / "runs/paper-steps", "paper-steps", scs, res.steps, figs);
    flush();
    overlay_errors(g, F, root / "runs/paper-ellipse", "paper-ellipse", scs, res.ellipse, figs);
    flush();
    if (opt.progress) opt.progress->begin("reproduce: figures", static_cast<double>(scripts.size()), "scripts");
    run_gnuplot_parallel(scripts, F, std::max(2u, std::thread::hardware_concurrency()), [&] {
      if (opt.progress) opt.progress->advance();
    });
    if (opt.progress) opt.progress->end();
    // Figure 8 and the adapted surfaces, from the adapted EAFSMC object.
    const auto* ea = dynamic_cast<const Eafsmc*>(steps_out["eafsmc"].final_controller.get());
    if (!ea) throw std::runtime_error("reproduce: EAFSMC run did not produce a controller");
    write_eafsmc_figures(*ea, root / "runs/paper-steps/eafsmc", "EAFSMC, paper-steps", true);
    for (const char* f :
         {"membership_grid", "adapted_F1", "adapted_F2", "adapted_B11", "adapted_B12", "adapted_B21", "adapted_B22"}) {
      for (const char* ext : {".png", ".svg"}) {
        const std::string dst = std::string(f) == "membership_grid" ? "fig08_membership" : std::string(f);
        fs::copy_file(root / "runs/paper-steps/eafsmc/plots" / (std::string(f) + ext), F / (dst + ext),
                      fs::copy_options::overwrite_existing);
        figs.push_back(F / (dst + ext));
      }
    }
  }
  res.figures_s = std::chrono::duration<double>(clock::now() - t1).count();

  // ---- report
  auto joint_values = [](const std::vector<double>& v, const char* unit) {
    std::string o;
    for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + fmt(v[i]);
    return (v.size() > 1 ? "(" + o + ")" : o) + " " + unit;
  };
  std::ostringstream md;
  md << "# pamctl: reproduction of the EAFSMC paper's simulation study\n\n"
     << "Anh, Kien, Son & Nam, \"New approach of sliding mode control for nonlinear uncertain pneumatic artificial "
        "muscle manipulator enhanced with adaptive fuzzy estimator\". Every number below was measured by this run "
        "(`pamctl reproduce`); nothing is copied from the paper. Errata and reconstructions: docs/paper.md.\n\n"
     << "Setup: two-link arm P1 = 1, P2 = 2 kg m² (SMC/CTC estimates 1.5, 3), q(0) = "
     << joint_values(steps.plant.q0, "rad") << ", Ts = " << fmt(1e3 * steps.simulation.period) << " ms, RK4 ("
     << steps.simulation.substeps << " substeps), " << fmt(steps.simulation.duration) << " s. Metrics window t ∈ ["
     << fmt(steps.metrics.t_from) << ", " << fmt(std::min(steps.metrics.t_to, steps.simulation.duration))
     << "] s unless stated; TV = total variation of τ, HFR = share of τ's "
        "power above 5 Hz (below 1e-6 shown as < 1e-6); step = median wall time of one controller update, measured "
        "in-process during the run.\n\n"
     << "## Claims checked\n\n"
     << markdown_header({"claim", "measured", "verdict"});
  for (const auto& c : res.claims) md << markdown_row({c.claim, c.evidence, c.verdict});
  md << "\nErrata applied (docs/paper.md): E1 (M12 = P2(1 + cos q2)), E2 (prefilter K = 4), E3 (adaptation sign "
        "+χ s ξ), E4 (τ_k in the B̂ law), G1 (projection keeps B̂ invertible), G2 (no premise law exists in the "
        "paper; none is adapted).\n\n";
  md << "## Table 2, regenerated: paper-steps\n\n" << table2_markdown(res.steps) << "\n";
  md << "## Table 2 on the ellipse (Figure 13)\n\n" << table2_markdown(res.ellipse) << "\n";
  md << "The paper-literal EAFSMC (printed eq 31, printed gains, no projection): "
     << (literal.sim.aborted ? "**aborted**: " + markdown_text(literal.sim.abort_reason) : std::string("completed"))
     << ".\n\n";
  if (opt.figures) {
    md << "## Figures\n\nPaper figures 4 to 13 in the paper's order, then figures the paper does not have.\n\n";
    const auto shown = report_figures();
    for (const auto& f : figs)  // every figure drawn is shown, with its caption
      if (f.extension() == ".png" &&
          std::none_of(shown.begin(), shown.end(), [&](const ReportFigure& r) { return r.stem == f.stem().string(); }))
        throw std::logic_error("reproduce: no caption for the figure " + f.stem().string());
    for (const auto& f : shown) {
      if (std::find(figs.begin(), figs.end(), F / (f.stem + ".png")) == figs.end())
        throw std::logic_error("reproduce: the report names a figure that was not drawn: " + f.stem);
      md << "![" << markdown_text(f.name) << "](figures/" << f.stem << ".png)\n\n*"
         << markdown_text(f.name + ": " + f.text) << "*\n\n";
    }
  }
  md << "## Effective configurations\n\n";
  md << "### paper-steps (SMC)\n\n```yaml\n" << read_text(root / "runs/paper-steps/smc/config.yaml") << "```\n\n";
  md << "### paper-steps (EAFSMC)\n\n```yaml\n" << read_text(root / "runs/paper-steps/eafsmc/config.yaml") << "```\n\n";
  md << "### paper-ellipse (ASOFSMC)\n\n```yaml\n"
     << read_text(root / "runs/paper-ellipse/asofsmc/config.yaml")
     << "```\n\nEvery run's configuration is in runs/<reference>/<controller>/config.yaml.\n\n";
  md << "## Timing\n\nSimulations, metrics and data files: " << fmt(res.compute_s)
     << " s; figures: " << fmt(res.figures_s) << " s.\n";
  write_text_file(root / "report.md", md.str());
  write_text_file(root / "report.html", markdown_to_html(md.str(), root, "pamctl reproduction"));
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) res.files.push_back(fs::relative(e.path(), root));
  stage.commit();
  return res;
}

}  // namespace pamctl
