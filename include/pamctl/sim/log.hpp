#pragma once
/// @file log.hpp
/// A table of named signals sampled once per control period. One list of names drives the
/// CSV header, metric lookups and plot labels.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace pamctl {

class SignalLog {
 public:
  SignalLog() = default;
  explicit SignalLog(std::vector<std::string> names);
  void reserve(std::size_t rows) { data_.reserve(rows * names_.size()); }
  /// Appends one row (row.size() == names().size()).
  void append(std::span<const double> row);
  [[nodiscard]] const std::vector<std::string>& names() const noexcept { return names_; }
  [[nodiscard]] std::size_t rows() const noexcept { return names_.empty() ? 0 : data_.size() / names_.size(); }
  [[nodiscard]] std::size_t cols() const noexcept { return names_.size(); }
  [[nodiscard]] double at(std::size_t row, std::size_t col) const noexcept { return data_[row * names_.size() + col]; }
  /// Column index by name; throws std::out_of_range naming the signal and the known ones.
  [[nodiscard]] std::size_t index(const std::string& name) const;
  [[nodiscard]] bool has(const std::string& name) const noexcept;
  [[nodiscard]] std::vector<double> column(const std::string& name) const;
  /// Writes a CSV with a header line; values with 17 significant digits (round-trip exact).
  void write_csv(const std::filesystem::path& file) const;
  /// The CSV text of write_csv, piece by piece (a writer that streams rows): the header line,
  /// and one row (shortest round-trip text, std::to_chars), each ending in a newline.
  static void append_csv_header(std::string& out, const std::vector<std::string>& names);
  static void append_csv_row(std::string& out, std::span<const double> row);
  /// Reads a CSV written by write_csv (throws InputError naming file and line).
  static SignalLog read_csv(const std::filesystem::path& file);

 private:
  std::vector<std::string> names_;
  std::vector<double> data_;
};

}  // namespace pamctl
