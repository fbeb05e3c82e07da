#include "pamctl/control/chamber_observer.hpp"

#include <algorithm>
#include <cmath>

namespace pamctl {

namespace {

PamRigConfig nominal(PamRigConfig c) {
  for (auto& j : c.joints) j.muscle.force_scale = 1.0;
  c.supply_schedule = {};
  c.supply_hook = nullptr;
  c.disturbances.clear();
  c.faults.clear();  // the injected plant faults (a simulated fault is what the model does not know)
  c.payload = 0.0;   // the arm a momentum residual uses (model()) knows no payload
  return c;
}

}  // namespace

ChamberObserver::ChamberObserver(const PamRigConfig& model)
    : plant_(std::make_unique<PamArmPlant>(nominal(model))), n_(plant_->dof()), first_(2 * n_) {
  const std::size_t N = plant_->state_size();
  x_.assign(N, 0.0);
  xs_ = k1_ = k2_ = k3_ = k4_ = x_;
  q_prev_.assign(n_, 0.0);
  u_.assign(n_, 0.0);
  plant_->initial_state(x_);
}

void ChamberObserver::reset(std::span<const double> q) noexcept {
  plant_->initial_state(x_);
  for (std::size_t i = 0; i < n_; ++i) {
    q_prev_[i] = q[i];
    x_[i] = q[i];
    x_[n_ + i] = 0.0;
  }
  t_ = 0.0;
}

bool ChamberObserver::advance(std::span<const double> q, std::span<const double> u, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return false;
  for (std::size_t i = 0; i < n_; ++i)
    if (!std::isfinite(q[i]) || !std::isfinite(u[i])) return false;
  const auto& cfg = plant_->config();
  for (std::size_t j = 0; j < n_; ++j) u_[j] = std::clamp(u[j], cfg.joints[j].valve.u_min, cfg.joints[j].valve.u_max);
  const std::size_t N = x_.size();
  const int m = std::max(1, static_cast<int>(std::ceil(dt / kMaxSubstep - 1e-9)));
  const double h = dt / m;
  // The joint part of a stage state: q blended between the samples, q̇ the mean velocity.
  auto stage = [&](double s, const std::vector<double>& base, const std::vector<double>* k, double a,
                   std::vector<double>& out) noexcept {
    for (std::size_t i = 0; i < n_; ++i) {
      xs_[i] = q_prev_[i] + s * (q[i] - q_prev_[i]);
      xs_[n_ + i] = (q[i] - q_prev_[i]) / dt;
    }
    for (std::size_t i = first_; i < N; ++i) xs_[i] = k ? base[i] + a * (*k)[i] : base[i];
    plant_->chamber_rates(t_ + s * dt, xs_, u_, out);  // rows ≥ first_: all it uses
  };
  for (int step = 0; step < m; ++step) {
    const double s0 = static_cast<double>(step) / m, s1 = static_cast<double>(step + 1) / m, sm = 0.5 * (s0 + s1);
    stage(s0, x_, nullptr, 0.0, k1_);
    stage(sm, x_, &k1_, 0.5 * h, k2_);
    stage(sm, x_, &k2_, 0.5 * h, k3_);
    stage(s1, x_, &k3_, h, k4_);
    for (std::size_t i = first_; i < N; ++i) x_[i] += h / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
  }
  for (std::size_t i = 0; i < n_; ++i) {
    x_[i] = q[i];
    x_[n_ + i] = (q[i] - q_prev_[i]) / dt;
    q_prev_[i] = q[i];
  }
  t_ += dt;
  return true;
}

}  // namespace pamctl
