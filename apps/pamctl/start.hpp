#pragma once
/// @file start.hpp
/// What one executable of the tool sets up before its verbs are declared, defined once per
/// executable: `pamctl` nothing (start_plain.cpp); `pamctl-mpi` MPI's session and campaigns whose
/// runs are handed out over MPI (start_mpi.cpp). main() calls it first and keeps what it returns
/// until it returns.

#include <memory>

namespace pamctl::cli {

[[nodiscard]] std::shared_ptr<void> start_tool(int* argc, char*** argv);

}  // namespace pamctl::cli
