/// @file feed.cpp
/// The live scope's feeds (include/pamctl/live/feed.hpp).

#include "pamctl/live/feed.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>

namespace pamctl::live {

void LatencyHistogram::add(double seconds) noexcept {
  const double us = std::max(0.0, seconds * 1e6);
  const auto bin = static_cast<std::size_t>(std::min(us, static_cast<double>(bins_.size() - 1)));
  ++bins_[bin];
  ++count_;
  max_us_ = std::max(max_us_, us);
}

double LatencyHistogram::quantile_us(double q) const noexcept {
  if (count_ == 0) return kNaN;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min(static_cast<double>(b + 1), max_us_);
  }
  return max_us_;
}

namespace {
timespec add_seconds(timespec t, double s) noexcept {
  const auto ns = static_cast<std::int64_t>(std::llround(s * 1e9));
  std::int64_t total = static_cast<std::int64_t>(t.tv_nsec) + ns % 1000000000;
  t.tv_sec += static_cast<time_t>(ns / 1000000000 + total / 1000000000);
  t.tv_nsec = static_cast<long>(total % 1000000000);
  return t;
}
double seconds_between(const timespec& a, const timespec& b) noexcept {  // b − a
  return static_cast<double>(b.tv_sec - a.tv_sec) + 1e-9 * static_cast<double>(b.tv_nsec - a.tv_nsec);
}
}  // namespace

void ScopeStatus::end_cycle(const Supervisor& supervisor, std::uint64_t overruns) noexcept {
  if (scope_ == nullptr) return;
  if (!safe_sent_ && supervisor.safe()) {
    safe_sent_ = true;
    if (const auto& f = supervisor.first_fault()) (void)supervisor.describe(*f, reason_, sizeof reason_);
    scope_->publish_safe_state(supervisor.safe_time(), reason_[0] ? reason_ : "safe state");
  }
  if (++cycles_ % 100 == 0) scope_->publish_timing(latency_.quantile_us(0.99), latency_.max_us(), overruns);
}

void SimFeed::on_sample(double t, const double* row, const Supervisor& supervisor) {
  if (pace_ > 0) {
    if (!started_) {
      clock_gettime(CLOCK_MONOTONIC, &t0_);
      started_ = true;
    } else {
      const timespec target = add_seconds(t0_, t / pace_);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &target, nullptr) == EINTR) {
      }
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double late = std::max(0.0, seconds_between(target, now));
      status_.add_latency(late);
      if (late > period_ / pace_) ++overruns_;
    }
  }
  if (scope_) scope_->publish(row);
  status_.end_cycle(supervisor, overruns_);
}

}  // namespace pamctl::live
