#include "pamctl/report/plot.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "child_process.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/parallel.hpp"
#include "pamctl/sim/simulator.hpp"

namespace pamctl {

std::string gnuplot_quote(const std::filesystem::path& p) {
  std::string s = p.string(), out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else
      out += c;
  }
  return out + "'";
}

bool gnuplot_available() { return detail::in_path("gnuplot"); }

std::string numeric_log_columns(const std::string& script, std::size_t dof) {
  // Replace 'name' by its column number where it follows "using ", ":" or "column(" and names
  // a standard log signal; everything else (titles, labels, other files' columns) is kept.
  const auto standard = standard_signal_names(dof, "tau");
  const auto standard_u = standard_signal_names(dof, "u");
  auto column_of = [&](const std::string& name) -> std::string {
    for (const auto* list : {&standard, &standard_u})
      for (std::size_t i = 0; i < list->size(); ++i)
        if ((*list)[i] == name) return std::to_string(i + 1);
    return "";
  };
  auto follows = [&](std::size_t pos, const char* what) {
    const std::size_t n = std::char_traits<char>::length(what);
    return pos >= n && script.compare(pos - n, n, what) == 0;
  };
  std::string out;
  out.reserve(script.size());
  for (std::size_t i = 0; i < script.size(); ++i) {
    if (script[i] == '\'' && (follows(i, "using ") || follows(i, ":") || follows(i, "column("))) {
      const std::size_t end = script.find('\'', i + 1);
      if (end != std::string::npos) {
        const std::string col = column_of(script.substr(i + 1, end - i - 1));
        if (!col.empty()) {
          out += col;
          i = end;
          continue;
        }
      }
    }
    out += script[i];
  }
  return out;
}

namespace {

/// The work of a script for balancing the shares: its bytes (data blocks and commands) and a
/// figure file's worth per terminal it sets (measured on the reproduction's scripts: gnuplot
/// reads data blocks at ≈ 14 MB/s and draws a figure file in ≈ 20–200 ms: ≈ 1 MB of block text).
std::size_t script_work(const std::string& script) {
  std::size_t files = 0;
  for (std::size_t p = script.find("set terminal"); p != std::string::npos; p = script.find("set terminal", p + 1))
    ++files;
  return script.size() + 1000000 * files;
}

}  // namespace

void run_gnuplot_parallel(const std::vector<std::string>& scripts, const std::filesystem::path& work_dir, unsigned jobs,
                          const std::function<void()>& done) {
  if (scripts.empty()) return;
  const std::size_t workers = std::min<std::size_t>(std::max(1u, jobs), scripts.size());
  // The largest scripts first, each to the share with the least work so far; a share keeps the
  // scripts' order.
  std::vector<std::size_t> order(scripts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::vector<std::size_t> work(scripts.size());
  for (std::size_t i = 0; i < scripts.size(); ++i) work[i] = script_work(scripts[i]);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return work[a] > work[b]; });
  std::vector<std::vector<std::size_t>> share(workers);
  std::vector<std::size_t> load(workers, 0);
  for (const std::size_t i : order) {
    const auto w = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    share[w].push_back(i);
    load[w] += work[i];
  }
  static std::atomic<unsigned> next_dir{0};  // a work folder per process, also across concurrent calls
  parallel_for(workers, static_cast<unsigned>(workers), [&](std::size_t w, unsigned) {
    try {
      std::sort(share[w].begin(), share[w].end());
      std::string text;
      for (const std::size_t i : share[w]) text += scripts[i] + "\nreset session\n";
      const auto sub = work_dir / (".gp" + std::to_string(next_dir++));
      std::filesystem::create_directories(sub);
      run_gnuplot(text, sub);
      std::filesystem::remove_all(sub);
      if (done)
        for (std::size_t k = 0; k < share[w].size(); ++k) done();
    } catch (const Interrupted&) {
      throw;
    } catch (const std::exception& e) {
      throw std::runtime_error(e.what());
    }
  });
}

