#include "pamctl/input_file.hpp"

#include <fstream>
#include <sstream>
#include <system_error>

#include "pamctl/error.hpp"

namespace pamctl {

namespace {
std::string kind(std::filesystem::file_type t) {
  using std::filesystem::file_type;
  switch (t) {
    case file_type::directory:
      return "a directory";
    case file_type::fifo:
      return "a FIFO (named pipe)";
    case file_type::character:
      return "a character device (like /dev/zero)";
    case file_type::block:
      return "a block device";
    case file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

std::string mib(std::uintmax_t bytes) {
  return bytes % (1u << 20) == 0 ? std::to_string(bytes >> 20) + " MiB" : std::to_string(bytes) + " bytes";
}
}  // namespace

std::uintmax_t check_input_file(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes) {
  // From the status, before opening: opening a FIFO blocks until a writer comes. (A file swapped
  // for a FIFO between this check and the open is not guarded against.)
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found)
    throw InputError(path.string() + ": cannot open " + what + ": no such file");
  if (ec) throw InputError(path.string() + ": cannot open " + what + ": " + ec.message());
  if (st.type() != std::filesystem::file_type::regular)
    throw InputError(path.string() + ": " + what + " must be a regular file, but this is " + kind(st.type()));
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path.string() + ": cannot open " + what + ": " + ec.message());
  if (size > max_bytes)
    throw InputError(path.string() + ": " + what + " larger than " + mib(max_bytes) + " (" + std::to_string(size) +
                     " bytes)");
  return size;
}

LineRead read_line(std::istream& in, std::string& line, std::size_t max_chars) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  if (!sb || !in) return LineRead::End;
  bool any = false;
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return any ? LineRead::Ok : LineRead::End;
    }
    any = true;
    if (c == '\n') return LineRead::Ok;
    if (line.size() == max_chars) return LineRead::TooLong;
    line.push_back(static_cast<char>(c));
  }
}

std::ifstream open_input_file(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes) {
  check_input_file(path, what, max_bytes);  // a FIFO, /dev/zero, a directory: refused unopened
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open " + what);
  return in;
}

std::string read_input_bytes(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes) {
  std::ifstream in = open_input_file(path, what, max_bytes);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string read_text_input(const std::filesystem::path& path, const std::string& what, std::uintmax_t max_bytes) {
  std::string text = read_input_bytes(path, what, max_bytes);
  if (text.find('\0') != std::string::npos) throw InputError(path.string() + ": not a text file (contains NUL bytes)");
  return text;
}

}  // namespace pamctl
