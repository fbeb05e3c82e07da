#include "pamctl/loop/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace pamctl {

namespace {
std::size_t samples(double time, double period) { return static_cast<std::size_t>(std::ceil(time / period)); }
}  // namespace

Supervisor::Supervisor(const SupervisorConfig& c, double period, std::vector<double> neutral, double encoder_resolution,
                       double noise_std)
    : c_(c),
      neutral_(std::move(neutral)),
      jump_limit_(c.max_velocity * period + 2.0 * encoder_resolution + 6.0 * noise_std),
      stale_motion_(std::max(4.0 * encoder_resolution, c.stale_motion)),
      err_samples_(0),
      stale_samples_(0),
      sat_samples_(0) {
  if (!(period > 0.0)) throw std::invalid_argument("Supervisor: period must be > 0");
  err_samples_ = samples(c.tracking_time, period);
  stale_samples_ = samples(c.stale_time, period);
  sat_samples_ = samples(c.saturation_time, period);
  const std::size_t n = neutral_.size();
  last_read_.assign(n, 0.0);
  qd_at_change_.assign(n, 0.0);
  u_at_change_.assign(n, 0.0);
  unchanged_.assign(n, 0);
  sat_run_.assign(n, 0);
  err_run_.assign(n, 0);
  held_q_.assign(n, 0.0);
  held_dq_.assign(n, 0.0);
  gap_.assign(n, 0);
  span_.assign(n, 1);
}

void Supervisor::reset(const Measurement& m, const ReferenceSample& r) noexcept {
  first_sample_ = true;
  safe_ = fault_now_ = saturated_ = false;
  safe_time_ = 0.0;
  first_.reset();
  saturated_samples_ = frozen_samples_ = 0;
  for (std::size_t i = 0; i < neutral_.size(); ++i) {
    last_read_[i] = m.q[idx(i)];
    qd_at_change_[i] = r.q[idx(i)];
    u_at_change_[i] = neutral_[i];
  }
  std::fill(unchanged_.begin(), unchanged_.end(), 0);
  std::fill(sat_run_.begin(), sat_run_.end(), 0);
  std::fill(err_run_.begin(), err_run_.end(), 0);
  held_samples_ = 0;
  for (std::size_t i = 0; i < neutral_.size(); ++i) {
    held_q_[i] = m.q[idx(i)];
    held_dq_[i] = m.dq[idx(i)];
  }
  std::fill(gap_.begin(), gap_.end(), 0);
  std::fill(span_.begin(), span_.end(), 1);
  held_p_ = m.p;  // (the run's start: the pressure count is known from here)
}

void Supervisor::hold_missing(Measurement& y) noexcept {
  if (c_.hold_missing == 0 || !c_.enabled || safe_) return;
  for (std::size_t i = 0; i < neutral_.size(); ++i) {
    double &q = y.q[idx(i)], &dq = y.dq[idx(i)];
    if (std::isfinite(q) && std::isfinite(dq)) {
      held_q_[i] = q;
      held_dq_[i] = dq;
      span_[i] = gap_[i] + 1;  // the arm moved over the held samples too
      gap_[i] = 0;
    } else if (gap_[i] < c_.hold_missing && std::isfinite(held_q_[i]) && std::isfinite(held_dq_[i])) {
      q = held_q_[i];
      dq = held_dq_[i];
      ++gap_[i];
      ++held_samples_;
      span_[i] = 1;
    }
  }
  // Pressures come in the same reading: held while every joint reading is (held or real).
  if (y.p.size() != held_p_.size()) return;
  bool joints_ok = true;
  for (std::size_t i = 0; i < neutral_.size(); ++i) joints_ok = joints_ok && std::isfinite(y.q[idx(i)]);
  for (Eigen::Index i = 0; i < y.p.size(); ++i) {
    if (std::isfinite(y.p[i]))
      held_p_[i] = y.p[i];
    else if (joints_ok)
      y.p[i] = held_p_[i];
  }
}

void Supervisor::enter_fault(SupervisorCheck check, std::size_t joint, double t, double value, double value2) noexcept {
  if (!first_) first_ = SupervisorEvent{check, joint, t, value, value2};
  if (c_.safe_state && !safe_) {
    safe_ = true;
    safe_time_ = t;
  }
}

