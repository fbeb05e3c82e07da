#include "pamctl/report/markdown.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pamctl {

std::string markdown_text(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\r' || c == '\n') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else if (std::strchr("\\|*_`<", c) != nullptr ||
               (c == ']' && i + 1 < text.size() && (text[i + 1] == '(' || text[i + 1] == '[')) ||
               (c == '&' && i + 1 < text.size() &&
                (std::isalnum(static_cast<unsigned char>(text[i + 1])) || text[i + 1] == '#'))) {
      out += '\\';
      out += c;
    } else {
      out += c;
    }
  }
  return out;
}

std::string markdown_row(const std::vector<std::string>& cells) {
  std::string out = "|";
  for (const auto& c : cells) out += " " + markdown_text(c) + " |";
  return out + "\n";
}

std::string markdown_header(const std::vector<std::string>& header) {
  std::string rule = "|";
  for (std::size_t i = 0; i < header.size(); ++i) rule += "---|";
  return markdown_row(header) + rule + "\n";
}

std::string format_number(double v, int digits) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0) return "0";
  digits = digits < 1 ? 1 : digits > 17 ? 17 : digits;
  char b[64];
  // Round to `digits` significant digits first, so 999.7 becomes 1000 before the layout is chosen.
  std::snprintf(b, sizeof b, "%.*e", digits - 1, v);
  const double r = std::strtod(b, nullptr);
  const int mag = static_cast<int>(std::floor(std::log10(std::abs(r))));
  auto trim_zeros = [](std::string s) {  // "0.500" -> "0.5", "2.00" -> "2"
    if (s.find('.') != std::string::npos) {
      s.erase(s.find_last_not_of('0') + 1);
      if (s.back() == '.') s.pop_back();
    }
    return s;
  };
  if (mag >= -4 && mag < 6) {
    std::snprintf(b, sizeof b, "%.*f", std::max(0, digits - 1 - mag), r);
    return trim_zeros(b);
  }
  std::snprintf(b, sizeof b, "%.*e", digits - 1, r);
  const std::string s = b;
  const auto e = s.find('e');
  return trim_zeros(s.substr(0, e)) + "e" + std::to_string(std::atoi(s.c_str() + e + 1));
}

std::string format_share(double v, double floor) {
  if (v >= 0 && v < floor) return "< " + format_number(floor, 1);
  return format_number(v);
}

}  // namespace pamctl
