#include "pamctl/fdi/diagnoser.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "pamctl/model/pam.hpp"
#include "pamctl/model/plant.hpp"

namespace pamctl::fdi {

struct FaultDiagnoser::Tests {
  std::vector<Cusum> enc, ag, an, tau;
  std::vector<double> z_enc, z_ag, z_an, z_tau;
  double peak_enc = 0.0, peak_ch = 0.0, peak_tau = 0.0;
  Tests(std::size_t n, const FdiConfig& c)
      : enc(n, Cusum(c.encoder)),
        ag(n, Cusum(c.chamber)),
        an(n, Cusum(c.chamber)),
        tau(n, Cusum(c.torque)),
        z_enc(n, 0.0),
        z_ag(n, 0.0),
        z_an(n, 0.0),
        z_tau(n, 0.0) {}
  void reset() {
    for (auto* v : {&enc, &ag, &an, &tau})
      for (auto& t : *v) t.reset();
    for (auto* v : {&z_enc, &z_ag, &z_an, &z_tau}) std::fill(v->begin(), v->end(), 0.0);
    peak_enc = peak_ch = peak_tau = 0.0;
  }
};

namespace {

void check(const FdiConfig& c) {
  const auto cusum_ok = [](const CusumParams& p) { return p.drift >= 0.0 && p.threshold > 0.0; };
  if (!(c.warmup >= 0.0) || !(c.isolation_window >= 0.0) || !(c.isolation_window_max >= c.isolation_window) ||
      !(c.isolation_margin >= 0.0) || !(c.pressure_sigma >= 0.0) || !(c.pressure_floor > 0.0) ||
      !(c.angle_sigma >= 0.0) || !(c.angle_floor > 0.0) || !(c.torque_sigma > 0.0) || !(c.torque_relative >= 0.0) ||
      !cusum_ok(c.encoder) || !cusum_ok(c.chamber) || !cusum_ok(c.torque))
    throw std::invalid_argument("FaultDiagnoser: settings out of range");
}

const RigidArm& arm_of(const Plant& plant) {
  if (const auto* rig = dynamic_cast<const PamArmPlant*>(&plant)) return rig->arm();
  if (const auto* a = dynamic_cast<const RigidArmPlant*>(&plant)) return a->arm();
  throw std::invalid_argument("FaultDiagnoser: no model of this plant (a PAM rig or a rigid arm)");
}

}  // namespace

std::vector<std::string> FaultDiagnoser::signal_names(std::size_t n, bool pressures) {
  std::vector<std::string> out;
  const auto add = [&](const char* what) {
    for (std::size_t j = 1; j <= n; ++j) out.push_back(std::string("fdi.") + what + std::to_string(j));
  };
  add("r_tau");
  add("nu_q");
  if (pressures) {
    add("nu_ag");
    add("nu_an");
  }
  add("g_q");
  if (pressures) {
    add("g_ag");
    add("g_an");
  }
  add("g_tau");
  out.emplace_back("fdi.alarm");
  out.emplace_back("fdi.joint");
  return out;
}

FaultDiagnoser::FaultDiagnoser(const Plant& plant, const FdiConfig& c, const FdiSensing& sensors, double period)
    : c_(c), n_(plant.dof()), names_(0), pressures_(sensors.pressures && plant.pressure_count() > 0), period_(period) {
  check(c);
  if (!(period > 0.0)) throw std::invalid_argument("FaultDiagnoser: period must be > 0");
  names_ = signal_names(n_, pressures_).size();
  if (const auto* rig = dynamic_cast<const PamArmPlant*>(&plant)) {
    chambers_ = std::make_unique<ChamberResidual>(rig->config(), c.chamber_gain);
    rig_ = &chambers_->model();
  }
  motion_ = std::make_unique<MotionResidual>(rig_ ? rig_->arm() : arm_of(plant), c.motion);
  tests_ = std::make_unique<Tests>(n_, c);
  const double lsb = sensors.angle_resolution, noise = sensors.angle_noise;
  sigma_q_ = c.angle_sigma > 0.0 ? c.angle_sigma : std::max(c.angle_floor, std::sqrt(lsb * lsb / 12.0 + noise * noise));
  frozen_speed_ = c.frozen_speed > 0.0
                      ? c.frozen_speed
                      : 6.0 * sigma_q_ * std::sqrt(2.0) / (static_cast<double>(kFrozenWindow) * period);
  // A healthy encoder whose noise dithers it across counts repeats a reading with probability
  // at most p = erf(lsb / (2√2 σ)) per sample (the true angle mid-count): after ln 10⁻⁶ / ln p
  // samples unchanged it has stopped measuring, however slowly the arm moved.
  if (lsb > 0.0 && noise > 0.0) {
    const double p = std::erf(lsb / (2.0 * std::sqrt(2.0) * noise));
    frozen_dither_ = p < 1.0 ? std::ceil(std::log(1e-6) / std::log(p)) : 0.0;
  }
  sigma_q_ *= motion_->sigma_factor();
  sigma_p_ = (c.pressure_sigma > 0.0 ? c.pressure_sigma : std::max(c.pressure_floor, sensors.pressure_noise)) *
             (chambers_ ? chambers_->sigma_factor() : 1.0);
  xs_.assign(rig_ ? rig_->state_size() : 0, 0.0);
  q_.assign(n_, 0.0);
  tau_scale_.assign(n_, 0.0);
  u_.assign(n_, 0.0);
  p_.assign(2 * n_, 0.0);
  tau_hat_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_));
  delay_ = sensors.delay > 0 ? static_cast<std::size_t>(sensors.delay) : 0;
  sent_.assign((delay_ + 1) * n_, std::numeric_limits<double>::quiet_NaN());
  u_old_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_));
  sig_.assign(n_, JointSignature{});
  frozen_.assign(n_, Frozen{});
  readings_.assign(n_ * kFrozenWindow, 0.0);
}

