/// @file history.cpp
/// What the scope's page can read again (history.hpp).

#include "history.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "pamctl/live/run_files.hpp"

namespace pamctl::live::scope_detail {

History::History(std::size_t rows, std::size_t width) : width_(width), rows_(std::max<std::size_t>(rows, 1)) {
  data_.resize(rows_ * width_);
}

void History::append(const double* rows, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::copy_n(rows + i * width_, width_, &data_[((start_ + count_) % rows_) * width_]);
    if (count_ < rows_)
      ++count_;
    else
      start_ = (start_ + 1) % rows_;
  }
}

std::vector<double> History::copy() const {
  std::vector<double> out(count_ * width_);
  for (std::size_t i = 0; i < count_; ++i)
    std::copy_n(&data_[((start_ + i) % rows_) * width_], width_, &out[i * width_]);
  return out;
}

namespace {

/// A zoom: the window t0 <= t <= t1 of the log, read again at full resolution.
void serve_window(const std::filesystem::path& log_csv, const httplib::Request& req, httplib::Response& res) {
  const auto num = [&](const char* k, double dflt) {
    if (!req.has_param(k)) return dflt;
    const std::string v = req.get_param_value(k);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    return end != v.c_str() && *end == '\0' && !std::isnan(x) ? x : dflt;
  };
  const double t0 = num("t0", -std::numeric_limits<double>::infinity());
  const double t1 = num("t1", std::numeric_limits<double>::infinity());
  const double n = num("max", static_cast<double>(kScopeWindowMaxRows));
  const auto max_rows = static_cast<std::size_t>(std::clamp(n, 2.0, static_cast<double>(kScopeWindowMaxRows)));
  res.set_header("Cache-Control", "no-cache");
  // Through a content provider, as the whole log: cpp-httplib compresses a set_content()
  // body for a browser (gzip, br), and large compressed bodies stalled here.
  auto body = std::make_shared<const std::string>(read_log_window(log_csv, t0, t1, max_rows));
  res.set_content_provider(body->size(), "text/csv",
                           [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             return sink.write(body->data() + offset, std::min(length, body->size() - offset));
                           });
}

}  // namespace

void serve_log(const std::filesystem::path& log_csv, const httplib::Request& req, httplib::Response& res) {
  // Still a regular file (not swapped for a FIFO since the start: opening one would block).
  std::error_code ec;
  if (!std::filesystem::is_regular_file(log_csv, ec)) {
    res.status = 404;
    return;
  }
  if (req.has_param("t0") || req.has_param("t1")) {  // a zoom: the window, read again at full resolution
    serve_window(log_csv, req, res);
    return;
  }
  auto in = std::make_shared<std::ifstream>(log_csv, std::ios::binary);
  const auto size = std::filesystem::file_size(log_csv, ec);
  if (!*in || ec) {
    res.status = 404;
    return;
  }
  res.set_header("Cache-Control", "no-cache");
  res.set_content_provider(size, "text/csv", [in](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
    std::vector<char> buf(std::min<std::size_t>(length, 1 << 16));
    in->seekg(static_cast<std::streamoff>(offset));
    in->read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = static_cast<std::size_t>(in->gcount());
    return got > 0 && sink.write(buf.data(), got);
  });
}

}  // namespace pamctl::live::scope_detail
