#include "pamctl/study/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "pamctl/interrupt.hpp"

namespace pamctl {

namespace {
std::string seconds(double s) {
  char b[32];
  if (s < 60)
    std::snprintf(b, sizeof b, "%.1f s", s);
  else
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s / 60), static_cast<int>(std::fmod(s, 60.0)));
  return b;
}
std::string amount(double v) {
  char b[32];
  std::snprintf(b, sizeof b, v == std::floor(v) && v < 1e9 ? "%.0f" : "%.1f", v);
  return b;
}
}  // namespace

Progress::Progress(std::FILE* out, bool terminal, bool quiet) : out_(out), terminal_(terminal), quiet_(quiet) {}

Progress Progress::for_stderr(bool quiet) { return Progress(stderr, ::isatty(STDERR_FILENO) == 1, quiet); }

Progress::~Progress() {
  if (open_ && terminal_ && printed_ && !quiet_) std::fputc('\n', out_);
}

void Progress::begin(const std::string& task, double total, const std::string& unit) {
  std::lock_guard lk(mu_);
  if (open_ && terminal_ && printed_ && !quiet_) std::fputc('\n', out_);
  task_ = task;
  unit_ = unit;
  item_.clear();
  total_ = total;
  done_ = 0;
  open_ = true;
  printed_ = false;
  t0_ = last_ = std::chrono::steady_clock::now();
}

void Progress::advance(const std::string& item) {
  std::lock_guard lk(mu_);
  done_ += 1;
  item_ = item;
  print(false);
}

void Progress::set(double done) {
  std::lock_guard lk(mu_);
  done_ = done;
  print(false);
}

void Progress::end(bool complete) {
  std::lock_guard lk(mu_);
  if (!open_) return;
  // At an interrupt the phase did not complete, whatever the caller says: the line shows the
  // count reached (a campaign stopped after 33 of 180 runs says 33 / 180).
  interrupted_ = interrupt_requested();
  if (complete && !interrupted_) done_ = total_;
  print(true);
  interrupted_ = false;
  if (terminal_ && !quiet_) std::fputc('\n', out_);
  std::fflush(out_);
  open_ = false;
}

void Progress::print(bool final_line) {
  if (quiet_ || !open_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  // Plain lines: the first, then at most one a second, and the last; a terminal: 10 a second.
  if (!final_line && printed_ && since < (terminal_ ? 0.1 : 1.0)) return;
  last_ = now;
  printed_ = true;
  const double el = std::chrono::duration<double>(now - t0_).count();
  std::string line =
      task_ + ": " + amount(done_) + " / " + amount(total_) + " " + unit_ + ", " + seconds(el) + " elapsed";
  if (!final_line && done_ > 0 && done_ < total_) line += ", ETA " + seconds(el * (total_ - done_) / done_);
  if (!item_.empty() && !final_line) line += " (" + item_ + ")";
  if (final_line && interrupted_) line += ", interrupted";
  if (terminal_) {  // a bar in front: 24 cells
    const double f = total_ > 0 ? std::clamp(done_ / total_, 0.0, 1.0) : 0.0;
    const auto full = static_cast<std::size_t>(f * 24.0);
    line = "[" + std::string(full, '#') + std::string(24 - full, '.') + "] " + line;
    std::fprintf(out_, "\r\033[K%s", line.c_str());
  } else
    std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
}

}  // namespace pamctl
