#include "pamctl/control/pam_drive.hpp"

#include <cmath>
#include <stdexcept>

namespace pamctl {

PamDrive::PamDrive(std::unique_ptr<Controller> inner, const PamDriveConfig& c, const PamRigConfig& model)
    : Controller(inner ? inner->dof() : 0, inner ? inner->lambda() : Eigen::VectorXd()),
      inner_(std::move(inner)),
      c_(c),
      model_(model) {
  if (!inner_) throw std::invalid_argument("PamDrive: no inner controller");
  const std::size_t n = inner_->dof();
  if (model.joints.size() != n)
    throw std::invalid_argument("PamDrive: the rig model has " + std::to_string(model.joints.size()) +
                                " joints, the controller " + std::to_string(n));
  const auto N = idx(n);
  if (c_.volt_gain.size() != N || c_.torque_gain.size() != N)
    throw std::invalid_argument("PamDrive: volt_gain and torque_gain need " + std::to_string(n) + " entries");
  for (Eigen::Index j = 0; j < N; ++j)
    if (!(c_.volt_gain[j] > 0.0) || !(c_.torque_gain[j] > 0.0) || !std::isfinite(c_.volt_gain[j]) ||
        !std::isfinite(c_.torque_gain[j]))
      throw std::invalid_argument("PamDrive: volt_gain and torque_gain must be finite and > 0");
  if (!(c_.dead_band_compensation >= 0.0) || !(c_.dead_band_torque > 0.0))
    throw std::invalid_argument("PamDrive: dead_band_compensation must be >= 0, dead_band_torque > 0");
  patm_ = model.atmospheric_pressure;
  for (const auto& J : model.joints) {
    MuscleParams nominal = J.muscle;
    nominal.force_scale = 1.0;  // the inverse knows the nominal muscle only
    mc_.push_back(pam::muscle_constants(nominal));
    R_.push_back(J.pulley_radius);
    kappa0_.push_back(J.kappa0);
    neutral_.push_back(J.neutral_angle);
    centre_.push_back(J.valve.u_centre);
    valve_.push_back(J.valve);
    p_range_.push_back(pam::regulator_range(J.valve, model.supply_pressure));
    const auto sp = pam::regulator_setpoints(J.valve, p_range_.back(), J.valve.u_centre);
    co_sum_.push_back(sp.ag + sp.an);
  }
  y_ = Eigen::VectorXd::Zero(N);
  tau_hat_ = Eigen::VectorXd::Zero(N);
  internal_names_ = inner_->internal_names();
  for (std::size_t j = 0; j < n; ++j) internal_names_.push_back("drive.y" + std::to_string(j + 1));
  for (std::size_t j = 0; j < n; ++j) internal_names_.push_back("drive.tau_hat" + std::to_string(j + 1));
  if (c_.mode == DriveMode::Observer) {
    if (!(c_.observer_conductance_scale > 0.0) || !std::isfinite(c_.observer_conductance_scale))
      throw std::invalid_argument("PamDrive: observer_conductance_scale must be finite and > 0");
    PamRigConfig believed = model;
    for (auto& J : believed.joints) J.valve.sonic_conductance *= c_.observer_conductance_scale;
    observer_ = std::make_unique<ChamberObserver>(believed);
    if (!(c_.observer_momentum_gain >= 0.0) || !std::isfinite(c_.observer_momentum_gain))
      throw std::invalid_argument("PamDrive: observer_momentum_gain must be finite and >= 0");
    if (c_.observer_momentum_gain > 0.0)
      momentum_ = std::make_unique<MomentumObserver>(observer_->model().arm(), c_.observer_momentum_gain);
    u_sent_ = Eigen::VectorXd::Zero(N);
    for (std::size_t j = 0; j < n; ++j) internal_names_.push_back("drive.p_ag" + std::to_string(j + 1));
    for (std::size_t j = 0; j < n; ++j) internal_names_.push_back("drive.p_an" + std::to_string(j + 1));
    if (momentum_)
      for (std::size_t j = 0; j < n; ++j) internal_names_.push_back("drive.r" + std::to_string(j + 1));
  }
}

double PamDrive::model_torque(std::size_t j, double q, double p_ag, double p_an) const noexcept {
  const double r = R_[j] * (q - neutral_[j]) / mc_[j].l0;
  const double F_ag = pam::tondu_lopez_force(mc_[j], std::max(0.0, p_ag - patm_), kappa0_[j] + r);
  const double F_an = pam::tondu_lopez_force(mc_[j], std::max(0.0, p_an - patm_), kappa0_[j] - r);
  return R_[j] * (F_ag - F_an);
}

double PamDrive::pressure_volts(std::size_t j, double q, double tau) const noexcept {
  const double r = R_[j] * (q - neutral_[j]) / mc_[j].l0;
  const double A_ag = pam::tondu_lopez_force(mc_[j], 1.0, kappa0_[j] + r);  // N per Pa
  const double A_an = pam::tondu_lopez_force(mc_[j], 1.0, kappa0_[j] - r);
  const double sum = A_ag + A_an;
  if (!(sum > 0.0)) return centre_[j];
  // τ = R (A_ag P_ag − A_an P_an) with P_ag + P_an = Σ (the co-contraction of one channel):
  const double dp = (2.0 * tau / R_[j] - (A_ag - A_an) * co_sum_[j]) / sum;
  return pam::regulator_volts(valve_[j], p_range_[j], dp);
}

std::unique_ptr<Controller> PamDrive::rewrap(std::unique_ptr<Controller> law) const {
  return std::make_unique<PamDrive>(inner_->rewrap(std::move(law)), c_, model_);
}

void PamDrive::reset(const Measurement& m, const ReferenceSample& r) {
  if (c_.mode == DriveMode::Inverse && m.p.size() != 2 * static_cast<Eigen::Index>(dof()))
    throw std::invalid_argument(
        "PamDrive: drive 'inverse' needs the chamber pressures (set sensors.pressure: true), or use drive 'volts'");
  inner_->freeze_adaptation(adaptation_frozen());
  inner_->set_sensing_noise(sensing_noise());
  inner_->reset(m, r);
  y_.setZero();
  tau_hat_.setZero();
  if (observer_) {
    observer_->reset(std::span<const double>(m.q.data(), dof()));
    for (Eigen::Index j = 0; j < u_sent_.size(); ++j) u_sent_[j] = centre_[static_cast<std::size_t>(j)];
  }
  first_update_ = true;
  first_momentum_ = true;
  s_ = inner_->surface();
}

ControlStatus PamDrive::update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  inner_->freeze_adaptation(adaptation_frozen());
  const ControlStatus st = inner_->update(t, dt, m, r, y_);
  s_ = inner_->surface();
  if (st != ControlStatus::Ok) return st;
  const auto n = static_cast<Eigen::Index>(dof());
  if (c_.mode == DriveMode::Volts) {
    for (Eigen::Index j = 0; j < n; ++j) u[j] = centre_[static_cast<std::size_t>(j)] + c_.volt_gain[j] * y_[j];
  } else {
    const std::size_t nd = dof();
    if (observer_) {  // the pressures the sent command made of the chambers over the last period
      if (!first_update_ &&
          !observer_->advance(std::span<const double>(m.q.data(), nd), std::span<const double>(u_sent_.data(), nd), dt))
        return ControlStatus::NonFinite;
      first_update_ = false;
    } else if (m.p.size() != 2 * n || !m.p.allFinite()) {
      return ControlStatus::NonFinite;
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto J = static_cast<std::size_t>(j);
      tau_hat_[j] = observer_ ? model_torque(J, m.q[j], observer_->p_ag(J), observer_->p_an(J))
                              : model_torque(J, m.q[j], m.p[2 * j], m.p[2 * j + 1]);
    }
    if (momentum_) {  // what the pressure estimate misses, seen in the arm's momentum
      if (first_momentum_) {
        momentum_->reset(m.q, m.dq);
        first_momentum_ = false;
      } else if (!momentum_->update(m.q, m.dq, tau_hat_, dt)) {
        return ControlStatus::NonFinite;
      }
      tau_hat_ += momentum_->residual();
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto J = static_cast<std::size_t>(j);
      if (valve_[J].type == ValveType::Pressure) {  // a static inverse: volts set the pressures
        u[j] = pressure_volts(J, m.q[j], y_[j]);
        continue;
      }
      const double err = y_[j] - tau_hat_[j];
      u[j] = centre_[J] + c_.torque_gain[j] * err + c_.dead_band_compensation * std::tanh(err / c_.dead_band_torque);
    }
  }
  for (Eigen::Index j = 0; j < n; ++j)
    if (!std::isfinite(u[j])) return ControlStatus::NonFinite;
  if (observer_) u_sent_ = u;
  return ControlStatus::Ok;
}

