#include "pamctl/report/plot.hpp"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "child_process.hpp"
#include "pamctl/interrupt.hpp"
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

void run_gnuplot_parallel(const std::vector<std::string>& scripts, const std::filesystem::path& work_dir,
                          unsigned jobs, const std::function<void()>& done) {
  std::atomic<std::size_t> next{0};
  std::vector<std::string> errors(scripts.size());
  std::atomic<bool> interrupted{false};
  auto worker = [&](unsigned id) {
    for (std::size_t i = next++; i < scripts.size(); i = next++) {
      try {
        const auto sub = work_dir / (".gp" + std::to_string(id));
        std::filesystem::create_directories(sub);
        run_gnuplot(scripts[i], sub);
        std::filesystem::remove_all(sub);
        if (done) done();
      } catch (const Interrupted&) {
        interrupted = true;
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < std::max(1u, jobs); ++k) pool.emplace_back(worker, k);
  worker(0);
  for (auto& t : pool) t.join();
  if (interrupted) throw Interrupted("interrupted");
  for (const auto& e : errors)
    if (!e.empty()) throw std::runtime_error(e);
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

std::vector<std::filesystem::path> plot_run(const RunPlotSpec& s) {
  std::vector<std::filesystem::path> written;
  std::ostringstream g;
  g << "set datafile separator ','\n"
    << "set key top right box opaque\n"
    << "set grid\n"
    << "set xlabel 'time t [s]'\n";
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
        {"control_" + J, "control input, joint " + J, s.input_label,
         data + " using 't':'" + s.input + J + "' with lines lw 1 lc rgb '#2ca02c' title '" + s.input + "_" + J + "'"},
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
        written.push_back(path);
      }
    }
  }
  run_gnuplot(numeric_log_columns(g.str(), s.dof), s.out_dir);
  return written;
}

std::vector<std::filesystem::path> plot_membership(const std::filesystem::path& csv,
                                                   const std::filesystem::path& out_dir,
                                                   const std::vector<std::string>& names, const std::string& title,
                                                   const std::string& stem, bool svg) {
  std::vector<std::filesystem::path> written;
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
    written.push_back(path);
  }
  run_gnuplot(g.str(), out_dir);
  return written;
}

std::vector<std::filesystem::path> plot_surfaces(const std::filesystem::path& csv, const std::filesystem::path& out_dir,
                                                 const std::vector<std::string>& outputs, const std::string& title,
                                                 bool svg) {
  std::vector<std::filesystem::path> written;
  std::ostringstream g;
  g << "set datafile separator ','\nset xlabel 's_1 [rad/s]'\nset ylabel 's_2 [rad/s]'\n"
    << "set view 60,30\nset pm3d at s\nset palette rgb 33,13,10\nunset key\nset hidden3d\n";
  std::vector<std::pair<std::string, std::string>> terms{{"pngcairo size 700,560 font 'Sans,10'", ".png"}};
  if (svg) terms.emplace_back("svg size 700,560 font 'Sans,10' dynamic", ".svg");
  for (const auto& out : outputs) {
    for (const auto& [term, ext] : terms) {
      const auto path = out_dir / ("adapted_" + out + ext);
      g << "set terminal " << term << "\nset output " << gnuplot_quote(path) << "\nset title "
        << gnuplot_quote(title + ": adapted " + out + "(s)") << " noenhanced\nset zlabel '" << out << "' rotate\n"
        << "splot " << gnuplot_quote(csv) << " using 's1':'s2':'" << out << "' with pm3d\nunset output\n";
      written.push_back(path);
    }
  }
  run_gnuplot(g.str(), out_dir);
  return written;
}

}  // namespace pamctl
