// `pamctl tune` on every core and over MPI ranks (issue 35): the same history.csv and tuned.yaml
// whatever runs the batches (1, 2 or 3 threads, an executor that runs the pairs backwards,
// `mpirun -np 2 pamctl-mpi tune`), and the driver handing a whole CMA-ES generation's points x
// cases to the executor at once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "pamctl/study/run.hpp"
#include "pamctl/tune/tuning.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

using namespace pamctl::tune;
namespace fs = std::filesystem;
using pamctl::test::slurp;

namespace {

const fs::path kSource = PAMCTL_SOURCE_DIR;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-tune-parallel-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// smoke.yaml as a one-case CMA-ES tuning (n = 2: generations of 6 points) of 40 evaluations, the
// base made absolute; written to `dir`/one-case.yaml.
fs::path one_case_file(const fs::path& dir) {
  std::string s = slurp(kSource / "scenarios/tuning/smoke.yaml");
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"base: ../paper-steps.yaml", "base: " + (kSource / "scenarios/paper-steps.yaml").string()},
      {"  - {name: heavy, set: {simulation.duration: 4, plant.P2: 3.6}}\n", ""},
      {"evaluations: 30", "evaluations: 40"},
      {"algorithm: nlopt:LN_BOBYQA", "algorithm: cmaes"}};
  for (const auto& [from, to] : edits) {
    const auto at = s.find(from);
    if (at == std::string::npos) throw std::logic_error("smoke.yaml has no '" + from + "'");
    s.replace(at, from.size(), to);
  }
  const fs::path f = dir / "one-case.yaml";
  pamctl::write_text_file(f, s);
  return f;
}

TuneOptions options(const fs::path& out, unsigned threads) {
  TuneOptions o;
  o.out = out;
  o.plots = false;
  o.threads = threads;
  return o;
}

void expect_same_result(const fs::path& a, const fs::path& b) {
  for (const char* f : {"history.csv", "tuned.yaml", "summary.md"}) {
    SCOPED_TRACE(f);
    ASSERT_TRUE(fs::exists(a / f));
    EXPECT_EQ(slurp(a / f), slurp(b / f));
  }
}

}  // namespace

TEST(TuneParallel, TheThreadCountChangesNothing) {
  const fs::path d = scratch("threads");
  const Tuning t = load_tuning(one_case_file(d));
  ASSERT_EQ(t.cases.size(), 1u);
  for (const unsigned threads : {1u, 2u, 3u}) {
    const TuneReport r = run_tuning(t, options(d / ("t" + std::to_string(threads)), threads));
    ASSERT_TRUE(r.complete && r.found);
    EXPECT_EQ(r.evaluations, 40u);
  }
  expect_same_result(d / "t1", d / "t2");
  expect_same_result(d / "t1", d / "t3");
  // An executor that runs a batch's pairs last to first: the results go by index all the same.
  TuneOptions o = options(d / "backwards", 1);
  o.executor = [](const Tuning& tt, const std::vector<std::vector<double>>& points) {
    const std::size_t nc = tt.cases.size();
    std::vector<CaseResult> out(points.size() * nc);
    for (std::size_t k = out.size(); k-- > 0;) out[k] = run_case(tt, tt.cases[k % nc], points[k / nc]);
    return out;
  };
  ASSERT_TRUE(run_tuning(t, o).complete);
  expect_same_result(d / "t1", d / "backwards");
  fs::remove_all(d);
}

TEST(TuneParallel, AGenerationIsOneBatchOfItsPointsTimesTheCases) {
  const fs::path d = scratch("batches");
  // Two cases, n = 2: CMA-ES's generation is 6 points, 12 (point, case) pairs a batch.
  std::string s = slurp(one_case_file(d));
  s.replace(s.find("cases:\n"), 7, "cases:\n  - {name: heavy, set: {simulation.duration: 4, plant.P2: 3.6}}\n");
  const Tuning t = parse_tuning(s, "two-cases.yaml", d);
  ASSERT_EQ(t.cases.size(), 2u);
  std::vector<std::size_t> pairs;
  TuneOptions o = options(d / "out", 2);
  const CaseExecutor threads = case_thread_executor(2);
  o.executor = [&](const Tuning& tt, const std::vector<std::vector<double>>& points) {
    pairs.push_back(points.size() * tt.cases.size());
    return threads(tt, points);
  };
  const TuneReport r = run_tuning(t, o);
  ASSERT_TRUE(r.complete && r.found);
  // 40 evaluations: 6 full generations and 4 points of the 7th (the budget), then summary.md's
  // re-runs of the default and the tuned gains on the 2 tuning cases and the 2 held-out ones.
  const std::vector<std::size_t> expect = {12, 12, 12, 12, 12, 12, 8, 4, 4};
  EXPECT_EQ(pairs, expect);
  fs::remove_all(d);
}

#ifdef PAMCTL_MPI_CLI
TEST(TuneParallel, MpiRanksEqualThreads) {
  const fs::path d = scratch("mpi");
  const fs::path file = one_case_file(d);
  const std::string cli = PAMCTL_CLI, mpi = PAMCTL_MPI_CLI, mpiexec = PAMCTL_MPIEXEC;
  const auto threaded = pamctl::testing::shell(cli + " tune " + file.string() + " --threads 2 --no-plots -q -o " +
                                               (d / "threaded").string() + " 2>&1");
  ASSERT_EQ(threaded.rc, 0) << threaded.out;
  // ASan's leak check sees Open MPI's own start-up allocations: off for the MPI processes only.
  const std::string mpirun = "ASAN_OPTIONS=detect_leaks=0 OMPI_MCA_rmaps_base_oversubscribe=1 " + mpiexec +
                             " --allow-run-as-root --oversubscribe -np 2 " + mpi + " tune ";
  const auto ranks =
      pamctl::testing::shell(mpirun + file.string() + " --no-plots -q -o " + (d / "mpi").string() + " 2>&1");
  ASSERT_EQ(ranks.rc, 0) << ranks.out;
  expect_same_result(d / "threaded", d / "mpi");
  // A refused file: rank 0 names it and every rank ends (none waits for work).
  pamctl::write_text_file(d / "bad.yaml", slurp(file) + "populaton: 3\n");
  const auto bad =
      pamctl::testing::shell(mpirun + (d / "bad.yaml").string() + " -q -o " + (d / "bad").string() + " 2>&1");
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.out.find("populaton"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(d / "bad"));
  fs::remove_all(d);
}
#endif
