#include "pamctl/loop/actuation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pamctl/model/plant.hpp"

namespace pamctl {

ActuationChain::ActuationChain(std::vector<double> input_min, std::vector<double> input_max,
                               std::vector<double> neutral, const ActuatorConfig& c, const std::vector<Fault>& faults)
    : min_(std::move(input_min)),
      max_(std::move(input_max)),
      neutral_(std::move(neutral)),
      dac_levels_(c.dac_bits > 0 && c.dac_bits <= 31 ? std::ldexp(1.0, c.dac_bits) - 1.0 : 0.0),
      saturated_(neutral_.size(), 0),
      sent_(Eigen::Map<const Eigen::VectorXd>(neutral_.data(), static_cast<Eigen::Index>(neutral_.size()))) {
  const std::size_t n = neutral_.size();
  if (min_.size() != n || max_.size() != n)
    throw std::invalid_argument("ActuationChain: input_min, input_max and neutral differ in size");
  if (c.dac_bits < 0 || c.dac_bits > 31 || !(c.torque_limit >= 0.0))
    throw std::invalid_argument("ActuationChain: actuator settings out of range");
  for (std::size_t i = 0; i < n; ++i) {
    if (c.torque_limit > 0.0) {
      min_[i] = std::max(min_[i], neutral_[i] - c.torque_limit);
      max_[i] = std::min(max_[i], neutral_[i] + c.torque_limit);
    }
    // (worded as before the split: simulate() reports it, and its messages are unchanged)
    if (c.dac_bits > 0 && !(max_[i] < 1e299 && min_[i] > -1e299))
      throw std::invalid_argument("simulate: a D/A converter needs a finite input range (set actuator.torque_limit)");
  }
  for (const auto& f : faults) {
    if (f.type != FaultType::CommandLimit && f.type != FaultType::ActuatorStuck) continue;
    if (f.joint >= n) throw std::invalid_argument("ActuationChain: actuator fault on an actuator out of range");
    (f.type == FaultType::CommandLimit ? limits_ : stuck_).push_back(f);
  }
}

ActuationChain ActuationChain::for_plant(const Plant& plant, const ActuatorConfig& c,
                                         const std::vector<Fault>& faults) {
  const std::size_t n = plant.input_size();
  std::vector<double> lo(n), hi(n), neutral(n);
  for (std::size_t i = 0; i < n; ++i) {
    lo[i] = plant.input_min(i);
    hi[i] = plant.input_max(i);
    neutral[i] = plant.neutral_input(i);
  }
  return {std::move(lo), std::move(hi), std::move(neutral), c, faults};
}

double ActuationChain::quantise(std::size_t i, double v) const noexcept {
  if (dac_levels_ <= 0.0) return v;
  const double span = max_[i] - min_[i];
  return min_[i] + std::nearbyint((v - min_[i]) / span * dac_levels_) * span / dac_levels_;
}

double ActuationChain::deliver(double t, std::size_t i, double v, bool count) noexcept {
  sent_[idx(i)] = quantise(i, std::clamp(v, min_[i], max_[i]));
  double lo = min_[i], hi = max_[i];
  for (const auto& f : limits_)
    if (f.joint == i && f.active(t)) {
      lo = std::max(lo, neutral_[i] - std::abs(f.value));
      hi = std::min(hi, neutral_[i] + std::abs(f.value));
    }
  saturated_[i] = 0;
  if (v < lo || v > hi) {
    saturated_[i] = count ? 1 : 0;
    v = std::clamp(v, lo, hi);
  }
  v = quantise(i, v);
  for (const auto& f : stuck_)
    if (f.joint == i && f.active(t)) v = f.value;
  return v;
}

void ActuationChain::apply(double t, Eigen::Ref<const Eigen::VectorXd> u, Eigen::Ref<Eigen::VectorXd> out) noexcept {
  for (std::size_t i = 0; i < size(); ++i) out[idx(i)] = deliver(t, i, u[idx(i)], true);
}

void ActuationChain::apply_safe(double t, Eigen::Ref<Eigen::VectorXd> out) noexcept {
  for (std::size_t i = 0; i < size(); ++i) out[idx(i)] = deliver(t, i, neutral_[i], false);
}

}  // namespace pamctl
