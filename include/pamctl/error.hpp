#pragma once
/// @file error.hpp
/// Error types. Configuration-time code throws; real-time code returns status values.

#include <stdexcept>
#include <string>

namespace pamctl {

/// Bad user input: a scenario file, a CSV file or a command-line value. The message names
/// the file, the line or key, and what is allowed.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Numerical trouble detected during a run (NaN/Inf, divergence, singular estimate).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The work was interrupted (SIGINT / SIGTERM, interrupt.hpp): the tool exits 130.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace pamctl