void Supervisor::check_measurement(double t, const Measurement& y, const ReferenceSample& r,
                                   Eigen::Ref<const Eigen::VectorXd> u_applied) noexcept {
  fault_now_ = saturated_ = false;
  const bool first = first_sample_;
  first_sample_ = false;
  if (!c_.enabled || safe_) return;
  for (std::size_t i = 0; i < neutral_.size() && !safe_; ++i) {
    const double q = y.q[idx(i)], dq = y.dq[idx(i)], qd = r.q[idx(i)], u = u_applied[idx(i)];
    if (!std::isfinite(q) || !std::isfinite(dq)) {  // sensor dropout
      enter_fault(SupervisorCheck::NotFinite, i, t);
      fault_now_ = true;
      continue;
    }
    if (!first && std::abs(q - last_read_[i]) > jump_limit_ * static_cast<double>(span_[i])) {
      enter_fault(SupervisorCheck::Jump, i, t, std::abs(q - last_read_[i]));
      fault_now_ = true;
    }
    // Stale: the reading has not changed for stale_time although the reference moved and
    // the controller answered with a clearly different command (a blocked arm whose
    // controller gives up looks the same and is reported by the tracking metrics instead).
    if (q != last_read_[i]) {
      unchanged_[i] = 0;
      qd_at_change_[i] = qd;
      u_at_change_[i] = u;
    } else if (++unchanged_[i] >= stale_samples_ && std::abs(qd - qd_at_change_[i]) > stale_motion_ &&
               std::abs(u - u_at_change_[i]) > c_.stale_command) {
      enter_fault(SupervisorCheck::Stale, i, t, std::abs(qd - qd_at_change_[i]), std::abs(u - u_at_change_[i]));
      fault_now_ = true;
    }
    // Deviation watchdog: the measured tracking error stays beyond tracking_limit.
    if (c_.tracking_limit > 0.0 && std::abs(q - qd) > c_.tracking_limit) {
      if (++err_run_[i] >= err_samples_) {
        enter_fault(SupervisorCheck::Tracking, i, t);
        fault_now_ = true;
      }
    } else {
      err_run_[i] = 0;
    }
    last_read_[i] = q;
  }
}

void Supervisor::enter_diagnosis(double t, std::size_t joint, const char* detail) noexcept {
  if (!c_.enabled || safe_) return;
  const bool first = !first_;
  enter_fault(SupervisorCheck::Diagnosis, joint, t);
  fault_now_ = true;
  if (first) std::snprintf(first_->detail.data(), first_->detail.size(), "%s", detail);
}

bool Supervisor::check_saturation(double t, std::span<const std::uint8_t> saturated) noexcept {
  const bool was_safe = safe_;
  for (std::size_t i = 0; i < saturated.size() && !safe_; ++i) {
    if (saturated[i]) {
      saturated_ = true;
      ++sat_run_[i];
    } else {
      sat_run_[i] = 0;
    }
    if (c_.enabled && sat_samples_ > 0 && sat_run_[i] >= sat_samples_) enter_fault(SupervisorCheck::Saturation, i, t);
  }
  return safe_ != was_safe;
}

bool Supervisor::end_sample() noexcept {
  if (saturated_) ++saturated_samples_;
  const bool frozen = safe_ || fault_now_ || (c_.freeze_on_saturation && saturated_);
  if (frozen) ++frozen_samples_;
  return frozen;
}

std::size_t Supervisor::describe(const SupervisorEvent& e, char* buf, std::size_t size) const noexcept {
  const std::size_t j = e.joint + 1;
  int n = 0;
  switch (e.check) {  // %f is std::to_string's format
    case SupervisorCheck::NotFinite:
      n = std::snprintf(buf, size, "implausible measurement: joint %zu reading is not finite (sensor dropout)", j);
      break;
    case SupervisorCheck::Jump:
      n = std::snprintf(buf, size,
                        "implausible measurement: joint %zu reading jumped by %f rad in one period (limit %f rad/s)", j,
                        e.value, c_.max_velocity);
      break;
    case SupervisorCheck::Stale:
      n = std::snprintf(buf, size,
                        "stale measurement: joint %zu reading unchanged for %f s while the reference moved %f rad and "
                        "the command changed by %f",
                        j, c_.stale_time, e.value, e.value2);
      break;
    case SupervisorCheck::Tracking:
      n = std::snprintf(buf, size, "tracking watchdog: joint %zu |e| > %f rad for %f s", j, c_.tracking_limit,
                        c_.tracking_time);
      break;
    case SupervisorCheck::Saturation:
      n = std::snprintf(buf, size, "persistent saturation: joint %zu command saturated for %f s", j,
                        c_.saturation_time);
      break;
    case SupervisorCheck::Diagnosis:
      n = std::snprintf(buf, size, "fault diagnosis: %s", e.detail.data());
      break;
  }
  const std::size_t used = n < 0 ? 0 : std::min(static_cast<std::size_t>(n), size > 0 ? size - 1 : 0);
  // The time through its own buffer (a run's t has at most 8 digits before the point), copied as
  // far as it fits: GCC's truncation check cannot follow `used` when describe() is inlined.
  char tail[48];
  const int m = std::snprintf(tail, sizeof tail, " at t = %.4f s", e.t);
  const std::size_t len = m < 0 ? 0 : std::min(static_cast<std::size_t>(m), sizeof tail - 1);
  if (size > used) {
    const std::size_t fits = std::min(len, size - used - 1);
    std::memcpy(buf + used, tail, fits);
    buf[used + fits] = '\0';
  }
  return used + len;
}

std::string Supervisor::describe(const SupervisorEvent& e) const {
  char buf[512];
  const std::size_t n = describe(e, buf, sizeof buf);
  return std::string(buf, std::min(n, sizeof buf - 1));
}

}  // namespace pamctl
