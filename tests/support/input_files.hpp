#pragma once
/// @file input_files.hpp
/// What the input tests (tests/io/test_corpus.cpp, test_limits.cpp, test_scenario.cpp) share: a
/// fresh temporary folder per test with helpers to write files and FIFOs into it, and the
/// message of the InputError a scenario text raises. Test support only.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::test {

class InputFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("pamctl_" + std::string(info->test_suite_name()) + "_" + std::string(info->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path write(const std::string& name, const std::string& bytes) const {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  /// A named pipe: opening it for reading blocks until a writer comes.
  std::filesystem::path fifo(const std::string& name) const {
    const std::filesystem::path p = dir_ / name;
    EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0) << p;
    return p;
  }
  std::filesystem::path dir_;
};

/// The message of the InputError parse_scenario(yaml, source) throws ("" when it accepts the text).
inline std::string scenario_error(const std::string& yaml, const std::string& source = "bad.yaml") {
  try {
    (void)parse_scenario(yaml, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace pamctl::test