void run_gnuplot(const std::string& script, const std::filesystem::path& work_dir) {
  const auto gp = work_dir / ".plot.gp";
  const auto err = work_dir / ".plot.err";
  {
    std::ofstream f(gp);
    f << script;
    if (!f) throw std::runtime_error("cannot write " + gp.string());
  }
  int rc = 0;
  try {
    rc = detail::run_child({"gnuplot", gp.string()}, err);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(gp, ec);
    std::filesystem::remove(err, ec);
    throw;
  }
  std::string msg;
  {
    std::ifstream e(err);
    std::stringstream ss;
    ss << e.rdbuf();
    msg = ss.str();
  }
  std::filesystem::remove(gp);
  std::filesystem::remove(err);
  if (rc != 0) throw std::runtime_error("gnuplot failed (exit " + std::to_string(rc) + "): " + msg);
}

std::string log_input_name(const std::vector<std::string>& names) {
  const auto has = [&](const char* n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  return has("u1") && !has("tau1") ? "u" : "tau";
}

std::string input_axis_label(const std::string& input, const std::string& joint) {
  if (input == "u") return "valve voltage u_" + joint + " [V]";
  if (input == "tau") return "torque {/Symbol t}_" + joint + " [N m]";
  return input + "_" + joint;
}

namespace {
struct Style {
  const char* colour;
  const char* dash;
};
// Twelve colours and twelve dash patterns, each used once.
// Colours far apart (Okabe-Ito and Tableau picks, no two of similar hue and lightness) and dash
// patterns long enough to tell apart in a key sample: solid, long dashes, dash-dot families.
constexpr Style kStyles[overlay_styles] = {
    {"#1f77b4", "solid"},  {"#e66100", "(10,4)"},         {"#009e73", "(18,5,4,5)"}, {"#d62728", "(5,4)"},
    {"#7b3294", "(22,6)"}, {"#8c510a", "(12,4,3,4,3,4)"}, {"#e7298a", "(3,3)"},      {"#000000", "(26,4,6,4)"},
    {"#a6a600", "(14,4)"}, {"#17becf", "(8,3,2,3)"},      {"#5e3c99", "(2,5)"},      {"#b15928", "(30,8)"},
};
}  // namespace

std::string overlay_style(std::size_t i) {
  const Style& st = kStyles[i % overlay_styles];
  return std::string("lc rgb '") + st.colour + "' dt " + st.dash + " lw 1.8";
}

std::string safe_state_marker(double t, const std::string& label, const std::string& colour, double y) {
  std::ostringstream g;
  g.precision(10);
  g << "set arrow from " << t << ", graph 0 to " << t << ", graph 1 nohead dt 3 lw 2 lc rgb '" << colour
    << "' front\nset label " << gnuplot_quote(label) << " at " << t << ", graph " << y
    << " offset -0.6,0 right front tc rgb '" << colour << "' noenhanced\n";
  return g.str();
}

std::string overlay_plot(const std::vector<OverlaySeries>& series, const std::string& column, const std::string& prefix,
                         unsigned every) {
  std::ostringstream g, marks;
  std::map<double, std::vector<std::size_t>> safe;  // safe-state time -> the series that entered it then
  g << "plot " << prefix;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& se = series[i];
    g << (i || !prefix.empty() ? ", " : "") << gnuplot_quote(se.csv);
    if (every > 1) g << " every " << every;
    g << " using 't':'" << column << "' with lines " << overlay_style(i) << " title " << gnuplot_quote(se.title);
    if (se.safe_state_time) safe[*se.safe_state_time].push_back(i);
  }
  g << "\n";
  // One marker per time, in the curve's colour (grey and every name when several share it);
  // the labels of different times stacked, not printed over each other.
  double y = 0.04;
  for (const auto& [t, who] : safe) {
    std::string names;
    for (std::size_t i : who) names += (names.empty() ? "" : ", ") + series[i].title;
    marks << safe_state_marker(t, "safe state (" + names + ")",
                               who.size() == 1 ? kStyles[who[0] % overlay_styles].colour : "#444444", y);
    y = y < 0.4 ? y + 0.06 : 0.04;
  }
  return marks.str() + g.str() + (safe.empty() ? "" : "unset arrow\nunset label\n");
}

