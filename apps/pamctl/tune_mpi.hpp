#pragma once
/// @file tune_mpi.hpp
/// `mpirun -np K pamctl-mpi tune FILE -o DIR` (docs/tuning.md): rank 0 reads the tuning, sends
/// its text to every rank (each reads it back and checks its fingerprint: the ranks must see the
/// same base scenario), runs the optimiser and hands each batch's (point, case) pairs out one at
/// a time over the ranks (a dynamic queue, as campaign_mpi.cpp's: a rank gets its next pair when
/// it has sent its last result), running some itself on --threads worker threads (default 1)
/// beside the dispatcher. The results go where the threaded run puts them, so tuned.yaml and
/// history.csv are the threaded run's, byte for byte.

#include "commands/tune.hpp"

namespace pamctl::cli {

/// pamctl-mpi's tune runner (start_mpi.cpp sets it): rank 0 as above, every other rank runs what
/// rank 0 hands out and returns its exit status.
int tune_over_mpi(const TuneArgs& a, Progress& progress);

}  // namespace pamctl::cli
