/// @file fdi.cpp
/// `pamctl fdi calibrate RESULT`: the fault diagnosis's thresholds from a campaign's healthy runs
/// (study/fdi_calibrate.hpp, docs/fault-diagnosis.md "Calibration").

#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands/command.hpp"
#include "commands/common.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/fdi_calibrate.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::cli {

namespace {

struct FdiArgs {
  std::string result, out;
  bool force = false;
  FdiCalibrationOptions options;
};

int calibrate(const FdiArgs& a) {
  if (a.result.empty()) throw InputError("fdi calibrate: name a campaign result folder (pamctl campaign … -o DIR)");
  if (!a.out.empty() && std::filesystem::exists(a.out) && !a.force)
    throw InputError("fdi calibrate: -o " + a.out + " exists: give --force to replace it");
  const FdiCalibration cal = calibrate_fdi(a.result, a.options);
  const std::string yaml = fdi_calibration_yaml(cal, a.options);
  if (a.out.empty()) {
    std::fputs(yaml.c_str(), stdout);
    return kExitOk;
  }
  write_text_file_atomic(a.out, yaml);
  std::printf(
      "fdi calibrate: %zu healthy runs, %.3g h; thresholds encoder %g, chamber %g, torque %g%s\nwritten to %s\n",
      cal.healthy_runs, cal.hours, cal.fit[0].largest > 0 ? cal.fit[0].h : cal.threshold_before[0],
      cal.fit[1].largest > 0 ? cal.fit[1].h : cal.threshold_before[1],
      cal.fit[2].largest > 0 ? cal.fit[2].h : cal.threshold_before[2],
      cal.act ? " (the runs had fdi.act: true: see the file's note)" : "", a.out.c_str());
  return kExitOk;
}

}  // namespace

Command add_fdi(CLI::App& app) {
  auto a = std::make_shared<FdiArgs>();
  auto* sub = app.add_subcommand("fdi", "the fault diagnosis: calibrate its thresholds (docs/fault-diagnosis.md)");
  sub->footer(exit_footer("nothing is written."));
  sub->require_subcommand(1);
  auto* cal = sub->add_subcommand(
      "calibrate", "CUSUM thresholds from a campaign's healthy runs for a false-alarm rate; writes a YAML fdi: block");
  cal->footer(exit_footer("nothing is written (the -o file is written whole at the end: the old one or the new one)."));
  cal->add_option("result", a->result, "a campaign result folder with fault-diagnosis columns")->required();
  cal->add_option("--rate", a->options.rate_per_hour,
                  "target false alarms per hour, all residuals together (default 0.01)")
      ->check(finite_in(0.0, 1e6, true));
  cal->add_option("--margin", a->options.margin,
                  "thresholds at least this times the largest healthy peak (default 1.2)")
      ->check(finite_in(1.0, 100.0, false));
  cal->add_option("-o,--output", a->out, "write the YAML here (default: stdout)");
  cal->add_flag("--force", a->force, "replace the -o file");
  return {sub, [a] { return calibrate(*a); }};
}

}  // namespace pamctl::cli
