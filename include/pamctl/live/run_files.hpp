#pragma once
/// @file run_files.hpp
/// What the offline scope (`pamctl scope RUN|log.csv`) reads besides the log's head: the run's
/// config.yaml and metrics.json (or aborted.json) beside the log, for the page's header and the
/// supervisor's safe-state reason, and a time window of the log at full resolution for a zoom.
///
/// Every read is bounded: the side files through check_input_file / read_text_input with a size
/// cap (a missing, oversized or malformed file leaves its fields unknown, it never fails the
/// scope); the log window through the log's bounded line reader (kScopeLogMaxLineChars a line),
/// at most `max_rows` rows and kScopeWindowMaxBytes bytes held.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "pamctl/live/scope.hpp"

namespace pamctl::live {

inline constexpr std::uintmax_t kScopeConfigMaxBytes = std::uintmax_t{1} << 20;   ///< config.yaml
inline constexpr std::uintmax_t kScopeMetricsMaxBytes = std::uintmax_t{4} << 20;  ///< metrics.json
inline constexpr std::size_t kScopeWindowMaxRows = 200000;                        ///< GET /log.csv?t0&t1
inline constexpr std::size_t kScopeWindowMaxBytes = std::size_t{64} << 20;        ///< ... its text

/// `meta` with what config.yaml (name, controller.type, simulation.period) and metrics.json or
/// aborted.json (scenario, controller, period_s, supervisor.fault and safe_state_time_s,
/// abort_reason, fdi.threshold: the residual panel's; else timing.json's fdi.threshold, where
/// `pamctl rt` writes it) beside `log_csv` say, where `meta` has nothing. Never throws for
/// those files.
ScopeMeta read_run_meta(const std::filesystem::path& log_csv, ScopeMeta meta);

/// The log's header line and its rows with t0 <= t <= t1, plus the row before t0 and the row
/// after t1, every k-th of them (the first and last kept) if there are more than `max_rows`
/// (k the smallest that fits); '\n'-terminated lines. Two passes over the file (the first
/// counts). Lines longer than kScopeLogMaxLineChars or not starting with a number end the read.
std::string read_log_window(const std::filesystem::path& log_csv, double t0, double t1, std::size_t max_rows);

}  // namespace pamctl::live
