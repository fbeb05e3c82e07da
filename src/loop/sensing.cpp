#include "pamctl/loop/sensing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace pamctl {

double SensorConfig::resolution() const noexcept {
  return encoder_counts > 0 ? 2.0 * std::numbers::pi / static_cast<double>(encoder_counts) : 0.0;
}

VelocityOptions SensorConfig::velocity_options() const noexcept {
  const double lsb = resolution();
  return {velocity_lipschitz, velocity_process_noise, lsb * lsb / 12.0 + noise_std * noise_std};
}

SimulatedSensors::SimulatedSensors(const SensorConfig& c, const std::vector<Fault>& faults, std::size_t joints,
                                   std::size_t pressures)
    : c_(c), n_(joints), np_(pressures), lsb_(c.resolution()), stuck_value_(joints, 0.0), rng_(c.noise_seed) {
  if (c.encoder_counts < 0 || !(c.noise_std >= 0.0) || c.delay < 0 || !(c.pressure_noise_std >= 0.0))
    throw std::invalid_argument("SimulatedSensors: sensor settings out of range");
  for (const auto& f : faults) {
    if (f.type != FaultType::EncoderDropout && f.type != FaultType::EncoderStuck && f.type != FaultType::EncoderSlip &&
        f.type != FaultType::EncoderGain)
      continue;
    if (f.joint >= joints) throw std::invalid_argument("SimulatedSensors: encoder fault on a joint out of range");
    faults_.push_back(f);
  }
  hist_ = static_cast<std::size_t>(c.delay) + 1;
  qh_.assign(hist_ * n_, 0.0);
  dqh_.assign(hist_ * n_, 0.0);
  ph_.assign(hist_ * np_, 0.0);
}

void SimulatedSensors::reset() noexcept {
  head_ = 0;
  first_ = true;
  std::fill(stuck_value_.begin(), stuck_value_.end(), 0.0);
  rng_.seed(c_.noise_seed);
  gauss_.reset();
}

void SimulatedSensors::read(double t, const Measurement& truth, std::span<const double> p_true,
                            Measurement& out) noexcept {
  for (std::size_t i = 0; i < n_; ++i) {
    qh_[head_ * n_ + i] = truth.q[idx(i)];
    dqh_[head_ * n_ + i] = truth.dq[idx(i)];
  }
  for (std::size_t i = 0; i < np_; ++i) ph_[head_ * np_ + i] = p_true[i];
  if (first_)  // before the run the sensors have always read the initial state
    for (std::size_t h = 1; h < hist_; ++h) {
      std::copy_n(qh_.begin(), n_, qh_.begin() + static_cast<std::ptrdiff_t>(h * n_));
      std::copy_n(dqh_.begin(), n_, dqh_.begin() + static_cast<std::ptrdiff_t>(h * n_));
      std::copy_n(ph_.begin(), np_, ph_.begin() + static_cast<std::ptrdiff_t>(h * np_));
    }
  first_ = false;
  const std::size_t src = (head_ + 1) % hist_;  // sample k − delay (head itself when delay = 0)
  for (std::size_t i = 0; i < n_; ++i) {
    double q = qh_[src * n_ + i];
    if (c_.noise_std > 0.0) q += c_.noise_std * gauss_(rng_);
    if (lsb_ > 0.0) q = std::nearbyint(q / lsb_) * lsb_;
    for (const auto& f : faults_) {
      if (f.joint != i || !f.active(t)) continue;
      if (f.type == FaultType::EncoderDropout) q = std::numeric_limits<double>::quiet_NaN();
      if (f.type == FaultType::EncoderStuck) q = std::isnan(f.value) ? stuck_value_[i] : f.value;
      if (f.type == FaultType::EncoderSlip) q -= f.value;                        // lost `value` rad
      if (f.type == FaultType::EncoderGain) q *= 1.0 + f.value * (t - f.start);  // drifting gain
    }
    if (std::isfinite(q)) stuck_value_[i] = q;
    out.q[idx(i)] = q;
    out.dq[idx(i)] = dqh_[src * n_ + i];
  }
  for (std::size_t i = 0; i < np_; ++i) {
    double p = ph_[src * np_ + i];
    if (c_.pressure_noise_std > 0.0) p += c_.pressure_noise_std * gauss_(rng_);
    out.p[idx(i)] = p;
  }
  head_ = (head_ + 1) % hist_;
}

SensingChain::SensingChain(const SensorConfig& c, const std::vector<Fault>& faults, std::size_t joints,
                           std::size_t pressures, double period)
    : sensors_(c, faults, joints, pressures),
      velocity_(joints, c.velocity, c.velocity_cutoff_hz, period, c.velocity_options()) {}

SensingNoise measure_sensing_noise(const SensorConfig& c, std::size_t joints, double period) {
  SensingNoise out;
  const auto n = static_cast<Eigen::Index>(joints);
  out.q_std = out.dq_std = out.q_dq_cov = Eigen::VectorXd::Zero(n);
  if (c.ideal_joints() || joints == 0) return out;
  SensorConfig one = c;
  one.delay = 0;
  one.noise_seed = c.noise_seed + 1;
  one.pressure = false;
  SensingChain chain(one, {}, 1, 0, period);
  Measurement truth(1), meas(1);
  constexpr int kSamples = 20000, kBurnIn = 2000;
  const double w = 2.0 * std::numbers::pi * 0.2, a = 0.2;
  double sq = 0, sv = 0, sqv = 0, mq = 0, mv = 0;
  for (int k = 0; k < kSamples; ++k) {
    const double t = k * period;
    truth.q[0] = a * std::sin(w * t);
    truth.dq[0] = a * w * std::cos(w * t);
    chain.measure(t, truth, {}, meas);
    if (k < kBurnIn) continue;
    const double eq = meas.q[0] - truth.q[0], ev = meas.dq[0] - truth.dq[0];
    mq += eq;
    mv += ev;
    sq += eq * eq;
    sv += ev * ev;
    sqv += eq * ev;
  }
  const double N = kSamples - kBurnIn;
  mq /= N;
  mv /= N;
  out.q_std.setConstant(std::sqrt(std::max(0.0, sq / N - mq * mq)));
  out.dq_std.setConstant(std::sqrt(std::max(0.0, sv / N - mv * mv)));
  out.q_dq_cov.setConstant(sqv / N - mq * mv);
  return out;
}

void SensingChain::reset() noexcept {
  sensors_.reset();
  velocity_.reset();
}

}  // namespace pamctl
