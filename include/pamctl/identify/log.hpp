#pragma once
/// @file log.hpp
/// Logged runs for identification (docs/identification.md "Log files"): a CSV with a header
/// line, its columns mapped by name to time, valve volts u_j, joint angles q_j and, optionally,
/// the muscle pressures p_ag,j / p_an,j by a small YAML column map (`pamctl identify --columns`).
///
/// The default map reads pamctl's own log.csv of a pam-rig run: time `t`, volts `u{j}`, angles
/// `q{j}` and the pressures `plant.P_ag{j}` / `plant.P_an{j}` (absolute Pa) when the log has
/// them. "{j}" in a name is the joint number 1..n; n is the number of `u{j}` columns found
/// (or the length of an explicit list).
///
/// Every problem is an InputError naming the file, the line and the column: a missing column,
/// a row with too few or too many fields, a field that is not a number, NaN or ±inf in a mapped
/// column, time that does not increase strictly. Unmapped columns are not parsed.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pamctl::identify {

/// Which column holds what. Each entry is a list of names, one per joint, or a single pattern
/// with "{j}".
struct ColumnMap {
  std::string time = "t";
  std::vector<std::string> u{"u{j}"};
  std::vector<std::string> q{"q{j}"};
  std::vector<std::string> p_ag{"plant.P_ag{j}"};
  std::vector<std::string> p_an{"plant.P_an{j}"};
  /// The pressures are optional: true (the default map) uses them when every column is present;
  /// false (a map that names them) requires them.
  bool pressures_optional = true;
  bool use_pressures = true;    ///< false: ignore pressure columns (use_pressures: false)
  double time_scale = 1.0;      ///< multiplies the time column to give seconds (time_unit: s | ms)
  double angle_scale = 1.0;     ///< multiplies angles to give rad (angle_unit: rad | deg)
  double pressure_scale = 1.0;  ///< multiplies pressures to give Pa (pressure_unit: Pa | kPa | bar)
  bool pressure_gauge = false;  ///< pressures are gauge (pressure_reference: gauge | absolute)
};

/// Parses a column map (YAML text; `source` names it in messages). Keys: time, u, q, p_ag, p_an
/// (a name with {j} or a list of names), pressures_optional, use_pressures, time_unit, angle_unit, pressure_unit,
/// pressure_reference. Throws InputError naming the file, line and key.
ColumnMap parse_column_map(const std::string& yaml_text, const std::string& source);
/// Reads a column-map file (a regular file of at most 1 MiB).
ColumnMap read_column_map(const std::string& path);

/// The reader's limits (docs/identification.md "Log files"), each checked before what it bounds
/// is read or stored: a log file is a regular file (a FIFO or /dev/zero is refused unopened) of
/// at most kMaxLogBytes, read line by line (never more than one line of at most
/// kMaxLogLineChars held), a line splits into at most kMaxLogColumns fields (counted before any
/// is stored) and at most kMaxLogRows data rows are kept.
inline constexpr std::uintmax_t kMaxLogBytes = std::uintmax_t{4} << 30;  ///< 4 GiB
inline constexpr std::size_t kMaxLogLineChars = std::size_t{1} << 20;    ///< 1 MiB
inline constexpr std::size_t kMaxLogColumns = 4096;
inline constexpr std::size_t kMaxLogRows = 4'000'000;  ///< over an hour at 1 kHz

/// One logged run, in SI units, pressures absolute [Pa].
struct RunLog {
  std::string source;                         ///< the file
  std::size_t n = 0;                          ///< joints
  std::vector<double> t;                      ///< [s], strictly increasing
  std::vector<std::vector<double>> u;         ///< u[j][k] [V]
  std::vector<std::vector<double>> q;         ///< q[j][k] [rad]
  std::vector<std::vector<double>> pag, pan;  ///< empty when not logged [Pa absolute]
  std::vector<std::size_t> line;              ///< line number of row k in the file (messages)
  [[nodiscard]] bool has_pressures() const noexcept { return !pag.empty(); }
  [[nodiscard]] std::size_t rows() const noexcept { return t.size(); }
};

/// Parses CSV text with map `m`; `atmospheric` turns gauge pressures into absolute ones.
/// Needs at least 2 rows. Throws InputError ("FILE:LINE: column 'q1' (column 3): ..."); the same
/// limits as read_run_log but the file size.
RunLog parse_run_log(std::string_view csv_text, const ColumnMap& m, const std::string& source,
                     double atmospheric = 101325.0);
/// Reads a log file, streamed within the limits above.
RunLog read_run_log(const std::string& path, const ColumnMap& m, double atmospheric = 101325.0);

}  // namespace pamctl::identify
