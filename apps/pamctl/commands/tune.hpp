#pragma once
/// @file tune.hpp
/// `pamctl tune FILE` (tune/tuning.hpp, docs/tuning.md). What runs a tuning's batches is the
/// executable's: `pamctl` runs each batch's (point, case) pairs on this process's threads;
/// `pamctl-mpi` hands them out over MPI ranks (apps/pamctl/start_mpi.cpp sets its runner with
/// set_tune_runner before the app is built; apps/pamctl/tune_mpi.cpp).

#include <string>

#include "pamctl/study/progress.hpp"
#include "pamctl/tune/tuning.hpp"

namespace pamctl::cli {

/// The command line of `tune`; `options` holds TuneOptions' own flags.
struct TuneArgs {
  std::string file, out;
  bool quiet = false, list = false;
  tune::TuneOptions options;
};

/// How `tune` runs: --threads' help, and the run itself (--algorithms included), which returns
/// the exit status (tune_outcome).
struct TuneRunner {
  const char* threads_help;
  int (*run)(const TuneArgs& a, Progress& progress);
};
/// The runner add_tune declares and runs (default: this process's threads).
void set_tune_runner(const TuneRunner& runner);

/// --algorithms: the table of algorithms on stdout; the exit status.
int list_algorithms();
/// The tuning file named on the command line (InputError when none is).
[[nodiscard]] tune::Tuning read_tuning(const TuneArgs& a);
/// a.options with the output folder (-o, or results/<name>) and `progress`.
[[nodiscard]] tune::TuneOptions tune_options(const TuneArgs& a, const tune::Tuning& t, Progress& progress);
/// The outcome on stdout (stderr when interrupted or nothing met the constraints); the exit status.
int tune_outcome(const TuneArgs& a, const tune::TuneOptions& o, const tune::TuneReport& r);

}  // namespace pamctl::cli
