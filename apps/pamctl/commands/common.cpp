/// @file common.cpp
/// What several verbs share (common.hpp).

#include "commands/common.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/error.hpp"
#include "pamctl/params.hpp"

namespace pamctl::cli {

std::string exit_footer(const std::string& interrupt_keeps) {
  return "Exit status: 0 ok, 2 bad input or usage (the message names the file, key or option), 3 a run diverged "
         "or aborted, 1 internal error, 130 interrupted (SIGINT/SIGTERM): " +
         interrupt_keeps + "\n";
}

CLI::Validator finite_in(double lo, double hi, bool lo_open) {
  return CLI::Validator(
      [lo, hi, lo_open](std::string& in) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(in, &used);
          if (used != in.size()) throw std::invalid_argument(in);
        } catch (const std::exception&) {
          return "expected a number (got '" + in + "')";
        }
        const std::string range =
            std::string(lo_open ? "(" : "[") + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]";
        if (!std::isfinite(v)) return "expected a finite number in " + range + " (got '" + in + "')";
        if ((lo_open ? v <= lo : v < lo) || v > hi) return "expected a number in " + range + " (got '" + in + "')";
        return "";
      },
      "NUMBER", "finite number");
}

Scenario scenario_from(const std::string& arg) {
  if (arg.empty()) return builtin_scenario("paper-steps");
  for (const auto& n : builtin_scenario_names())
    if (arg == n) return builtin_scenario(n);
  return load_scenario(arg);
}

Scenario with_duration(Scenario s, double duration) {
  if (!(duration > 0)) return s;
  const std::string v = number_text(duration);  // 0.2, not 0.20000000000000001
  return duration > s.metrics.t_from
             ? with_settings(s, {{"simulation.duration", v}, {"metrics.to", v}}, "--duration " + v)
             : with_settings(s, {{"simulation.duration", v}}, "--duration " + v);
}

void add_output_options(CLI::App& sub, const std::string& default_dir, std::string& out, bool& force, bool& quiet) {
  sub.add_option("-o,--output", out, "output folder (default " + default_dir + ")");
  sub.add_flag("--force", force,
               "replace a previous pamctl result in the output folder (never other files, '.', '/', the home "
               "folder or a parent of the working folder)");
  sub.add_flag("-q,--quiet", quiet, "no progress lines");
}

std::filesystem::path output_dir(const std::string& out, const std::filesystem::path& fallback) {
  return out.empty() ? fallback : std::filesystem::path(out);
}

CLI::Option* add_off_flag(CLI::App& sub, const std::string& name, bool& on, const std::string& help) {
  return sub.add_flag_callback(
      name, [&on] { on = false; }, help);
}

std::vector<double> parse_snapshot_times(const std::vector<std::string>& given) {
  std::vector<double> out;
  std::vector<std::string> items;
  std::string all;
  for (const auto& g : given) {
    all += (all.empty() ? "" : ",") + g;
    for (std::size_t from = 0;;) {
      const std::size_t comma = g.find(',', from);
      items.push_back(g.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
  }
  for (const auto& i : items) {
    if (i.empty()) throw InputError("--fuzzy-snapshots '" + all + "': an empty item (write e.g. 5,10)");
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(i, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != i.size() || !std::isfinite(v))
      throw InputError("--fuzzy-snapshots: expected times in seconds, e.g. 5,10 (got '" + i + "')");
    out.push_back(v);
  }
  return out;
}

void add_live_options(CLI::App& sub, LiveOptions& a, const char* port_names) {
  sub.add_flag("--live", a.live,
               "serve a live scope of the loop in the browser (docs/live.md): prints its URL on stderr");
  a.scope_options.push_back(
      sub.add_option(port_names, a.scope.port, "--live: the scope's TCP port (default 8080; 0: any free port)")
          ->check(CLI::Range(0, 65535)));
  a.scope_options.push_back(sub.add_option("--bind", a.scope.bind,
                                           "--live: the address to listen on (default 127.0.0.1, this machine only)"));
  a.scope_options.push_back(sub.add_option("--live-rate", a.scope.rate_hz,
                                           "--live: rows per second sent to the browser (default 60), in [1, 10000]")
                                ->check(finite_in(1.0, 10000.0, false)));
}

void check_live_options(const LiveOptions& a) {
  if (a.live) return;
  for (const auto* o : a.scope_options)
    if (o->count() > 0)
      throw InputError(o->get_name() +
                       ": an option of the live scope, which runs only with --live (add --live, or "
                       "drop " +
                       o->get_name() + ")");
}

void warn_if_open(const std::string& bind) {
  if (bind != "127.0.0.1" && bind != "localhost" && bind != "::1")
    std::fprintf(stderr,
                 "pamctl: warning: the live scope listens on %s, not only on this machine (127.0.0.1): anyone who "
                 "can reach it can watch the loop\n",
                 bind.c_str());
}

Command with_plugin_option(Command c) {
  auto files = std::make_shared<std::vector<std::string>>();
  c.app
      ->add_option("--plugin", *files,
                   "load a plug-in law: a shared library built with PAMCTL_PLUGIN against this pamctl "
                   "(docs/own-law-cpp.md); repeatable")
      ->type_name("FILE")
      ->allow_extra_args(false);
  c.run = [files, inner = std::move(c.run)] {
    load_plugins(*files, "--plugin");
    return inner();
  };
  return c;
}

}  // namespace pamctl::cli
