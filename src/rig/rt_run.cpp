#include "pamctl/rig/rt_run.hpp"

#include <algorithm>
#include <memory>

#include "pamctl/control/introspection.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/mat.hpp"
#include "pamctl/live/fdi_meta.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl::rig {

using namespace hw;

namespace {

// The live scope of `--live` (null without): built before the target is touched, so a port it
// cannot have is refused first.
std::unique_ptr<live::Scope> make_scope(const Scenario& s, const Plant& plant, const Controller& ctrl,
                                        const RtRunOptions& opt) {
  if (!opt.live) return nullptr;
  live::ScopeMeta meta;
  meta.scenario = s.name;
  meta.controller = std::string(ctrl.name());
  meta.dof = plant.dof();
  meta.period = s.simulation.period * std::max(1, s.simulation.log_every);  // one published row per logged sample
  meta.signals = rt_log_names(plant, ctrl, s.simulation);
  meta.fdi = live::scope_fdi(s.simulation.fdi);  // the residual panel's thresholds
  return std::make_unique<live::Scope>(std::move(meta), *opt.live);
}

// The loop's options for the run: --lockstep is simulated time, free-running, not real time
// (no SCHED_FIFO busy loop, no mlockall).
RtOptions loop_options(const RtRunOptions& opt, const std::filesystem::path& staging, live::Scope* scope) {
  RtOptions lo = opt.loop;
  if (opt.lockstep) {
    lo.pace = false;
    lo.priority = 0;
    lo.lock_memory = false;
  }
  lo.log_csv = staging / "log.csv";
  lo.scope = scope;
  return lo;
}

// metrics.json's outcome as `pamctl run` writes it (no metrics of a partial run; a metrics
// problem becomes a timing warning).
RunOutcome run_outcome(const Scenario& s, const Plant& plant, const Controller& ctrl, RtRunOutcome& o) {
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
  r.rule_count = introspect(ctrl).rule_count();
  if (!r.sim.aborted) {
    try {
      r.metrics = compute_metrics(o.rt.log, s.metrics, plant.input_name());
    } catch (const std::exception& e) {
      o.rt.timing.warnings.push_back(std::string("no metrics: ") + e.what());
    }
  }
  return r;
}

}  // namespace

RtRunOutcome run_rt_scenario(const Scenario& s, const std::filesystem::path& dir, const RtRunOptions& opt) {
  const Backend& backend = checked_backend(opt.hardware, opt.lockstep);
  check_log_budget(s);
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  std::shared_ptr<Controller> ctrl = make_controller(s);
  std::unique_ptr<live::Scope> scope = make_scope(s, *plant, *ctrl, opt);
  OutputDir out(dir, opt.force, "rt", s.name);
  if (scope && opt.on_live) opt.on_live(scope->url());
  std::unique_ptr<HardwareInterface> hw = backend.make(s, *plant, opt);
  const RtOptions lo = loop_options(opt, out.path(), scope.get());
  write_text_file(out.path() / "config.yaml", s.effective_yaml);

  RtRunOutcome o;
  {
    const HardwareGuard guard;  // a second Ctrl-C lets the loop write the safe command first
    o.rt = run_rt_loop(*hw, *plant, *ref, *ctrl, s.simulation, s.simulation.duration, lo);
  }
  if (scope) scope->finishing("writing results");  // the loop is over: the page says so until the end
  o.controller = std::string(ctrl->name());
  const RunOutcome r = run_outcome(s, *plant, *ctrl, o);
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

}  // namespace pamctl::rig
