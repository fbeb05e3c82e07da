// log.mat (issue 21, part 1): written by pamctl, read back by matio's own reader and compared
// with log.csv bit for bit; the Simulink "structure with time" layout; metrics and config.
#include <gtest/gtest.h>
#include <matio.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "pamctl/io/mat.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/study/run.hpp"
#include "support/files.hpp"
#include "support/process.hpp"

using namespace pamctl;
namespace fs = std::filesystem;

namespace {

struct MatDeleter {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatDeleter>;
using VarPtr = std::unique_ptr<matvar_t, VarDeleter>;

std::string mat_string(const matvar_t* v) {
  EXPECT_EQ(v->class_type, MAT_C_CHAR);
  return std::string(static_cast<const char*>(v->data), v->nbytes);
}

const double* mat_doubles(const matvar_t* v, std::size_t rows, std::size_t cols) {
  EXPECT_EQ(v->class_type, MAT_C_DOUBLE);
  EXPECT_EQ(v->rank, 2);
  EXPECT_EQ(v->dims[0], rows);
  EXPECT_EQ(v->dims[1], cols);
  return static_cast<const double*>(v->data);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pamctl-test-mat-" + name);
  fs::remove_all(d);
  return d;
}

// Every group of log.mat against the CSV log: the same doubles, the names as labels.
void expect_mat_is_csv(const fs::path& mat, const fs::path& csv, std::size_t groups_at_least) {
  const SignalLog log = SignalLog::read_csv(csv);
  MatPtr m(Mat_Open(mat.c_str(), MAT_ACC_RDONLY));
  ASSERT_TRUE(m) << mat;
  const auto groups = mat_signal_groups(log.names());
  EXPECT_GE(groups.size(), groups_at_least);
  const std::size_t n = log.rows(), tcol = log.index("t");
  std::size_t checked = 0;
  for (const auto& [name, cols] : groups) {
    SCOPED_TRACE(name);
    VarPtr v(Mat_VarRead(m.get(), name.c_str()));
    ASSERT_TRUE(v) << "no variable " << name;
    ASSERT_EQ(v->class_type, MAT_C_STRUCT);
    const double* time = mat_doubles(Mat_VarGetStructFieldByName(v.get(), "time", 0), n, 1);
    const matvar_t* sig = Mat_VarGetStructFieldByName(v.get(), "signals", 0);
    ASSERT_TRUE(sig && sig->class_type == MAT_C_STRUCT);
    const double* values =
        mat_doubles(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(sig), "values", 0), n, cols.size());
    const double* dims = mat_doubles(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(sig), "dimensions", 0), 1, 1);
    EXPECT_EQ(dims[0], static_cast<double>(cols.size()));
    EXPECT_EQ(mat_string(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(sig), "label", 0)), name);
    matvar_t* labels = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(sig), "labels", 0);
    ASSERT_TRUE(labels && labels->class_type == MAT_C_CELL);
    for (std::size_t j = 0; j < cols.size(); ++j) {
      EXPECT_EQ(mat_string(Mat_VarGetCell(labels, static_cast<int>(j))), log.names()[cols[j]]);
      for (std::size_t k = 0; k < n; ++k) {
        ASSERT_TRUE(same_bits(values[j * n + k], log.at(k, cols[j]))) << log.names()[cols[j]] << " row " << k;
        ++checked;
      }
    }
    for (std::size_t k = 0; k < n; ++k) ASSERT_TRUE(same_bits(time[k], log.at(k, tcol)));
    EXPECT_NE(mat_string(Mat_VarGetStructFieldByName(v.get(), "blockName", 0)).find("pamctl/"), std::string::npos);
  }
  EXPECT_EQ(checked, n * (log.names().size() - 1));  // every column but t, once
}

}  // namespace

TEST(Mat, GroupsAreSignalFamiliesAndTimeIsNone) {
  const auto g = mat_signal_groups({"t", "q1", "q2", "qd1", "qd2", "e1", "e2", "tau1", "tau2", "ctrl.V1", "ctrl.V2",
                                    "plant.P_ag1", "loop.safe", "9x", "metrics"});
  ASSERT_EQ(g.size(), 9u);
  EXPECT_EQ(g[0].first, "q");
  EXPECT_EQ(g[0].second, (std::vector<std::size_t>{1, 2}));
  EXPECT_EQ(g[1].first, "qd");
  EXPECT_EQ(g[4].first, "ctrl");
  EXPECT_EQ(g[5].first, "plant");
  EXPECT_EQ(g[6].first, "loop");
  EXPECT_EQ(g[7].first, "s9x");              // a MATLAB identifier
  EXPECT_EQ(g[8].first, "metrics_signals");  // not the metrics struct
}

TEST(Mat, RunWritesLogMatThatMatioReadsBackAsTheCsv) {
  const fs::path d = scratch("run");
  RunOptions o;
  o.plots = false;
  o.mat = true;
  const Scenario s = with_controller(builtin_scenario("paper-steps"), "eafsmc");
  const RunOutcome r = run_scenario(s, d, o);
  ASSERT_FALSE(r.sim.aborted);
  ASSERT_TRUE(fs::exists(d / "log.mat"));
  expect_mat_is_csv(d / "log.mat", d / "log.csv", 6);
  MatPtr m(Mat_Open((d / "log.mat").c_str(), MAT_ACC_RDONLY));
  VarPtr metrics(Mat_VarRead(m.get(), "metrics"));
  ASSERT_TRUE(metrics);
  const double* rmse = mat_doubles(Mat_VarGetStructFieldByName(metrics.get(), "rmse", 0), 1, 2);
  EXPECT_TRUE(same_bits(rmse[0], r.metrics.joints[0].rmse));
  EXPECT_TRUE(same_bits(rmse[1], r.metrics.joints[1].rmse));
  VarPtr config(Mat_VarRead(m.get(), "config"));
  ASSERT_TRUE(config);
  EXPECT_EQ(mat_string(config.get()), pamctl::test::slurp(d / "config.yaml"));
}

TEST(Mat, RigRunAndTheCliFlag) {
  const fs::path d = scratch("cli");
  const auto p =
      pamctl::testing::shell(std::string("'") + PAMCTL_CLI + "' run '" + PAMCTL_SOURCE_DIR +
                             "/scenarios/robustness/nominal.yaml' -o '" + d.string() + "' --no-plots --mat -q 2>&1");
  ASSERT_EQ(p.rc, 0) << p.out;
  expect_mat_is_csv(d / "log.mat", d / "log.csv", 8);  // q, qd, …, u, ctrl, plant, meas, loop
}
