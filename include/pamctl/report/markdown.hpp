#pragma once
/// @file markdown.hpp
/// Writing the reports' markdown: literal text and table cells, numbers for people.

#include <string>
#include <vector>

namespace pamctl {

/// `text` as literal markdown, safe as a table cell: the punctuation that splits a row or starts
/// markup (`|`, `*`, `_`, backquote, `<`, backslash) is backslash-escaped and line breaks become
/// spaces, so it renders as written; `]` is escaped only before `(` or `[` (a link) and `&`
/// only before a letter, digit or `#` (an entity), so "[N m]" and "R & D" stay readable in a
/// terminal.
std::string markdown_text(const std::string& text);

/// One table row, `| a | b |`, every cell through markdown_text.
std::string markdown_row(const std::vector<std::string>& cells);

/// A table's header row and its delimiter row, for `header.size()` columns.
std::string markdown_header(const std::vector<std::string>& header);

/// A number for people: 3 significant digits, plain decimals from 1e-4 to below 1e6 ("1000",
/// "0.00123", "142"), else "1.5e-7" / "2.3e8" (no "+", no leading zeros); "0", "nan", "inf".
std::string format_number(double v, int digits = 3);

/// A non-negative share (a ratio such as the high-frequency ratio): "< 1e-6" below `floor`,
/// else format_number.
std::string format_share(double v, double floor = 1e-6);

}  // namespace pamctl