namespace {
/// The plant input and the safe-state time recorded in a simulator log (header, loop.safe).
std::pair<std::string, std::optional<double>> log_facts(const std::filesystem::path& csv, bool want_safe) {
  std::ifstream f(csv);
  std::string line;
  if (!std::getline(f, line)) throw std::runtime_error("plot: cannot read " + csv.string());
  std::vector<std::string> names;
  for (std::size_t a = 0, b = 0; b != std::string::npos; a = b + 1) {
    b = line.find(',', a);
    names.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
  }
  std::optional<double> safe;
  const auto it = std::find(names.begin(), names.end(), "loop.safe");
  if (want_safe && it != names.end()) {
    const auto col = static_cast<std::size_t>(it - names.begin());
    while (!safe && std::getline(f, line)) {
      std::size_t a = 0;
      for (std::size_t k = 0; k < col && a < line.size(); ++k) a = std::min(line.find(',', a), line.size()) + 1;
      if (a < line.size() && std::strtod(line.c_str() + a, nullptr) != 0.0) safe = std::strtod(line.c_str(), nullptr);
    }
  }
  return {log_input_name(names), safe};
}
}  // namespace

PlotScript run_plot_script(const RunPlotSpec& s) {
  PlotScript out;
  const auto [logged_input, logged_safe] = log_facts(s.csv, !s.safe_state_time);
  const std::string input = s.input.empty() ? logged_input : s.input;
  const std::optional<double> safe = s.safe_state_time ? s.safe_state_time : logged_safe;
  std::ostringstream g;
  g << "set datafile separator ','\n"
    << "set key top right box opaque\n"
    << "set grid\n"
    << "set offsets 0, 0, graph 0.05, graph 0.05\n"  // a signal held at its limit stays visible
    << "set xlabel 'time t [s]'\n";
  if (safe) g << safe_state_marker(*safe, "safe state");
  struct Fig {
    std::string stem, what, ylabel, plot;
  };
  std::vector<std::string> terms{"pngcairo size 900,420 font 'Sans,10'"};
  if (s.svg) terms.push_back("svg size 900,420 font 'Sans,10' dynamic");
  for (std::size_t j = 1; j <= s.dof; ++j) {
    const std::string J = std::to_string(j);
    const std::string data = gnuplot_quote(s.csv);
    const std::vector<Fig> figs{
        {"tracking_" + J, "tracking, joint " + J, "joint angle q_" + J + " [rad]",
         data + " using 't':'qd" + J + "' with lines dt 2 lw 2 lc rgb '#d62728' title 'desired q_{d" + J + "}', " +
             data + " using 't':'q" + J + "' with lines lw 1.5 lc rgb '#1f77b4' title 'actual q_" + J + "'"},
        {"error_" + J, "tracking error, joint " + J, "error e_" + J + " = q_" + J + " - q_{d" + J + "} [rad]",
         data + " using 't':'e" + J + "' with lines lw 1.5 lc rgb '#1f77b4' title 'e_" + J + "'"},
        {"control_" + J, (input == "u" ? "valve voltage, joint " : "control input, joint ") + J,
         s.input_label.empty() ? input_axis_label(input, J) : s.input_label,
         data + " using 't':'" + input + J + "' with lines lw 1 lc rgb '#2ca02c' title '" +
             (input == "tau" ? "{/Symbol t}" : input) + "_" + J + "'"},
        {"surface_" + J, "sliding surface, joint " + J, "s_" + J + " [rad/s]",
         data + " using 't':'s" + J + "' with lines lw 1 lc rgb '#9467bd' title 's_" + J + "'"},
    };
    for (const auto& f : figs) {
      for (std::size_t k = 0; k < terms.size(); ++k) {
        const std::string ext = k == 0 ? ".png" : ".svg";
        const auto path = s.out_dir / (f.stem + ext);
        g << "set terminal " << terms[k] << "\n"
          << "set output " << gnuplot_quote(path) << "\n"
          << "set title " << gnuplot_quote(s.title + ": " + f.what) << " noenhanced\n"
          << "set ylabel " << gnuplot_quote(f.ylabel) << "\n"
          << "plot " << f.plot << "\n"
          << "unset output\n";
        out.outputs.push_back(path);
      }
    }
  }
  out.text = numeric_log_columns(g.str(), s.dof);
  return out;
}

std::vector<std::filesystem::path> plot_run(const RunPlotSpec& s) {
  const PlotScript p = run_plot_script(s);
  run_gnuplot(p.text, s.out_dir);
  return p.outputs;
}

