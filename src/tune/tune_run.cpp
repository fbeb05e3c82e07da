/// @file tune_run.cpp
/// `pamctl tune`'s driver (tune_run.hpp): the optimiser backends (tune_internal.hpp) on the unit
/// cube, every evaluation journaled (exact numbers) in a resumable job folder (job_folder.hpp) so
/// that `--resume` replays the optimiser to where it was cut off and gives the same result, and
/// the outputs (tune_summary.hpp).

#include "pamctl/tune/tune_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "../study/job_folder.hpp"
#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/study/progress.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/tune/evaluate.hpp"
#include "tune_internal.hpp"
#include "tune_journal.hpp"
#include "tune_summary.hpp"

namespace fs = std::filesystem;

namespace pamctl::tune {

namespace {

using namespace detail;

constexpr JobKind kTuningJob{"tuning", "tune", "tuning.json", false};

std::string state_text(const Tuning& t, bool complete, std::size_t evals) {
  nlohmann::ordered_json j;
  j["tuning"] = t.name;
  j["fingerprint"] = t.fingerprint();
  j["complete"] = complete;
  j["evaluations"] = evals;
  return j.dump(2) + "\n";
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One tuning in its job folder: the optimiser's batches replayed from the journal (resume) or
// evaluated and journaled.
class Driver {
 public:
  Driver(const Tuning& t, const TuneOptions& opt, Clock::time_point t0, std::vector<Evaluation> journal,
         TuneReport& rep)
      : t_(t),
        opt_(opt),
        t0_(t0),
        journal_(std::move(journal)),
        rep_(rep),
        exec_(opt.executor ? opt.executor : case_thread_executor(opt.threads)),
        job_(opt.out, opt.force || opt.resume, kTuningJob, t.name) {
    write_text_file(job_.path() / "tuning.yaml", t.file_text);
    write_text_file(job_.path() / "base.yaml", t.base_yaml);
    std::vector<std::string> rows;
    for (std::size_t k = 0; k < journal_.size(); ++k) rows.push_back(csv_row(t, k, journal_[k]));
    job_.start_journal(csv_header(t), rows);
    // From here on the staging folder is a resumable result at every instant (its journal is
    // appended a whole row at a time): once it holds an evaluation, a second Ctrl-C keeps it
    // (OutputDir::keep_on_fast_exit).
    job_.write_state(state_text(t, false, journal_.size()));
    if (!journal_.empty()) job_.output().keep_on_fast_exit(true);
  }

  // Runs the optimiser to its end, the budget or an interrupt; then writes the result.
  void run() {
    if (opt_.progress) opt_.progress->begin("tune " + t_.name, static_cast<double>(t_.max_evaluations), "evaluations");
    std::string stop;
    bool interrupted = false;
    try {
      stop = run_backend(t_.algorithm, problem());
    } catch (const BudgetSpent&) {
      const double elapsed = seconds_since(t0_);
      stop = evals_.size() >= t_.max_evaluations             ? "evaluation budget spent"
             : t_.max_wall_s > 0 && elapsed >= t_.max_wall_s ? "wall-time budget spent"
                                                             : "budget spent";
    } catch (const Interrupted&) {
      interrupted = true;
    } catch (const InputError&) {
      throw;  // a journal that does not match: nothing to keep
    } catch (...) {
      // Anything else (a bug, memory): the evaluations done so far stay resumable.
      if (opt_.progress) opt_.progress->end(false);
      job_.close_journal();
      keep_incomplete();
      throw;
    }
    if (opt_.progress) opt_.progress->end(evals_.size() >= t_.max_evaluations);
    job_.close_journal();
    rep_.evaluations = evals_.size();
    // Interrupted before the first evaluation ended: nothing to keep (the staging folder goes,
    // the target stays as it was), as a campaign does.
    if (interrupted && evals_.empty()) throw Interrupted("interrupted before the first evaluation ended");
    if (interrupted)
      keep_incomplete();
    else
      finish(stop);
  }

 private:
  detail::Problem problem() {
    Problem p;
    p.dim = t_.variables.size();
    p.constraints = t_.constraint_count();
    for (const auto& v : t_.variables) p.x0.push_back(v.unit(v.initial));
    p.seed = t_.seed;
    p.max_evaluations = t_.max_evaluations;
    p.population = t_.population;
    p.batch = [this](const std::vector<std::vector<double>>& points) { return batch(points); };
    return p;
  }

  // The optimiser's batch: the points already in the journal replayed (they must be the points
  // asked for now), the others evaluated (all their cases at once, on the executor) and
  // journaled, in order.
  std::vector<PointValue> batch(const std::vector<std::vector<double>>& points) {
    throw_if_interrupted();
    if (evals_.size() >= t_.max_evaluations || (t_.max_wall_s > 0 && seconds_since(t0_) >= t_.max_wall_s))
      throw BudgetSpent{};
    const std::size_t take = std::min(points.size(), t_.max_evaluations - evals_.size());
    std::vector<std::vector<double>> fresh;
    for (std::size_t i = 0; i < take; ++i) {
      const std::size_t k = evals_.size() + i;
      if (k < journal_.size()) {
        if (journal_[k].x != points[i])
          throw InputError((opt_.out / kJobJournal).string() + ": evaluation " + std::to_string(k) +
                           " of the journal is at another point than the optimiser asks for now (another build or "
                           "library version?): run the tuning anew with --force");
      } else {
        fresh.push_back(points[i]);
      }
    }
    const std::vector<Evaluation> computed = evaluate(t_, fresh, exec_);
    std::vector<PointValue> values;
    std::size_t next_fresh = 0;
    for (std::size_t i = 0; i < take; ++i) {
      const std::size_t k = evals_.size();
      const bool replay = k < journal_.size();
      Evaluation e = replay ? journal_[k] : computed[next_fresh++];
      if (replay)
        ++rep_.replayed;
      else
        job_.append(csv_row(t_, k, e));
      if (e.feasible()) best_ = std::min(best_, e.objective);
      values.push_back({e.objective, e.constraints});
      evals_.push_back(std::move(e));
      if (opt_.progress)
        opt_.progress->advance(std::isfinite(best_) ? "best " + cell(best_) : std::string("no feasible point yet"));
      if (opt_.on_evaluation) opt_.on_evaluation(evals_.size());
    }
    if (take < points.size()) throw BudgetSpent{};
    return values;
  }

  // What an interrupted (or failed) tuning leaves: the journal and a state that --resume accepts.
  void keep_incomplete() {
    job_.keep_incomplete(state_text(t_, false, evals_.size()));
    rep_.complete = false;
  }

  void finish(const std::string& stop) {
    try {
      rep_.stop_reason = stop;
      write_complete(t_, evals_, stop, job_.path(), opt_, exec_, rep_);
      job_.complete(state_text(t_, true, evals_.size()));
      rep_.complete = true;
    } catch (const Interrupted&) {
      for (const char* f : {kHistory, "summary.md", "tuned.yaml"}) fs::remove(job_.path() / f);
      fs::remove_all(job_.path() / "figures");
      keep_incomplete();
    }
  }

  const Tuning& t_;
  const TuneOptions& opt_;
  Clock::time_point t0_;
  std::vector<Evaluation> journal_, evals_;
  TuneReport& rep_;
  CaseExecutor exec_;
  JobFolder job_;
  double best_ = INFINITY;
};

}  // namespace

TuneReport run_tuning(const Tuning& t, const TuneOptions& opt) {
  const auto t0 = Clock::now();
  TuneReport rep;
  if (check_job_target(opt.out, kTuningJob, t.fingerprint(), opt.resume, opt.force)) {
    rep.complete = true;
    return rep;
  }
  std::vector<Evaluation> journal;
  if (opt.resume) journal = read_journal(t, opt.out / kJobJournal);
  Driver(t, opt, t0, std::move(journal), rep).run();
  rep.wall_s = seconds_since(t0);
  return rep;
}

}  // namespace pamctl::tune
