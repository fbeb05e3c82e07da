// pamctl.campaign, pamctl.campaign_merge and pamctl.tune: the CLI's studies from Python, with
// laws written in Python among the controllers (law.hpp; docs/own-law.md "The Python route").
//
// A Python law takes the GIL once per sample, so a campaign's or a tuning's threads take turns:
// the default is one thread. To use every core, run shards in separate processes (each one
// Python interpreter with its own GIL: campaign(..., shard="I/N")) and join them with
// campaign_merge, as `pamctl campaign --shard` and `pamctl campaign merge` do.
#include <pybind11/stl.h>

#include <algorithm>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "law.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/campaign_executor.hpp"
#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_merge.hpp"
#include "pamctl/study/campaign_run.hpp"
#include "pamctl/tune/tune_run.hpp"
#include "pamctl/tune/tuning_file.hpp"

namespace pamctl::python {

namespace {

/// Every registered law must be one the file runs (a law it does not name would be ignored).
void check_named(const LawRegistrations& laws, const std::vector<std::string>& named, const std::string& file,
                 const std::string& key) {
  for (const auto& t : laws.types())
    if (std::find(named.begin(), named.end(), t) == named.end()) {
      std::string list;
      for (const auto& n : named) list += (list.empty() ? "" : ", ") + n;
      throw InputError(file + ": " + key + " does not name the law '" + t + "' (it names " + list + "); add " + t +
                       " to " + key);
    }
}

py::dict campaign_dict(const CampaignReport& r, const CampaignOptions& o) {
  py::dict d;
  d["out"] = o.out.string();
  d["total"] = r.total;
  d["done"] = r.done;
  d["failed"] = r.failed;
  d["skipped"] = r.skipped;
  d["complete"] = r.complete;
  d["wall_s"] = r.wall_s;
  d["table"] = r.table;
  return d;
}

CampaignOptions campaign_options(const py::object& out, const std::string& name, bool resume, bool force, bool plots,
                                 bool worst_runs) {
  CampaignOptions o;
  o.out = out.is_none() ? std::filesystem::path("results") / name : to_path(out);
  o.resume = resume;
  o.force = force;
  o.plots = plots;
  o.worst_runs = worst_runs;
  return o;
}

py::dict campaign(const py::object& file, const py::object& law, const py::object& out, unsigned threads,
                  const std::string& shard, bool resume, bool force, bool plots, bool worst_runs) {
  if (threads < 1) throw InputError("campaign: threads must be >= 1 (got 0)");
  const LawRegistrations laws(law);
  const std::filesystem::path path = to_path(file);
  const Campaign c = without_gil([&] { return load_campaign(path, {threads, true}); });
  check_named(laws, c.controllers, path.string(), "controllers");
  CampaignOptions o = campaign_options(out, c.name, resume, force, plots, worst_runs);
  if (!shard.empty()) std::tie(o.shard, o.shards) = parse_shard(shard, "shard");
  const CampaignReport r = without_gil([&] { return run_campaign(c, o, thread_executor(threads)); });
  return campaign_dict(r, o);
}

py::dict campaign_merge(const std::vector<py::object>& shards, const py::object& out, const py::object& law, bool force,
                        bool plots, bool worst_runs) {
  const LawRegistrations laws(law);
  std::vector<std::filesystem::path> dirs;
  for (const auto& s : shards) dirs.push_back(to_path(s));
  if (out.is_none()) throw InputError("campaign_merge: give the merged result's folder with out=");
  const CampaignOptions o = campaign_options(out, "", false, force, plots, worst_runs);
  const CampaignReport r = without_gil([&] { return merge_campaign(dirs, o); });
  return campaign_dict(r, o);
}

py::dict tune(const py::object& file, const py::object& law, const py::object& out, unsigned threads, bool resume,
              bool force, bool plots) {
  if (threads < 1) throw InputError("tune: threads must be >= 1 (got 0)");
  const LawRegistrations laws(law);
  const std::filesystem::path path = to_path(file);
  const tune::Tuning t = without_gil([&] { return tune::load_tuning(path); });
  check_named(laws, {t.controller}, path.string(), "controller");
  tune::TuneOptions o;
  o.out = out.is_none() ? std::filesystem::path("results") / t.name : to_path(out);
  o.threads = threads;
  o.resume = resume;
  o.force = force;
  o.plots = plots;
  const tune::TuneReport r = without_gil([&] { return tune::run_tuning(t, o); });
  py::dict d;
  d["out"] = o.out.string();
  d["evaluations"] = r.evaluations;
  d["complete"] = r.complete;
  d["found"] = r.found;
  d["best"] = r.best;
  d["best_x"] = r.best_x;  // the optimiser's unit cube
  py::dict tuned;          // the tuned values by variable name ("kp", "lambda[1]"), as in tuned.yaml
  for (std::size_t i = 0; i < r.best_x.size() && i < t.variables.size(); ++i)
    tuned[py::str(t.variables[i].name())] = t.variables[i].value(r.best_x[i]);
  d["tuned"] = tuned;
  d["stop_reason"] = r.stop_reason;
  d["wall_s"] = r.wall_s;
  d["tables"] = r.tables;
  return d;
}

}  // namespace

void bind_studies(py::module_& m) {
  m.def("campaign", &campaign, py::arg("file"), py::arg("law") = py::none(), py::arg("out") = py::none(),
        py::arg("threads") = 1, py::arg("shard") = "", py::arg("resume") = false, py::arg("force") = false,
        py::arg("plots") = true, py::arg("worst_runs") = true,
        "Runs a campaign file as `pamctl campaign` does and writes its result folder (out, default "
        "results/<name>); returns a dict (out, total, done, failed, complete, wall_s, table). law= (a law or a "
        "list) makes Python laws available to the file's controllers: list. A Python law takes the GIL per "
        "sample, so threads > 1 take turns; for every core run shard='I/N' in N processes and campaign_merge");
  m.def("campaign_merge", &campaign_merge, py::arg("shards"), py::arg("out"), py::arg("law") = py::none(),
        py::arg("force") = false, py::arg("plots") = true, py::arg("worst_runs") = true,
        "Joins shard folders into one result, as `pamctl campaign merge` (law=: the Python laws the worst runs "
        "re-run)");
  m.def("tune", &tune, py::arg("file"), py::arg("law") = py::none(), py::arg("out") = py::none(),
        py::arg("threads") = 1, py::arg("resume") = false, py::arg("force") = false, py::arg("plots") = true,
        "Runs a tuning file as `pamctl tune` does (out, default results/<name>: tuned.yaml, history.csv, "
        "summary.md); returns a dict (best, best_x, evaluations, ...). law=: the Python law the file's "
        "controller: names; its declared parameters are the keys the file can tune");
}

}  // namespace pamctl::python