FaultDiagnoser::~FaultDiagnoser() = default;

void FaultDiagnoser::reset(const Measurement& m) noexcept {
  for (std::size_t j = 0; j < n_; ++j) q_[j] = m.q[idx(j)];
  if (chambers_) {
    const bool have = pressures_ && m.p.size() == static_cast<Eigen::Index>(2 * n_);
    for (std::size_t c = 0; c < 2 * n_; ++c)
      p_[c] = have ? m.p[static_cast<Eigen::Index>(c)] : std::numeric_limits<double>::quiet_NaN();
    chambers_->reset(q_, p_);
    chambers_->set_hypotheses(false);
  }
  motion_->reset(m.q, m.dq);
  tests_->reset();
  std::fill(sig_.begin(), sig_.end(), JointSignature{});
  for (std::size_t j = 0; j < n_; ++j) {
    frozen_[j] = Frozen{m.q[idx(j)], 0.0, 0};
    std::fill_n(readings_.begin() + static_cast<std::ptrdiff_t>(j * kFrozenWindow), kFrozenWindow, m.q[idx(j)]);
  }
  ring_ = 0;
  tau_hat_.setZero();
  std::fill(sent_.begin(), sent_.end(), std::numeric_limits<double>::quiet_NaN());
  head_ = 0;
  started_ = false;
  first_alarm_ = first_ever_ = -1.0;
  decided_ = {};
  detail_[0] = '\0';
}

// τ̂: the nominal muscles at the measured (or estimated) pressures minus the nominal friction;
// a torque-driven arm: the torque applied over the last period.
void FaultDiagnoser::torque_estimate(const Measurement& y, CVecRef u) noexcept {
  if (!rig_) {
    tau_hat_ = u;
    return;
  }
  std::fill(xs_.begin(), xs_.end(), 0.0);
  for (std::size_t j = 0; j < n_; ++j) {
    xs_[j] = y.q[idx(j)];
    xs_[n_ + j] = y.dq[idx(j)];
    const std::size_t o = rig_->offset(j);
    xs_[o] = pressures_ ? y.p[idx(2 * j)] : chambers_->estimate(2 * j);
    xs_[o + 1] = pressures_ ? y.p[idx(2 * j + 1)] : chambers_->estimate(2 * j + 1);
  }
  for (std::size_t j = 0; j < n_; ++j)
    tau_hat_[idx(j)] =
        rig_->muscle_torque(xs_, j) - pam::joint_friction(rig_->config().joints[j].friction, y.dq[idx(j)]);
}

