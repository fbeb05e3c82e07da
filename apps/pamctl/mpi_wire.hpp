#pragma once
/// @file mpi_wire.hpp
/// The messages pamctl-mpi's verbs send between ranks (defined in campaign_mpi.cpp, shared by the
/// campaign's dispatcher and the tuning's, tune_mpi.cpp): a text (any bytes) to one rank, the
/// text of a probed message, a text broadcast from rank 0, and several texts as one.

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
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

/// The sleep between two polls of Open MPI, whose blocking calls spin at full speed (a rank waiting
/// in one takes a core from the ranks still working): from `first`, doubling up to `last`;
/// reset() after something arrived.
class Backoff {
 public:
  Backoff(std::chrono::microseconds first, std::chrono::microseconds last)
      : first_(first), last_(last), pause_(first) {}
  void sleep() {
    std::this_thread::sleep_for(pause_);
    pause_ = std::min(2 * pause_, last_);
  }
  void reset() { pause_ = first_; }

 private:
  std::chrono::microseconds first_, last_, pause_;
};

/// Whether a message from `source` (or MPI_ANY_SOURCE) waits; its envelope in `st` (MPI_Iprobe).
[[nodiscard]] bool probe_message(int source, MPI_Status& st);
/// The next message from `source`, waited for asleep (a Backoff from 20 µs to 1 ms).
[[nodiscard]] MPI_Status wait_message(int source);

}  // namespace pamctl::mpi
