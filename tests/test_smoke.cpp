#include <gtest/gtest.h>
#include "pamctl/io/scenario.hpp"
TEST(Smoke, BuiltinScenarioLoads) { EXPECT_EQ(pamctl::builtin_scenario("paper-steps").name, "paper-steps"); }