// The frozen reading: how long each joint's reading has not changed, and the speed over the
// kFrozenWindow samples before it last changed, (q_k − q_{k−W}) / (W Ts).
void FaultDiagnoser::track_readings(double dt) noexcept {
  for (std::size_t j = 0; j < n_; ++j) {
    Frozen& f = frozen_[j];
    double& oldest = readings_[j * kFrozenWindow + ring_];
    if (q_[j] != f.q)
      f = Frozen{q_[j], (q_[j] - oldest) / (static_cast<double>(kFrozenWindow) * dt), 0};
    else
      ++f.samples;
    oldest = q_[j];
  }
  ring_ = (ring_ + 1) % kFrozenWindow;
}

bool FaultDiagnoser::update(double t, const Measurement& y, CVecRef u_applied) noexcept {
  const double dt = started_ && t > t_prev_ ? t - t_prev_ : period_;
  if (!started_) t0_ = t;
  started_ = true;
  t_prev_ = t;
  // The ring of sent inputs: push the last one, read the one the delayed reading answers.
  for (std::size_t j = 0; j < n_; ++j) sent_[head_ * n_ + j] = u_applied[idx(j)];
  head_ = (head_ + 1) % (delay_ + 1);
  for (std::size_t j = 0; j < n_; ++j) u_old_[idx(j)] = sent_[head_ * n_ + j];
  if (!u_old_.allFinite()) return false;                    // the first delay samples: no input that old yet
  if (!y.q.allFinite() || !y.dq.allFinite()) return false;  // the supervisor's (NotFinite)
  for (std::size_t j = 0; j < n_; ++j) {
    q_[j] = y.q[idx(j)];
    u_[j] = u_old_[idx(j)];
  }
  const bool sensed = pressures_ && y.p.size() == static_cast<Eigen::Index>(2 * n_) && y.p.allFinite();
  if (chambers_) {
    for (std::size_t c = 0; sensed && c < 2 * n_; ++c) p_[c] = y.p[idx(c)];
    chambers_->update(q_, u_, sensed ? std::span<const double>(p_) : std::span<const double>(), dt);
  }
  if (pressures_ && !sensed) return false;
  torque_estimate(y, u_old_);
  track_readings(dt);
  motion_->update(y.q, y.dq, tau_hat_, dt);

  // A gap (a skipped or late period: dt over 1.5 Ts) puts the one-step predictors off by more
  // than their residuals are scaled for: they restart from the readings and the tests hold.
  const bool gap = dt > 1.5 * period_;
  if (gap) {
    if (chambers_ && sensed) chambers_->resync(p_);
    motion_->resync(y.q);
  }
  Tests& T = *tests_;
  const bool armed = !gap && t - t0_ >= c_.warmup;
  bool any = false;
  // The torque the model may miss, σ_τ + ρ|τ̂_k|, scales the torque residual and, through the
  // predictor's sensitivity to it on every joint, the encoder residual's model part.
  for (std::size_t k = 0; k < n_; ++k)
    tau_scale_[k] = c_.torque_sigma + c_.torque_relative * std::abs(tau_hat_[idx(k)]);
  for (std::size_t j = 0; j < n_; ++j) {
    const auto J = idx(j);
    const double torque_scale = tau_scale_[j];
    double model_part = 0.0;
    for (std::size_t k = 0; k < n_; ++k) model_part += motion_->torque_sensitivity(j, k) * tau_scale_[k];
    T.z_enc[j] = motion_->innovation()[J] / (sigma_q_ + model_part);
    T.z_tau[j] = motion_->torque_residual()[J] / torque_scale;
    if (chambers_ && sensed) {
      T.z_ag[j] = chambers_->innovation(2 * j) / sigma_p_;
      T.z_an[j] = chambers_->innovation(2 * j + 1) / sigma_p_;
    }
    if (!armed) continue;
    any |= T.enc[j].update(T.z_enc[j]);
    any |= T.tau[j].update(T.z_tau[j]);
    if (chambers_ && sensed) {
      any |= T.ag[j].update(T.z_ag[j]);
      any |= T.an[j].update(T.z_an[j]);
    }
    T.peak_enc = std::max(T.peak_enc, T.enc[j].statistic());
    T.peak_tau = std::max(T.peak_tau, T.tau[j].statistic());
    T.peak_ch = std::max({T.peak_ch, T.ag[j].statistic(), T.an[j].statistic()});
  }
  if (isolated()) return false;  // decided: the residuals go on for the log
  if (any && first_alarm_ < 0.0) {
    first_alarm_ = t;
    if (first_ever_ < 0.0) first_ever_ = t;
    for (std::size_t j = 0; j < n_; ++j) sig_[j].supply_side = chambers_ ? chambers_->supply_side(j) : 0;
  }
  if (chambers_) collect_evidence(armed);
  if (first_alarm_ < 0.0) return false;
  latch_alarms(chambers_ && sensed);
  for (std::size_t j = 0; chambers_ && j < n_; ++j)
    for (std::size_t s = 0; s < 2; ++s) {
      sig_[j].nu_sum[s] += chambers_->innovation(2 * j + s);
      sig_[j].predicted_sum[s] += chambers_->predicted_change(2 * j + s);
    }
  if (t - first_alarm_ + 1e-12 < c_.isolation_window) return false;
  decide(t);
  return isolated();
}

