#pragma once
/// @file history.hpp
/// What the scope's page can read again: the rows of the last seconds, which a stream that
/// connects late gets as its first frame (live mode), and the log file with its zoom windows
/// at full resolution (offline mode, GET /log.csv). Private to src/live/.

#include <httplib.h>

#include <cstddef>
#include <filesystem>
#include <vector>

namespace pamctl::live::scope_detail {

/// The rows of the last kHistorySeconds, oldest first (consumer-owned, under the mutex).
class History {
 public:
  History(std::size_t rows, std::size_t width);
  /// Appends `n` rows of width doubles; the oldest go once the history is full.
  void append(const double* rows, std::size_t n);
  /// The rows held, oldest first (row-major).
  [[nodiscard]] std::vector<double> copy() const;

 private:
  std::size_t width_, rows_, start_ = 0, count_ = 0;
  std::vector<double> data_;
};

/// GET /log.csv in offline mode: the log (404 unless still a regular file), or with t0/t1[/max]
/// the zoom's window read again at full resolution (read_log_window, live/run_files.hpp).
void serve_log(const std::filesystem::path& log_csv, const httplib::Request& req, httplib::Response& res);

}  // namespace pamctl::live::scope_detail
