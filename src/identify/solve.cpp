/// @file solve.cpp
/// The fit (identify.hpp's identify): the declared parameters scaled into Ceres blocks, the
/// solve (the nuisance pressures first when fitted, then everything), identifiability from the
/// Jacobian's columns and the covariance, and the errors of both models on the logs.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "pamctl/error.hpp"
#include "pamctl/identify/identify.hpp"
#include "pamctl/interrupt.hpp"
#include "predict.hpp"

namespace pamctl::identify {

using namespace detail;

namespace {

/// The declared parameters as Ceres sees them: one block x = value / scale each.
struct Blocks {
  std::vector<double> scale, theta0;
  std::vector<std::vector<double>> x;
  std::vector<double*> ptr;
};

/// Checks the logs; whether their initial pressures are fitted (the same for all of them).
bool check_inputs(const std::vector<RunLog>& logs, const IdentifyConfig& cfg, const std::vector<RunLog>& held_out) {
  if (logs.empty()) throw InputError("identify: no logs to fit");
  if (cfg.parameters.empty()) throw InputError(cfg.source + ": no parameters declared");
  check_logs(logs, cfg);
  check_logs(held_out, cfg);
  bool fitted = use_fitted(cfg, logs[0]);
  for (const auto& l : logs)
    if (use_fitted(cfg, l) != fitted)
      throw InputError(l.source + ": " + (fitted ? "has" : "has no") + " pressure columns, unlike " + logs[0].source +
                       "; fit logs of one kind together (or set initial_pressures: fitted)");
  return fitted;
}

Blocks scaled_blocks(const IdentifyConfig& cfg) {
  const std::size_t p = cfg.parameters.size();
  Blocks b;
  b.scale.resize(p);
  b.theta0.resize(p);
  b.x.resize(p);
  for (std::size_t i = 0; i < p; ++i) {
    const auto& s = cfg.parameters[i];
    b.theta0[i] = s.initial;
    b.scale[i] = s.initial != 0.0 ? std::abs(s.initial) : std::max(std::abs(s.max), std::abs(s.min));
    b.x[i] = {s.initial / b.scale[i]};
    b.ptr.push_back(b.x[i].data());
  }
  return b;
}

/// Builds the problem over every segment of `logs` and solves it; the estimates (unscaled).
std::vector<double> solve(ceres::Problem& problem, Fit& f, Blocks& b, const std::vector<RunLog>& logs,
                          const IdentifyConfig& cfg, IdentifyResult& res) {
  const std::size_t p = cfg.parameters.size();
  const bool fitted = res.pressures_fitted;
  auto& blocks = b.ptr;
  const auto& scale = b.scale;
  build(f, logs, cfg, fitted, &problem, blocks, scale, res.residuals);
  for (std::size_t i = 0; i < p; ++i) {
    problem.SetParameterLowerBound(blocks[i], 0, cfg.parameters[i].min / scale[i]);
    problem.SetParameterUpperBound(blocks[i], 0, cfg.parameters[i].max / scale[i]);
  }
  res.segments = f.segs.size();
  res.nuisance = fitted ? f.segs.size() * 2 * cfg.base.joints.size() : 0;

  // With fitted pressures: first the nuisance alone at the initial parameters (a start the
  // joint fit can work from), then everything.
  if (fitted) {
    for (auto* blk : blocks) problem.SetParameterBlockConstant(blk);
    ceres::Solver::Summary s0;
    ceres::Solve(solver_options(cfg.max_iterations), &problem, &s0);
    if (interrupt_requested()) throw Interrupted("identify interrupted");
    for (auto* blk : blocks) problem.SetParameterBlockVariable(blk);
  }
  ceres::Solver::Summary sum;
  ceres::Solve(solver_options(cfg.max_iterations), &problem, &sum);
  if (interrupt_requested()) throw Interrupted("identify interrupted");
  res.iterations = static_cast<int>(sum.iterations.size());
  res.initial_cost = sum.initial_cost;
  res.final_cost = sum.final_cost;
  res.termination = sum.message;
  res.usable = sum.IsSolutionUsable();
  const double dof = static_cast<double>(res.residuals) - static_cast<double>(p + res.nuisance);
  res.sigma2 = dof > 0 ? 2.0 * sum.final_cost / dof : std::numeric_limits<double>::quiet_NaN();

  std::vector<double> theta(p);
  for (std::size_t i = 0; i < p; ++i) theta[i] = b.x[i][0] * scale[i];
  return theta;
}

/// The norms of the Jacobian's columns of the declared parameters, and the largest of them.
std::vector<double> column_norms(ceres::Problem& problem, const Blocks& b, const Fit& f, std::size_t p,
                                 double& maxnorm) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = b.ptr;
  for (const auto& nv : f.nuisance)
    if (!nv.empty()) eo.parameter_blocks.push_back(const_cast<double*>(nv.data()));
  double cost = 0;
  ceres::CRSMatrix J;
  std::vector<double> colnorm(p, 0.0);
  if (problem.Evaluate(eo, &cost, nullptr, nullptr, &J)) {
    for (int r = 0; r < J.num_rows; ++r)
      for (int k = J.rows[static_cast<std::size_t>(r)]; k < J.rows[static_cast<std::size_t>(r) + 1]; ++k) {
        const int c = J.cols[static_cast<std::size_t>(k)];
        if (c < static_cast<int>(p))
          colnorm[static_cast<std::size_t>(c)] +=
              J.values[static_cast<std::size_t>(k)] * J.values[static_cast<std::size_t>(k)];
      }
  }
  maxnorm = 0;
  for (auto& c : colnorm) maxnorm = std::max(maxnorm, c = std::sqrt(c));
  return colnorm;
}

/// The estimates into res.parameters; a parameter without effect (a zero Jacobian column) is
/// marked, and held constant for the covariance. Returns which ones.
std::vector<bool> mark_no_effect(IdentifyResult& res, const IdentifyConfig& cfg, const std::vector<double>& theta,
                                 ceres::Problem& problem, const Blocks& b, const Fit& f) {
  const std::size_t p = cfg.parameters.size();
  const auto& blocks = b.ptr;
  double maxnorm = 0;
  const std::vector<double> colnorm = column_norms(problem, b, f, p, maxnorm);
  res.parameters.resize(p);
  std::vector<bool> no_effect(p, false);
  for (std::size_t i = 0; i < p; ++i) {
    auto& r = res.parameters[i];
    r.spec = cfg.parameters[i];
    r.estimate = theta[i];
    r.std_error = std::numeric_limits<double>::quiet_NaN();
    r.relative_std = std::numeric_limits<double>::quiet_NaN();
    const double span = r.spec.max - r.spec.min;
    r.at_bound = std::abs(theta[i] - r.spec.min) < 1e-6 * span || std::abs(theta[i] - r.spec.max) < 1e-6 * span;
    if (!(colnorm[i] > 1e-9 * std::max(maxnorm, 1e-300))) {
      no_effect[i] = true;
      r.note = "NOT identifiable: it has no effect on the fitted signals (its Jacobian column is zero)";
      problem.SetParameterBlockConstant(blocks[i]);
    }
  }
  return no_effect;
}

/// Standard errors from the covariance, and the verdict on each parameter.
void standard_errors(IdentifyResult& res, const IdentifyConfig& cfg, ceres::Problem& problem, const Blocks& b,
                     const std::vector<bool>& no_effect) {
  const std::size_t p = cfg.parameters.size();
  const auto& blocks = b.ptr;
  const auto& scale = b.scale;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = 1e-14;
  co.null_space_rank = 0;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t i = 0; i < p; ++i)
    if (!no_effect[i]) pairs.emplace_back(blocks[i], blocks[i]);
  bool cov_ok = !pairs.empty() && cov.Compute(pairs, &problem);
  res.covariance = pairs.empty() ? "no parameter has an effect on the fit"
                   : cov_ok      ? "ok"
                                 : "failed: the Jacobian of the remaining parameters (with the nuisance pressures) is "
                                   "rank-deficient or too ill-conditioned (reciprocal condition number below 1e-14)";
  for (std::size_t i = 0; i < p; ++i) {
    auto& r = res.parameters[i];
    if (no_effect[i]) continue;
    if (!cov_ok) {
      r.note =
          "NOT identifiable: the covariance could not be computed (rank-deficient Jacobian: this parameter and "
          "others have the same effect on the data)";
      continue;
    }
    double c = 0;
    cov.GetCovarianceBlock(blocks[i], blocks[i], &c);
    r.std_error = std::sqrt(std::max(0.0, c) * res.sigma2) * scale[i];
    r.relative_std = r.estimate != 0.0 ? r.std_error / std::abs(r.estimate) : std::numeric_limits<double>::infinity();
    if (!std::isfinite(r.relative_std) || r.relative_std > cfg.max_relative_std) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "NOT identifiable from these data: relative standard error %.3g %% above %.3g %%",
                    100.0 * r.relative_std, 100.0 * cfg.max_relative_std);
      r.note = buf;
    } else {
      r.identifiable = true;
      r.note = r.at_bound ? "identified, but at a bound (the bound, not the data, limits it)" : "identified";
    }
  }
}