// The isolation's one-step hypotheses (ChamberResidual::set_hypotheses) run from the sample
// after a chamber's CUSUM passes half its threshold, or after any alarm, until the decision; their
// evidence is summed over those samples and dropped when the statistics fall back with no alarm.
void FaultDiagnoser::collect_evidence(bool armed) noexcept {
  const Tests& T = *tests_;
  // In units of the raw residual's σ (two readings' noise, √2 σ_P): the fits' sums of squares
  // are then χ²-like, and the isolation's margin is a number of σ².
  const double w = 1.0 / (std::sqrt(2.0) * sigma_p_);
  if (chambers_->hypotheses_valid())
    for (std::size_t j = 0; j < n_; ++j)
      for (std::size_t s = 0; s < 2; ++s) {
        const std::size_t c = 2 * j + s;
        double lost[kSupplyHypotheses];
        chambers_->lost_deltas(c, lost);
        for (double& h : lost) h *= w;
        sig_[j].evidence[s].add(w * chambers_->raw(c), lost, w * chambers_->valve_delta(c));
      }
  bool near = first_alarm_ >= 0.0;
  const double half = 0.5 * c_.chamber.threshold;
  for (std::size_t j = 0; j < n_; ++j) near |= T.ag[j].statistic() > half || T.an[j].statistic() > half;
  const bool on = armed && near;
  if (!on && first_alarm_ < 0.0)
    for (JointSignature& s : sig_) s.evidence[0] = s.evidence[1] = ChamberEvidence{};
  chambers_->set_hypotheses(on);
}

// Each test's first alarm in the window stays in the signature (a jump's alarm may clear).
void FaultDiagnoser::latch_alarms(bool chambers) noexcept {
  const Tests& T = *tests_;
  const auto latch = [](int& seen, const Cusum& c) {
    if (seen == 0 && c.alarm()) seen = c.sign();
  };
  for (std::size_t j = 0; j < n_; ++j) {
    latch(sig_[j].encoder, T.enc[j]);
    latch(sig_[j].torque, T.tau[j]);
    if (chambers) {
      latch(sig_[j].agonist, T.ag[j]);
      latch(sig_[j].antagonist, T.an[j]);
    }
  }
}

