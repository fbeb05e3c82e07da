#include <gtest/gtest.h>

#include "pamctl/report/plot.hpp"
#include "pamctl/sim/simulator.hpp"

using namespace pamctl;

TEST(Plot, NumericLogColumnsRewritesOnlyStandardSignalReferences) {
  const std::string in =
      "plot 'log.csv' using 't':'qd1' with lines title 'q1', '' using 't':'tau2' title 'tau2', "
      "'log.csv' using (column('q1')+column('q2')):'ctrl.V1', 'surfaces.csv' using 'x':'F1'\n";
  const std::string out = numeric_log_columns(in, 2);
  EXPECT_EQ(out,
            "plot 'log.csv' using 1:6 with lines title 'q1', '' using 1:17 title 'tau2', "
            "'log.csv' using (column(2)+column(3)):'ctrl.V1', 'surfaces.csv' using 'x':'F1'\n");
  EXPECT_EQ(standard_column("e2", 2), 13u);
  EXPECT_EQ(standard_column("u1", 2, "u"), 16u);
  EXPECT_THROW(standard_column("ctrl.V1", 2), std::out_of_range);
}
