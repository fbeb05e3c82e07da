#pragma once
/// @file chamber_residual.hpp
/// The chamber-pressure residuals of the fault diagnosis (docs/fault-diagnosis.md "Chamber
/// residuals"), where the chamber pressures are measured.
///
/// @system ChamberResidual
///   inputs:  q_k (measured angles), u_{k−1} (the command the valves held over the last period),
///            P_k (measured absolute pressures, 2 per joint: agonist, antagonist)
///   state:   P̂ per chamber, the spool ξ̂ (a ChamberObserver of the nominal rig)
///   outputs: the innovation ν_c = P_k,c − P̂⁻_k,c per chamber [Pa]; the valve side open to supply
///
/// A one-step predictor corrected by the measurement (a steady-gain Kalman filter of each chamber):
///
///   P̂⁻_k = Φ(P̂_{k−1}; u_{k−1}, q_{k−1} → q_k)       the nominal rig's chamber and valve equations over
///                                                    the period (ChamberObserver::advance: ISO 6358
///                                                    edges, polytropic chamber, the spool)
///   ν_k  = P_k − P̂⁻_k,      P̂_k = P̂⁻_k + L ν_k      (0 < L ≤ 1)
///
/// On the nominal rig ν is the sensor noise: with white noise σ_P and the model exact,
/// Var ν = 2 σ_P² / (2 − L) (sigma_factor()). A fault that adds an unmodelled rate d [Pa/s] to a
/// chamber (a leak −, a blocked edge against the commanded flow, a stuck spool ±, a lost supply on
/// the chamber open to it) moves ν's mean towards d Ts / L within about 1/L samples. Model errors
/// (supply, conductance, temperature off nominal) bias ν the same way, by their share of the rate:
/// that is what the thresholds are calibrated against. update() is noexcept and allocation-free.

#include <cstddef>
#include <span>
#include <vector>

#include "pamctl/control/chamber_observer.hpp"
#include "pamctl/model/pam.hpp"

namespace pamctl::fdi {

class ChamberResidual {
 public:
  /// `model`: the rig the diagnosis believes in (made nominal by ChamberObserver); gain L ∈ (0, 1].
  /// Throws std::invalid_argument for an invalid model or gain.
  ChamberResidual(const PamRigConfig& model, double gain);

  [[nodiscard]] std::size_t dof() const noexcept { return n_; }
  /// The nominal rig the prediction runs (ChamberObserver::model()).
  [[nodiscard]] const PamArmPlant& model() const noexcept { return obs_.model(); }
  /// std(ν) / σ_P for white measurement noise on an exact model: sqrt(2 / (2 − L)).
  [[nodiscard]] double sigma_factor() const noexcept;

  /// Starts at the measured pressures p (2 n, absolute Pa; non-finite entries: the model's own).
  void reset(std::span<const double> q, std::span<const double> p) noexcept;
  /// One period: predicts over dt with the held command u, then corrects with p (empty p: no
  /// pressures sensed, the prediction runs open loop and the innovations stay 0). Returns false
  /// (nothing changes, the innovations are 0) for a non-finite q, u or p.
  bool update(std::span<const double> q, std::span<const double> u, std::span<const double> p, double dt) noexcept;
  /// The predictor restarts from the measured pressures (after a gap in the samples).
  void resync(std::span<const double> p) noexcept;

  /// ν of chamber c (c = 2j: joint j's agonist, 2j + 1: its antagonist) [Pa].
  [[nodiscard]] double innovation(std::size_t c) const noexcept { return nu_[c]; }
  /// The corrected estimate P̂_k of chamber c [Pa, absolute].
  [[nodiscard]] double estimate(std::size_t c) const noexcept {
    return c % 2 == 0 ? obs_.p_ag(c / 2) : obs_.p_an(c / 2);
  }
  /// The predicted change P̂⁻_k − P̂_{k−1} of chamber c over the last period [Pa].
  [[nodiscard]] double predicted_change(std::size_t c) const noexcept { return dp_[c]; }
  /// Which chamber of joint j the valve connects to the supply over the last period: +1 the
  /// agonist, −1 the antagonist, 0 neither (spool within the overlap, or pressure regulators).
  [[nodiscard]] int supply_side(std::size_t j) const noexcept { return side_[j]; }

 private:
  ChamberObserver obs_;
  std::size_t n_;
  double L_;
  std::vector<double> nu_, dp_, before_;
  std::vector<int> side_;
};

}  // namespace pamctl::fdi
