#include "pamctl/hw/rt_run.hpp"

#include <algorithm>
#include <memory>

#include "pamctl/error.hpp"
#include "pamctl/hw/comedi_hardware.hpp"
#include "pamctl/hw/sim_hardware.hpp"
#include "pamctl/hw/udp_hardware.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/mat.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::hw {

bool hardware_backend_known(const std::string& name) noexcept {
  return name == "sim" || name == "udp" || name == "comedi";
}
bool hardware_backend_built(const std::string& name) noexcept {
  return name == "sim" || name == "udp" || (name == "comedi" && comedi_built());
}

RtRunOutcome run_rt_scenario(const Scenario& s, const std::filesystem::path& dir, const RtRunOptions& opt) {
  if (!hardware_backend_known(opt.hardware))
    throw InputError("--hardware '" + opt.hardware + "': allowed values are sim, udp, comedi");
  if (!hardware_backend_built(opt.hardware))
    throw InputError(
        "--hardware " + opt.hardware +
        ": this pamctl was built without comedilib (install libcomedi-dev and rebuild); use --hardware sim "
        "or udp");
  if (opt.lockstep && opt.hardware == "comedi") throw InputError("--lockstep: only with --hardware sim or udp");
  check_log_budget(s);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  std::shared_ptr<Controller> ctrl = make_controller(s);
  // The live scope first: a port it cannot have is refused before the target is touched.
  std::unique_ptr<live::Scope> scope;
  if (opt.live) {
    live::ScopeMeta meta;
    meta.scenario = s.name;
    meta.controller = std::string(ctrl->name());
    meta.dof = plant->dof();
    meta.period = s.simulation.period * std::max(1, s.simulation.log_every);  // one published row per logged sample
    meta.signals = rt_log_names(*plant, *ctrl, s.simulation);
    scope = std::make_unique<live::Scope>(std::move(meta), *opt.live);
  }
  OutputDir out(dir, opt.force, "rt", s.name);
  if (scope && opt.on_live) opt.on_live(scope->url());
  const auto cycles = static_cast<std::size_t>(std::llround(s.simulation.duration / s.simulation.period)) + 1;
  std::unique_ptr<HardwareInterface> hw;
  if (opt.hardware == "sim") {
    SimHardwareOptions so;
    so.lockstep = opt.lockstep;
    hw = std::make_unique<SimHardware>(*plant, s.simulation, so);
  } else if (opt.hardware == "udp") {
    UdpConfig u = s.hardware.udp;
    if (opt.port >= 0) u.port = opt.port;
    if (!opt.host.empty()) u.host = opt.host;
    UdpHardwareOptions uo;
    uo.lockstep = opt.lockstep;
    uo.expected_cycles = cycles;
    hw = std::make_unique<UdpHardware>(*plant, s.simulation, u, uo);
  } else {
    hw = make_comedi_hardware(*plant, s.simulation, s.hardware.comedi);
  }
  RtOptions lo = opt.loop;
  if (opt.lockstep) {  // simulated time: free-running, not real time (no SCHED_FIFO busy loop, no mlockall)
    lo.pace = false;
    lo.priority = 0;
    lo.lock_memory = false;
  }
  lo.log_csv = out.path() / "log.csv";
  write_text_file(out.path() / "config.yaml", s.effective_yaml);

  lo.scope = scope.get();
  RtRunOutcome o;
  {
    const HardwareGuard guard;  // a second Ctrl-C lets the loop write the safe command first
    o.rt = run_rt_loop(*hw, *plant, *ref, *ctrl, s.simulation, lo);
  }
  if (scope) scope->finishing("writing results");  // the loop is over: the page says so until the end
  o.controller = std::string(ctrl->name());

  // metrics.json as `pamctl run` writes it.
  RunOutcome r;
  r.sim.aborted = o.rt.stop != RtStop::Completed;  // interrupted too: no metrics of a partial run
  r.sim.abort_time = static_cast<double>(o.rt.last_sample) * s.simulation.period;
  r.sim.abort_reason = o.rt.stop_reason;
  r.sim.wall_time_s = o.rt.wall_time_s;
  r.sim.controller_median_ns = o.rt.controller_median_ns;
  r.sim.steps = o.rt.steps;
  r.sim.safe_state = o.rt.safe_state;
  r.sim.safe_state_time = o.rt.safe_state_time;
  r.sim.fault_reason = o.rt.fault_reason;
  r.sim.saturated_samples = o.rt.saturated_samples;
  r.sim.frozen_samples = o.rt.frozen_samples;
  r.controller = o.controller;
  r.rule_count = introspect(*ctrl).rule_count();
  if (!r.sim.aborted) {
    try {
      r.metrics = compute_metrics(o.rt.log, s.metrics, plant->input_name());
    } catch (const std::exception& e) {
      o.rt.timing.warnings.push_back(std::string("no metrics: ") + e.what());
    }
  }
  o.metrics = r.metrics;
  if (opt.mat)  // from the log the loop kept, after the loop: no file work on the real-time path
    write_log_mat(out.path() / "log.mat", o.rt.log, r.metrics.joints.empty() ? nullptr : &r.metrics, s.effective_yaml,
                  s.name);
  write_text_file(out.path() / "metrics.json", metrics_json(s, r));
  write_text_file(out.path() / "timing.json", timing_json(o.rt, lo, s.simulation.period, opt.hardware));
  out.commit();
  if (scope) scope->finish(o.rt.safe_state ? "safe state" : to_string(o.rt.stop));  // the results are written
  o.dir = dir;
  return o;
}

}  // namespace pamctl::hw
