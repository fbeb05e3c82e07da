#pragma once
/// @file model.hpp
/// The model of the fit (private to src/identify/): one segment simulated from its logged start
/// (SegmentModel), its Ceres cost (SegmentCost, numeric forward differences), every segment's
/// model and cost added to a problem (build), and the solver's options.

#include <ceres/ceres.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "pamctl/identify/identify.hpp"
#include "segments.hpp"

namespace pamctl::identify::detail {

/// The model of one segment: simulates and writes residuals (or the trajectory).
class SegmentModel {
 public:
  SegmentModel(const Segment& s, const IdentifyConfig& cfg, bool pressures_fitted, bool compare_p)
      : s_(s), cfg_(cfg), fitted_(pressures_fitted), compare_p_(compare_p) {}

  [[nodiscard]] std::size_t residual_count() const { return (s_.b - s_.a) * s_.log->n * (compare_p_ ? 3 : 1); }

  /// theta: the declared parameter values (unscaled); p0: 2n initial gauge pressures [bar] when
  /// fitted. Writes residuals (may be null) and/or q_out[j][k - a]. False when the rig is invalid
  /// or the simulation fails.
  bool run(const PamRigConfig& base, const std::vector<ParameterSpec>& specs, const double* theta, const double* p0,
           double* residuals, std::vector<std::vector<double>>* q_out) const;

 private:
  /// The state at the segment's first row: logged angles, fitted velocities, logged or fitted
  /// pressures, the spool at rest, the hysteresis elements rebuilt from the angles before.
  void initial_state(const PamRigConfig& rig, const PamArmPlant& plant, const double* p0, std::vector<double>& x) const;

  const Segment& s_;
  const IdentifyConfig& cfg_;
  bool fitted_, compare_p_;
};

/// Ceres functor: parameter blocks = one per declared parameter (scaled x = value / scale),
/// then the segment's nuisance pressures (2n, gauge bar) when fitted.
struct SegmentCost {
  const SegmentModel* model;
  const IdentifyConfig* cfg;
  const std::vector<double>* scale;
  bool fitted;
  bool operator()(double const* const* params, double* residuals) const {
    const std::size_t p = cfg->parameters.size();
    std::vector<double> theta(p);
    for (std::size_t i = 0; i < p; ++i) theta[i] = params[i][0] * (*scale)[i];
    return model->run(cfg->base, cfg->parameters, theta.data(), fitted ? params[p] : nullptr, residuals, nullptr);
  }
};

struct Fit {
  std::vector<Segment> segs;
  std::vector<std::unique_ptr<SegmentModel>> models;
  std::vector<std::vector<double>> nuisance;  ///< per segment 2n
};

/// Builds segments and models for `logs`; adds residual blocks to `problem` over `blocks`.
void build(Fit& f, const std::vector<RunLog>& logs, const IdentifyConfig& cfg, bool fitted, ceres::Problem* problem,
           std::vector<double*>& blocks, const std::vector<double>& scale, std::size_t& residuals);

/// Levenberg–Marquardt with dense QR, silent, ended early by SIGINT/SIGTERM (interrupt.hpp).
ceres::Solver::Options solver_options(int iterations);

}  // namespace pamctl::identify::detail
