#include "pamctl/fdi/chamber_residual.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pamctl::fdi {

ChamberResidual::ChamberResidual(const PamRigConfig& model, double gain) : obs_(model), n_(obs_.dof()), L_(gain) {
  if (!(gain > 0.0 && gain <= 1.0)) throw std::invalid_argument("ChamberResidual: gain must be in (0, 1]");
  nu_.assign(2 * n_, 0.0);
  dp_.assign(2 * n_, 0.0);
  before_.assign(2 * n_, 0.0);
  side_.assign(n_, 0);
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
}

bool ChamberResidual::update(std::span<const double> q, std::span<const double> u, std::span<const double> p,
                             double dt) noexcept {
  const bool sensed = !p.empty();
  for (std::size_t c = 0; sensed && c < 2 * n_; ++c)
    if (!std::isfinite(p[c])) {
      std::fill(nu_.begin(), nu_.end(), 0.0);
      return false;
    }
  for (std::size_t j = 0; j < n_; ++j) {
    before_[2 * j] = obs_.p_ag(j);
    before_[2 * j + 1] = obs_.p_an(j);
  }
  if (!obs_.advance(q, u, dt)) {
    std::fill(nu_.begin(), nu_.end(), 0.0);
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
  return true;
}

void ChamberResidual::resync(std::span<const double> p) noexcept {
  for (std::size_t j = 0; j < n_ && p.size() == 2 * n_; ++j) obs_.set_pressures(j, p[2 * j], p[2 * j + 1]);
}

}  // namespace pamctl::fdi
