#include "pamctl/fdi/chamber_residual.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pamctl::fdi {

namespace {

// The rig with its supply fallen to `share` of its gauge pressure, no schedule (ChamberObserver
// makes the rest nominal).
PamRigConfig supply_lost(PamRigConfig c, double share) {
  c.supply_pressure *= share;
  c.supply_schedule = {};
  c.initial_pressure = 0.0;  // (its state is always the predictor's: copy_state_from)
  return c;
}

}  // namespace

ChamberResidual::ChamberResidual(const PamRigConfig& model, double gain)
    : obs_(model), hyp_(model), n_(obs_.dof()), L_(gain) {
  if (!(gain > 0.0 && gain <= 1.0)) throw std::invalid_argument("ChamberResidual: gain must be in (0, 1]");
  nu_.assign(2 * n_, 0.0);
  dp_.assign(2 * n_, 0.0);
  before_.assign(2 * n_, 0.0);
  side_.assign(n_, 0);
  lost_.reserve(kSupplyHypotheses);
  for (double share : kSupplyLevels) lost_.emplace_back(supply_lost(model, share));
  for (auto* v : {&p_prev_, &p_nom_, &p_valve_, &p_tmp_, &raw_, &h_valve_}) v->assign(2 * n_, 0.0);
  p_lost_.assign(kSupplyHypotheses * 2 * n_, 0.0);
  h_lost_.assign(kSupplyHypotheses * 2 * n_, 0.0);
  u_mod_.assign(n_, 0.0);
}

bool ChamberResidual::predict(ChamberObserver& o, std::span<const double> q, std::span<const double> u, double dt,
                              std::vector<double>& out) noexcept {
  o.copy_state_from(obs_);
  for (std::size_t j = 0; j < n_; ++j) o.set_pressures(j, p_prev_[2 * j], p_prev_[2 * j + 1]);
  if (!o.advance(q, u, dt)) return false;
  for (std::size_t j = 0; j < n_; ++j) {
    out[2 * j] = o.p_ag(j);
    out[2 * j + 1] = o.p_an(j);
  }
  return true;
}

void ChamberResidual::hypotheses(std::span<const double> q, std::span<const double> u, double dt) noexcept {
  hyp_valid_ = predict(hyp_, q, u, dt, p_nom_);
  for (std::size_t i = 0; hyp_valid_ && i < kSupplyHypotheses; ++i) {
    hyp_valid_ = predict(lost_[i], q, u, dt, p_tmp_);
    std::copy(p_tmp_.begin(), p_tmp_.end(), p_lost_.begin() + static_cast<std::ptrdiff_t>(i * 2 * n_));
  }
  const auto& cfg = obs_.model().config();
  for (std::size_t j = 0; hyp_valid_ && j < n_; ++j) {
    const ValveParams& v = cfg.joints[j].valve;
    if (v.type != ValveType::Flow) {  // a regulator at its mid set point is not shut: no such hypothesis
      p_valve_[2 * j] = p_nom_[2 * j];
      p_valve_[2 * j + 1] = p_nom_[2 * j + 1];
      continue;
    }
    std::copy(u.begin(), u.end(), u_mod_.begin());
    u_mod_[j] = v.u_centre;
    hyp_valid_ = predict(hyp_, q, u_mod_, dt, p_tmp_);
    p_valve_[2 * j] = p_tmp_[2 * j];
    p_valve_[2 * j + 1] = p_tmp_[2 * j + 1];
  }
}

double ChamberResidual::sigma_factor() const noexcept { return std::sqrt(2.0 / (2.0 - L_)); }

void ChamberResidual::reset(std::span<const double> q, std::span<const double> p) noexcept {
  obs_.reset(q);
  for (std::size_t j = 0; j < n_; ++j) {
    const double ag = std::isfinite(p[2 * j]) ? p[2 * j] : obs_.p_ag(j);
    const double an = std::isfinite(p[2 * j + 1]) ? p[2 * j + 1] : obs_.p_an(j);
    obs_.set_pressures(j, ag, an);
  }
  std::fill(nu_.begin(), nu_.end(), 0.0);
  std::fill(dp_.begin(), dp_.end(), 0.0);
  std::fill(side_.begin(), side_.end(), 0);
  have_prev_ = p.size() == 2 * n_ && std::all_of(p.begin(), p.end(), [](double v) { return std::isfinite(v); });
  if (have_prev_) std::copy(p.begin(), p.end(), p_prev_.begin());
  hyp_valid_ = false;
}

bool ChamberResidual::update(std::span<const double> q, std::span<const double> u, std::span<const double> p,
                             double dt) noexcept {
  const bool sensed = !p.empty();
  for (std::size_t c = 0; sensed && c < 2 * n_; ++c)
    if (!std::isfinite(p[c])) {
      std::fill(nu_.begin(), nu_.end(), 0.0);
      have_prev_ = hyp_valid_ = false;
      return false;
    }
  for (std::size_t j = 0; j < n_; ++j) {
    before_[2 * j] = obs_.p_ag(j);
    before_[2 * j + 1] = obs_.p_an(j);
  }
  hyp_valid_ = false;
  if (hyp_on_ && sensed && have_prev_) hypotheses(q, u, dt);
  if (!obs_.advance(q, u, dt)) {
    std::fill(nu_.begin(), nu_.end(), 0.0);
    have_prev_ = hyp_valid_ = false;
    return false;
  }
  const auto& cfg = obs_.model().config();
  for (std::size_t j = 0; j < n_; ++j) {
    const double pred[2] = {obs_.p_ag(j), obs_.p_an(j)};
    double corr[2];
    for (std::size_t s = 0; s < 2; ++s) {
      const std::size_t c = 2 * j + s;
      dp_[c] = pred[s] - before_[c];
      nu_[c] = sensed ? p[c] - pred[s] : 0.0;
      corr[s] = pred[s] + L_ * nu_[c];
    }
    obs_.set_pressures(j, corr[0], corr[1]);
    const ValveParams& v = cfg.joints[j].valve;
    const double xi = obs_.spool(j);
    int side = v.type != ValveType::Flow ? 0 : xi > v.dead_band ? 1 : xi < -v.dead_band ? -1 : 0;
    side_[j] = v.invert ? -side : side;
  }
  for (std::size_t c = 0; hyp_valid_ && c < 2 * n_; ++c) {
    raw_[c] = p[c] - p_nom_[c];
    for (std::size_t i = 0; i < kSupplyHypotheses; ++i) h_lost_[i * 2 * n_ + c] = p_lost_[i * 2 * n_ + c] - p_nom_[c];
    h_valve_[c] = p_valve_[c] - p_nom_[c];
  }
  if (sensed) std::copy(p.begin(), p.end(), p_prev_.begin());
  have_prev_ = sensed;
  return true;
}

void ChamberResidual::resync(std::span<const double> p) noexcept {
  for (std::size_t j = 0; j < n_ && p.size() == 2 * n_; ++j) obs_.set_pressures(j, p[2 * j], p[2 * j + 1]);
  hyp_valid_ = false;  // the hypotheses' residuals of this sample span the gap
}

}  // namespace pamctl::fdi
