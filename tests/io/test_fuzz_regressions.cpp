// Inputs the libFuzzer targets (fuzz/) found, kept as regression tests. Each would hang or crash
// before its fix, so every case runs in a child process with an alarm: a regression fails the
// test in seconds instead of growing memory until CTest's timeout.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/reference/reference.hpp"

using namespace pamctl;

namespace {

// Exit code 0 when parsing `text` throws an InputError whose message contains `needle`;
// otherwise prints what happened to stderr and exits 1.
[[noreturn]] void parse_expecting_error(const std::string& text, const std::string& needle) {
  alarm(20);
  try {
    (void)parse_scenario(text, "fuzz.yaml");
    std::fprintf(stderr, "accepted without error\n");
  } catch (const InputError& e) {
    if (std::string(e.what()).find(needle) != std::string::npos) std::_Exit(0);
    std::fprintf(stderr, "message without '%s': %s\n", needle.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an InputError: %s\n", e.what());
  }
  std::fflush(stderr);
  std::_Exit(1);
}

}  // namespace

// yaml-cpp 0.7's YAML::LoadAll() loops forever (allocating) on a ',' outside a flow collection
// (jbeder/yaml-cpp#1040); fuzz_scenario found it in its first seconds.
TEST(FuzzRegressions, StrayCommaIsASyntaxErrorNotAHang) {
  for (const auto& [text, needle] : std::initializer_list<std::pair<std::string, std::string>>{
           {",", "fuzz.yaml:1: YAML syntax error: unexpected ','"},
           {",\n", "fuzz.yaml:1: YAML syntax error: unexpected ','"},
           {"\n\n, x\n", "fuzz.yaml:3: YAML syntax error: unexpected ','"},
           {"[1, 2]\n,\n", "fuzz.yaml:2: YAML syntax error: unexpected ','"},
           {"# EAFSMC\xff\xff\n,\nname: x\n", "fuzz.yaml:2: YAML syntax error"},
       }) {
    SCOPED_TRACE(text);
    EXPECT_EXIT(parse_expecting_error(text, needle), testing::ExitedWithCode(0), "");
  }
}

// The bounded document count keeps the earlier behaviour: one document (with or without a leading
// "---") is read; a second one is an error on the line of its separator.
TEST(FuzzRegressions, DocumentCountUnchanged) {
  EXPECT_EQ(parse_scenario("---\nname: one\n", "fuzz.yaml").name, "one");
  EXPECT_EQ(parse_scenario("name: one\n...\n", "fuzz.yaml").name, "one");
  for (const std::string text :
       {"name: a\n---\nname: b\n", "name: a\n---\nname: b\n---\nname: c\n", "---\nname: a\n---\nname: b\n"}) {
    SCOPED_TRACE(text);
    try {
      (void)parse_scenario(text, "fuzz.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.yaml:", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("a second YAML document"), std::string::npos) << e.what();
    }
  }
  try {
    (void)parse_scenario("name: a\n---\nname: b\n", "fuzz.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("fuzz.yaml:2:", 0), 0u) << e.what();
  }
}

// EAFSMC's grid has k^n rules of n + n^2 consequents: parse_scenario() probes the controller, so
// 7 membership functions on 8 joints allocated 3.3 GB (libFuzzer: out-of-memory), 12 joints far
// more. Such sizes are an InputError now, before anything is allocated.
TEST(FuzzRegressions, HugeEafsmcGridIsRejectedBeforeAllocating) {
  auto serial_eafsmc = [](std::size_t n) {
    std::string links, q0, levels, b0;
    for (std::size_t i = 0; i < n; ++i) {
      links += "    - {length: 0.5, mass: 1.0}\n";
      q0 += std::string(i ? ", " : "") + "0.1";
      levels += "    - [0.1, 0]\n";
      b0 += std::string(i ? ", " : "") + "[";
      for (std::size_t j = 0; j < n; ++j) b0 += std::string(j ? ", " : "") + (i == j ? "5" : "0");
      b0 += "]";
    }
    return "plant:\n  type: serial\n  links:\n" + links + "  initial_q: [" + q0 +
           "]\nreference:\n  type: steps\n  levels:\n" + levels + "controller:\n  type: eafsmc\n  B0: [" + b0 + "]\n";
  };
  for (std::size_t n : {8u, 12u}) {
    SCOPED_TRACE(n);
    EXPECT_EXIT(parse_expecting_error(serial_eafsmc(n), "key 'controller.mf_grid': 7 membership functions on " +
                                                            std::to_string(n) + " joints make"),
                testing::ExitedWithCode(0), "");
  }
  // Five functions keep 7 joints below the limit (5^7 * 56 = 4.4e6 consequents).
  EXPECT_EXIT(parse_expecting_error(serial_eafsmc(7) + "  mf_grid: paper-eq46-5\n  chi_f: x\n", "controller.chi_f"),
              testing::ExitedWithCode(0), "");
}

// CsvReference checked the values at the rows only: q = -1e308 0.1 s after q = 0 is finite, but
// the interpolated q̇_d between them is -inf (fuzz_csv, with its dictionary, in a second).
TEST(FuzzRegressions, CsvWhoseDerivativesOverflowIsRejected) {
  const auto p = std::filesystem::temp_directory_path() / "pamctl_fuzz_regression.csv";
  for (const auto& [text, needle] : std::initializer_list<std::pair<std::string, std::string>>{
           {"t,q1,q2\n0,0,0\n0.1,-1e308,0.2\n", ":3: joint 1: the interpolated reference or its derivatives overflow"},
           {"t,q1,q2\n0,0,0\n1e-305,0,1\n", ":3: joint 2:"},
           {"t,q1,q2,dq1,dq2\n0,0,0,0,1e308\n0.5,0,0,0,-1e308\n", ":3: joint 2:"},
           {"t,q1,q2\n0,0,0\n0.1,1e299,0\n0.2,-1e299,0\n", ":3: joint 1:"},
       }) {
    SCOPED_TRACE(text);
    std::ofstream(p, std::ios::binary) << text;
    try {
      const CsvReference ref(p, 2);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  // Large but harmless values still load and sample finitely.
  std::ofstream(p, std::ios::binary) << "t,q1,q2\n0,0,0\n0.1,1e100,0\n0.2,-1e100,0\n";
  const CsvReference ref(p, 2);
  ReferenceSample r(2);
  ref.sample(0.05, r);
  EXPECT_TRUE(std::isfinite(r.q[0]) && std::isfinite(r.dq[0]) && std::isfinite(r.ddq[0]));
  std::filesystem::remove(p);
}