PlotScript membership_plot_script(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                  const std::vector<std::string>& names, const std::string& title,
                                  const std::string& stem, bool svg) {
  PlotScript ps;
  std::ostringstream g;
  g << "set datafile separator ','\nset grid\nset key outside right\nset xlabel 'sliding surface s_j [rad/s]'\n"
    << "set ylabel 'membership {/Symbol m}(s_j) [-]'\nset yrange [-0.05:1.05]\n";
  std::vector<std::pair<std::string, std::string>> terms{{"pngcairo size 900,420 font 'Sans,10'", ".png"}};
  if (svg) terms.emplace_back("svg size 900,420 font 'Sans,10' dynamic", ".svg");
  for (const auto& [term, ext] : terms) {
    const auto path = out_dir / (stem + ext);
    g << "set terminal " << term << "\nset output " << gnuplot_quote(path) << "\nset title " << gnuplot_quote(title)
      << " noenhanced\n"
      << "plot ";
    for (std::size_t i = 0; i < names.size(); ++i)
      g << (i ? ", " : "") << gnuplot_quote(csv) << " using 's':'" << names[i] << "' with lines lw 2 title '"
        << names[i] << "'";
    g << "\nunset output\n";
    ps.outputs.push_back(path);
  }
  ps.text = g.str();
  return ps;
}

std::vector<std::filesystem::path> plot_membership(const std::filesystem::path& csv,
                                                   const std::filesystem::path& out_dir,
                                                   const std::vector<std::string>& names, const std::string& title,
                                                   const std::string& stem, bool svg) {
  const PlotScript ps = membership_plot_script(csv, out_dir, names, title, stem, svg);
  run_gnuplot(ps.text, out_dir);
  return ps.outputs;
}

PlotScript surfaces_plot_script(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                const std::vector<std::string>& outputs, const std::string& title, bool svg) {
  PlotScript ps;
  std::ostringstream g;
  g << "set datafile separator ','\nset xlabel 's_1 [rad/s]'\nset ylabel 's_2 [rad/s]'\n"
    << "set view 60,30\nset pm3d at s\nset palette rgb 33,13,10\nunset key\nset hidden3d\n";
  std::vector<std::pair<std::string, std::string>> terms{{"pngcairo size 700,560 font 'Sans,10'", ".png"}};
  if (svg) terms.emplace_back("svg size 700,560 font 'Sans,10' dynamic", ".svg");
  // z units: F̂ estimates q̈ [rad/s²]; B̂ maps the plant input to q̈ [rad/s² per input unit]; the input
  // from the log beside the surfaces (torque [N m] or valve voltage [V]).
  std::string input_unit = "input unit";
  if (const auto log = csv.parent_path() / "log.csv"; std::filesystem::exists(log))
    input_unit = log_facts(log, false).first == "u" ? "V" : "N m";
  for (const auto& out : outputs) {
    const std::string hat = out.substr(0, 1) + "̂" + out.substr(1);
    const std::string unit = out[0] == 'F'   ? " [rad/s²]"
                             : out[0] == 'B' ? " [rad/s² per " + input_unit + "]"
                             : out[0] == 'H' ? " [rad/s²]"
                                             : "";
    for (const auto& [term, ext] : terms) {
      const auto path = out_dir / ("adapted_" + out + ext);
      g << "set terminal " << term << "\nset output " << gnuplot_quote(path) << "\nset title "
        << gnuplot_quote(title + ": adapted " + out + "(s)") << " noenhanced\nset zlabel " << gnuplot_quote(hat + unit)
        << " rotate noenhanced\n"
        << "splot " << gnuplot_quote(csv) << " using 's1':'s2':'" << out << "' with pm3d\nunset output\n";
      ps.outputs.push_back(path);
    }
  }
  ps.text = g.str();
  return ps;
}

std::vector<std::filesystem::path> plot_surfaces(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                                 const std::vector<std::string>& outputs, const std::string& title,
                                                 bool svg) {
  const PlotScript ps = surfaces_plot_script(csv, out_dir, outputs, title, svg);
  run_gnuplot(ps.text, out_dir);
  return ps.outputs;
}

}  // namespace pamctl
