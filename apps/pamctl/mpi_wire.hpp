#pragma once
/// @file mpi_wire.hpp
/// The messages pamctl-mpi's verbs send between ranks (defined in campaign_mpi.cpp, shared by the
/// campaign's dispatcher and the tuning's, tune_mpi.cpp): a text (any bytes) to one rank, the
/// text of a probed message, a text broadcast from rank 0, and several texts as one.

#include <mpi.h>

#include <string>
#include <vector>

namespace pamctl::mpi {

void send_text(const std::string& s, int to, int tag);
/// Receives the message `st` describes (MPI_Probe / MPI_Iprobe).
[[nodiscard]] std::string recv_text(const MPI_Status& st);
/// Rank 0's `blob` to every rank (the others' `blob` is replaced by it).
void broadcast(std::string& blob);
/// Length-prefixed parts ("N:bytes" each) and back.
[[nodiscard]] std::string pack(const std::vector<std::string>& parts);
[[nodiscard]] std::vector<std::string> unpack(const std::string& b);

}  // namespace pamctl::mpi