void FaultDiagnoser::decide(double t) noexcept {
  const Tests& T = *tests_;
  // The alarms' signs are latch_alarms()'s, of this sample included.
  for (std::size_t j = 0; j < n_; ++j)
    sig_[j].frozen = c_.frozen_samples > 0.0 && static_cast<double>(frozen_[j].samples) >= c_.frozen_samples &&
                     (std::abs(frozen_[j].v0) >= frozen_speed_ ||
                      (frozen_dither_ > 0.0 && static_cast<double>(frozen_[j].samples) >= frozen_dither_));
  const Isolation iso = isolate(sig_, c_.isolation_margin);
  // Two explanations within the margin: more samples, up to isolation_window_max.
  if (!iso.settled && t - first_alarm_ + 1e-12 < c_.isolation_window_max) return;
  decided_ = iso;
  decided_t_ = t;
  if (chambers_ && isolated()) chambers_->set_hypotheses(false);
  if (decided_.component == Component::None) {  // an alarm that cleared within the window: start over
    first_alarm_ = -1.0;
    std::fill(sig_.begin(), sig_.end(), JointSignature{});
    return;
  }
  const std::size_t j = decided_.joint;
  const std::string_view name = to_string(decided_.component);
  const char* fmt = decided_.component == Component::Supply ? "%.*s (seen on joint %zu)" : "%.*s %zu";
  const int head =
      std::snprintf(detail_.data(), detail_.size(), fmt, static_cast<int>(name.size()), name.data(), j + 1);
  const std::size_t used = head < 0 ? 0 : std::min(static_cast<std::size_t>(head), detail_.size() - 1);
  std::snprintf(detail_.data() + used, detail_.size() - used,
                ": CUSUM statistic/threshold encoder %.1f/%.1f, chambers ag %.1f an %.1f /%.1f, torque %.1f/%.1f; "
                "first alarm at t = %.4f s",
                T.enc[j].statistic(), c_.encoder.threshold, T.ag[j].statistic(), T.an[j].statistic(),
                c_.chamber.threshold, T.tau[j].statistic(), c_.torque.threshold, first_alarm_);
}

void FaultDiagnoser::write(double* out) const noexcept {
  const Tests& T = *tests_;
  std::size_t c = 0;
  for (std::size_t j = 0; j < n_; ++j) out[c++] = motion_->torque_residual()[idx(j)];
  for (std::size_t j = 0; j < n_; ++j) out[c++] = motion_->innovation()[idx(j)];
  if (pressures_) {
    for (std::size_t j = 0; j < n_; ++j) out[c++] = chambers_->innovation(2 * j);
    for (std::size_t j = 0; j < n_; ++j) out[c++] = chambers_->innovation(2 * j + 1);
  }
  for (std::size_t j = 0; j < n_; ++j) out[c++] = T.enc[j].statistic();
  if (pressures_) {
    for (std::size_t j = 0; j < n_; ++j) out[c++] = T.ag[j].statistic();
    for (std::size_t j = 0; j < n_; ++j) out[c++] = T.an[j].statistic();
  }
  for (std::size_t j = 0; j < n_; ++j) out[c++] = T.tau[j].statistic();
  out[c++] = static_cast<double>(decided_.component);
  out[c++] = isolated() ? static_cast<double>(decided_.joint + 1) : 0.0;
}

FdiSummary FaultDiagnoser::summary() const {
  FdiSummary s;
  s.enabled = true;
  s.detected = first_ever_ >= 0.0;
  s.detection_time = s.detected ? first_ever_ : 0.0;
  if (isolated()) {
    s.isolation_time = decided_t_;
    s.component = std::string(to_string(decided_.component));
    s.joint = decided_.joint + 1;
    s.detail = detail_.data();
  }
  s.peak_encoder = tests_->peak_enc;
  s.peak_chamber = tests_->peak_ch;
  s.peak_torque = tests_->peak_tau;
  s.threshold_encoder = c_.encoder.threshold;
  s.threshold_chamber = c_.chamber.threshold;
  s.threshold_torque = c_.torque.threshold;
  return s;
}

}  // namespace pamctl::fdi