/// Both models (initial and identified) on the training and the held-out logs.
void model_errors(IdentifyResult& res, const Fit& f, const std::vector<RunLog>& logs,
                  const std::vector<RunLog>& held_out, const IdentifyConfig& cfg, const std::vector<double>& theta,
                  const std::vector<double>& theta0) {
  const std::size_t p = cfg.parameters.size();
  res.initial = cfg.base;
  res.identified = cfg.base;
  for (std::size_t i = 0; i < p; ++i) {
    set_parameter(res.initial, cfg.parameters[i].name, theta0[i]);
    set_parameter(res.identified, cfg.parameters[i].name, theta[i]);
  }
  // Training error: identified with the fitted nuisance, initial model with its own nuisance fit.
  for (const auto& l : logs) {
    LogError e;
    e.log = l.source;
    trajectories(f, l, cfg, theta, e.q_identified);
    e.rmse_identified = rmse(l, e.q_identified);
    e.q_initial = predict_theta(l, cfg, theta0);
    e.rmse_initial = rmse(l, e.q_initial);
    res.fit.push_back(std::move(e));
  }
  for (const auto& l : held_out) {
    LogError e;
    e.log = l.source;
    e.q_identified = predict_theta(l, cfg, theta);
    e.rmse_identified = rmse(l, e.q_identified);
    e.q_initial = predict_theta(l, cfg, theta0);
    e.rmse_initial = rmse(l, e.q_initial);
    res.held_out.push_back(std::move(e));
  }
}

}  // namespace

IdentifyResult identify(const std::vector<RunLog>& logs, const IdentifyConfig& cfg,
                        const std::vector<RunLog>& held_out) {
  const auto t0 = std::chrono::steady_clock::now();
  IdentifyResult res;
  res.pressures_fitted = check_inputs(logs, cfg, held_out);
  Blocks b = scaled_blocks(cfg);
  ceres::Problem problem;
  Fit f;
  const std::vector<double> theta = solve(problem, f, b, logs, cfg, res);
  const std::vector<bool> no_effect = mark_no_effect(res, cfg, theta, problem, b, f);
  standard_errors(res, cfg, problem, b, no_effect);
  model_errors(res, f, logs, held_out, cfg, theta, b.theta0);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pamctl::identify
