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
#include "pamctl/fdi/isolation.hpp"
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

  /// The one-step hypotheses of the isolation (docs/fault-diagnosis.md "Isolation"). While on,
  /// each update() with pressures also predicts every chamber one period on from the pressures
  /// *measured* at the last sample (not the filtered estimate: no lag, whatever L is), from the
  /// predictor's spool and angles, under three models:
  ///
  ///   Φ_nom   the nominal rig                      r_c  = P_k,c − Φ_nom,c        (raw())
  ///   Φ_lost  the supply at a share of its gauge   h^s_c = Φ_lost,c − Φ_nom,c    (lost_delta(c, i):
  ///           pressure (isolation.hpp kSupplyLevels)                               level i)
  ///   Φ_v,j   joint j's valve shut (command at     h^v_c = Φ_v,c − Φ_nom,c       (valve_delta(): the
  ///           its centre; flow valves only)                                          chambers of j)
  ///
  /// so a lost supply shows as r ≈ α h^s on every chamber (α ≤ 1 for a partial loss), a valve
  /// passing a share of its flow as r ≈ β h^v on its joint's two chambers, a hole in a muscle as
  /// r < 0 on that chamber alone. Off by default: n + 5 more predictions per sample (the nominal,
  /// kSupplyHypotheses supplies, n valves).
  void set_hypotheses(bool on) noexcept { hyp_on_ = on; }
  /// Whether the last update() computed them (on, pressures sensed now and at the last sample).
  [[nodiscard]] bool hypotheses_valid() const noexcept { return hyp_valid_; }
  [[nodiscard]] double raw(std::size_t c) const noexcept { return raw_[c]; }
  [[nodiscard]] double lost_delta(std::size_t c, std::size_t i) const noexcept { return h_lost_[i * 2 * n_ + c]; }
  /// The kSupplyHypotheses deltas of chamber c, in a row (ChamberEvidence::add).
  void lost_deltas(std::size_t c, double* out) const noexcept {
    for (std::size_t i = 0; i < kSupplyHypotheses; ++i) out[i] = lost_delta(c, i);
  }
  [[nodiscard]] double valve_delta(std::size_t c) const noexcept { return h_valve_[c]; }

 private:
  // One hypothesis: o takes the predictor's state and the last measured pressures, advances with
  // u over dt; its chambers' pressures into out (2 n). False when the advance fails.
  bool predict(ChamberObserver& o, std::span<const double> q, std::span<const double> u, double dt,
               std::vector<double>& out) noexcept;
  void hypotheses(std::span<const double> q, std::span<const double> u, double dt) noexcept;

  ChamberObserver obs_, hyp_;
  std::vector<ChamberObserver> lost_;  // one per kSupplyLevels
  std::size_t n_;
  double L_;
  std::vector<double> nu_, dp_, before_;
  std::vector<int> side_;
  bool hyp_on_ = false, hyp_valid_ = false, have_prev_ = false;
  std::vector<double> p_prev_, p_nom_, p_lost_, p_valve_, p_tmp_, u_mod_, raw_, h_lost_, h_valve_;
};

}  // namespace pamctl::fdi
