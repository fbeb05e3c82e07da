#pragma once
/// @file plot_data.hpp
/// Data for gnuplot scripts carried in the script itself (a data block), thinned to what a
/// figure can show: a line plot of n samples is w pixel columns wide, and a line through each
/// column's first, last, lowest and highest point draws the same column as a line through all
/// of them. Gnuplot then parses a few thousand numbers instead of a whole log.csv per curve.

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace pamctl {

/// The rows of [0, n) that gnuplot's `every N` takes from a log.csv read with numeric columns
/// (its header line counts as line 0): r with (r + 1) % every == 0; every row for every <= 1.
std::vector<std::size_t> every_nth_row(std::size_t n, unsigned every);

/// Of a line's points (x[r], y[r]), r in `rows` (x non-decreasing along them), the ones that
/// draw it the same at `columns` equal columns of x between the first and the last point's x:
/// in each column its first, last, lowest and highest point, each once, in their order; every
/// point of a column that holds a non-finite x or y (gnuplot breaks the line there). The first
/// and last points and the line's least and greatest y are always kept. `columns` == 0 keeps
/// every row. Throws std::invalid_argument when a row is out of range of x or y.
std::vector<std::size_t> decimate_line(const std::vector<double>& x, const std::vector<double>& y,
                                       const std::vector<std::size_t>& rows, std::size_t columns);

/// A row index that stands for a blank line in a data block (gnuplot: the line breaks there).
inline constexpr std::size_t kDataBreak = std::numeric_limits<std::size_t>::max();

/// Of a path's points (x[r], y[r]), r in `rows`, those of the segments whose bounding box meets
/// the box [x0, x1] × [y0, y1] (both ends of each), with kDataBreak between runs of segments
/// that are not consecutive: what a plot clipped to that box draws of the path.
std::vector<std::size_t> clip_path(const std::vector<double>& x, const std::vector<double>& y,
                                   const std::vector<std::size_t>& rows, double x0, double x1, double y0, double y1);

/// A gnuplot data block: "$name << EOD", one line per row r of `rows` with columns[0][r],
/// columns[1][r], ... separated by a space (shortest text that reads back to the same double),
/// "NaN" for a non-finite value, a blank line for kDataBreak, then "EOD". Throws std::invalid_argument on a name that
/// is not an identifier or a row out of range.
std::string gnuplot_datablock(const std::string& name, const std::vector<const std::vector<double>*>& columns,
                              const std::vector<std::size_t>& rows);

}  // namespace pamctl