void PamDrive::internals(double* out) const noexcept {
  inner_->internals(out);
  const std::size_t k = inner_->internal_names().size();
  const auto n = static_cast<Eigen::Index>(dof());
  for (Eigen::Index j = 0; j < n; ++j) out[k + static_cast<std::size_t>(j)] = y_[j];
  for (Eigen::Index j = 0; j < n; ++j) out[k + static_cast<std::size_t>(n + j)] = tau_hat_[j];
  if (!observer_) return;
  for (std::size_t j = 0; j < dof(); ++j) {
    out[k + 2 * dof() + j] = observer_->p_ag(j);
    out[k + 3 * dof() + j] = observer_->p_an(j);
  }
  if (!momentum_) return;
  for (std::size_t j = 0; j < dof(); ++j) out[k + 4 * dof() + j] = momentum_->residual()[static_cast<Eigen::Index>(j)];
}

void visit_params(ParamVisitor& v, PamDriveConfig& c) {
  v.joint_vector({"volt_gain", "V", "drive volts: valve volts per unit of the inner output", Range::positive()},
                 c.volt_gain);
  v.joint_vector({"torque_gain", "V/(N m)", "drive inverse: gain of the torque loop k_tau", Range::positive()},
                 c.torque_gain);
  v.number({"dead_band_compensation", "V", "drive inverse: spool-overlap compensation u_db", Range::closed(0.0, 5.0)},
           c.dead_band_compensation);
  v.number({"dead_band_torque", "N m", "drive inverse: torque scale of the compensation", Range::positive()},
           c.dead_band_torque);
  v.number({"observer_conductance_scale", "-",
            "drive observer: the observer's valve conductance relative to the rig model's", Range::closed(1e-3, 1e3)},
           c.observer_conductance_scale);
  v.number({"observer_momentum_gain", "1/s",
            "drive observer: bandwidth of the momentum residual that corrects the estimated torque (0: none)",
            Range::closed(0.0, 1e3)},
           c.observer_momentum_gain);
}

}  // namespace pamctl
