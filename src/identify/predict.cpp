/// @file predict.cpp
/// Prediction with fixed parameters (predict.hpp, identify.hpp's predict).

#include "predict.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"

namespace pamctl::identify {

namespace detail {

bool use_fitted(const IdentifyConfig& cfg, const RunLog& log) {
  if (cfg.initial_pressures == InitialPressures::Fitted) return true;
  if (cfg.initial_pressures == InitialPressures::Logged) {
    if (!log.has_pressures())
      throw InputError(log.source +
                       ": initial_pressures: logged needs pressure columns (p_ag, p_an in the column map)");
    return false;
  }
  return !log.has_pressures();
}

void check_logs(const std::vector<RunLog>& logs, const IdentifyConfig& cfg) {
  for (const auto& l : logs) {
    if (l.n != cfg.base.joints.size())
      throw InputError(l.source + ": has " + std::to_string(l.n) + " joints (u1..u" + std::to_string(l.n) +
                       "), the rig model " + std::to_string(cfg.base.joints.size()));
    if (l.t.back() - l.t.front() < 0.05) throw InputError(l.source + ": shorter than 0.05 s: nothing to fit");
  }
}

void trajectories(const Fit& f, const RunLog& log, const IdentifyConfig& cfg, const std::vector<double>& theta,
                  std::vector<std::vector<double>>& q) {
  q.assign(log.n, std::vector<double>(log.rows(), std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t i = 0; i < f.segs.size(); ++i) {
    if (f.segs[i].log != &log) continue;
    std::vector<std::vector<double>> qs;
    if (!f.models[i]->run(cfg.base, cfg.parameters, theta.data(),
                          f.nuisance[i].empty() ? nullptr : f.nuisance[i].data(), nullptr, &qs))
      continue;  // diverged: stays NaN (counted as such by the RMSE)
    for (std::size_t j = 0; j < log.n; ++j)
      for (std::size_t k = 0; k < qs[j].size(); ++k) q[j][f.segs[i].a + k] = qs[j][k];
  }
}

std::vector<double> rmse(const RunLog& log, const std::vector<std::vector<double>>& q) {
  std::vector<double> out;
  for (std::size_t j = 0; j < log.n; ++j) {
    double s = 0;
    std::size_t c = 0;
    for (std::size_t k = 0; k < log.rows(); ++k) {
      const double e = q[j][k] - log.q[j][k];
      s += e * e;  // a diverged segment (NaN) makes the RMSE NaN: reported, never hidden
      ++c;
    }
    out.push_back(c ? std::sqrt(s / static_cast<double>(c)) : 0.0);
  }
  return out;
}

std::vector<std::vector<double>> predict_theta(const RunLog& log, const IdentifyConfig& cfg,
                                               const std::vector<double>& theta) {
  const bool fitted = use_fitted(cfg, log);
  ceres::Problem problem;
  std::vector<double> scale(cfg.parameters.size(), 1.0);
  std::vector<std::vector<double>> x(cfg.parameters.size());
  std::vector<double*> blocks;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    x[i] = {theta[i]};
    blocks.push_back(x[i].data());
  }
  Fit f;
  std::size_t m = 0;
  const std::vector<RunLog> one{log};
  build(f, one, cfg, fitted, fitted ? &problem : nullptr, blocks, scale, m);
  if (fitted) {
    for (auto* b : blocks) problem.SetParameterBlockConstant(b);
    ceres::Solver::Summary sum;
    ceres::Solve(solver_options(cfg.max_iterations), &problem, &sum);
    if (interrupt_requested()) throw Interrupted("identify interrupted");
  }
  std::vector<std::vector<double>> q;
  trajectories(f, one[0], cfg, theta, q);
  return q;
}

}  // namespace detail

std::vector<std::vector<double>> predict(const RunLog& log, const PamRigConfig& rig, const IdentifyConfig& cfg) {
  IdentifyConfig c = cfg;
  c.base = rig;
  c.parameters.clear();
  detail::check_logs({log}, c);
  return detail::predict_theta(log, c, {});
}

}  // namespace pamctl::identify
