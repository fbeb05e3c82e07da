#pragma once
/// @file log_reader.hpp
/// What the offline scope (`pamctl scope RUN|log.csv`, docs/live.md) reads of a finished run's
/// log.csv before serving it: the header's column names and the first data row, within limits.
///
/// The rest of the file is never parsed here: the server streams it to the page (GET /log.csv)
/// in 64 KiB pieces, so a log may be as long as a run makes it (an hour of `pamctl rt` at 1 kHz
/// with log_every 1 is several GB) and has no size cap. What is bounded is what is held:
///   * the file must be a regular file, checked from its status before it is opened (a FIFO,
///     /dev/zero or a directory is refused at once: nothing blocks, nothing is read);
///   * a line is read up to kScopeLogMaxLineChars characters, never further;
///   * the header has at most kScopeLogMaxColumns names, counted before any is stored.
/// The header is pamctl's: "t" first, then non-empty names of printable characters. The first
/// data row, if any, has as many fields as the header, each a number (std::to_chars' text:
/// "nan" and "inf" allowed, as pamctl writes them), its time finite. Every problem is an
/// InputError naming the file, the line and, for a field, the column ("log.csv:2: column 'q1'
/// (column 2): 'abc' is not a number").

#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

namespace pamctl::live {

/// pamctl's logs have tens of columns (a 12-link arm with every optional group a few hundred)
/// and at most 24 characters per value.
inline constexpr std::size_t kScopeLogMaxColumns = 4096;
inline constexpr std::size_t kScopeLogMaxLineChars = std::size_t{1} << 20;  ///< 1 MiB

/// The column names of the log read from `in`; `source` names it in messages.
std::vector<std::string> read_log_signals(std::istream& in, const std::string& source);
/// The same from a file (not opened unless it is a regular file).
std::vector<std::string> read_log_signals(const std::filesystem::path& csv);

}  // namespace pamctl::live
