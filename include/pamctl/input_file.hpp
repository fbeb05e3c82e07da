#pragma once
/// @file input_file.hpp
/// Reading user input files (scenarios, reference CSVs) within limits: only regular files are
/// opened (a FIFO, a device such as /dev/zero or a directory is refused at once, from its
/// status, without opening it, so nothing blocks), their size is checked before reading, and
/// lines are read with a bounded length.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <string>

namespace pamctl {

/// Throws InputError when `path` (symlinks followed) is missing ("PATH: cannot open WHAT: no such
/// file"), not a regular file ("PATH: WHAT must be a regular file, but this is a FIFO (named
/// pipe)") or larger than `max_bytes` ("PATH: WHAT larger than 16 MiB (N bytes)"). `what`
/// names the input ("scenario file", "reference CSV file"). Returns the size in bytes.
std::uintmax_t check_input_file(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes);

/// The whole content of a file, as it is: check_input_file, then read; InputError when it
/// cannot be opened ("PATH: cannot open WHAT"). For the files of a result that pamctl wrote (a
/// campaign's state and journal, a run's config.yaml), whose own readers judge the content.
std::string read_input_bytes(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes);

/// The whole text of a user input file: read_input_bytes, and InputError when it holds NUL bytes
/// ("PATH: not a text file").
std::string read_text_input(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes);

/// A user input file opened to be read in bounded pieces (read_line): check_input_file, then
/// open (binary); InputError when it cannot be opened ("PATH: cannot open WHAT").
std::ifstream open_input_file(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes);

enum class LineRead {
  Ok,      ///< `line` holds the next line (without its '\n')
  End,     ///< no more input
  TooLong  ///< the line has more than `max_chars` characters (`line` holds the first max_chars)
};

/// std::getline with a bound: never holds more than `max_chars` characters of one line.
LineRead read_line(std::istream& in, std::string& line, std::size_t max_chars);

}  // namespace pamctl
