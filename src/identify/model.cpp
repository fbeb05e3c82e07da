/// @file model.cpp
/// The model of the fit (model.hpp): segment simulation (RK4 with the logged volts held over
/// each sample), the Ceres cost and problem, the solver's options.

#include "model.hpp"

#include <algorithm>
#include <cmath>

#include "pamctl/interrupt.hpp"

namespace pamctl::identify::detail {

bool SegmentModel::run(const PamRigConfig& base, const std::vector<ParameterSpec>& specs, const double* theta,
                       const double* p0, double* residuals, std::vector<std::vector<double>>* q_out) const {
  PamRigConfig rig = base;
  for (std::size_t i = 0; i < specs.size(); ++i) set_parameter(rig, specs[i].name, theta[i]);
  rig.initial_mode = InitialPressure::Equal;
  rig.disturbances.clear();
  rig.q0.assign(rig.joints.size(), 0.0);
  rig.dq0.assign(rig.joints.size(), 0.0);
  std::unique_ptr<PamArmPlant> plant;
  try {
    plant = std::make_unique<PamArmPlant>(rig);
  } catch (const std::exception&) {
    return false;
  }
  const RunLog& L = *s_.log;
  const std::size_t n = L.n, S = plant->state_size();
  if (plant->dof() != n) return false;
  std::vector<double> x(S, 0.0), k1(S), k2(S), k3(S), k4(S), xt(S), u(n);
  initial_state(rig, *plant, p0, x);
  if (q_out) q_out->assign(n, std::vector<double>(s_.b - s_.a, 0.0));
  const std::size_t per = n * (compare_p_ ? 3 : 1);
  for (std::size_t k = s_.a; k < s_.b; ++k) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!std::isfinite(x[j])) return false;
      if (q_out) (*q_out)[j][k - s_.a] = x[j];
      if (residuals) {
        double* r = residuals + (k - s_.a) * per;
        r[j] = (x[j] - L.q[j][k]) / cfg_.weight_q;
        if (compare_p_) {
          const std::size_t o = plant->offset(j);
          r[n + 2 * j] = (x[o] - L.pag[j][k]) / cfg_.weight_p;
          r[n + 2 * j + 1] = (x[o + 1] - L.pan[j][k]) / cfg_.weight_p;
        }
      }
    }
    if (k + 1 == s_.b) break;
    for (std::size_t j = 0; j < n; ++j) u[j] = L.u[j][k];
    const double h = (L.t[k + 1] - L.t[k]) / static_cast<double>(cfg_.substeps);
    double t = L.t[k];
    for (int sub = 0; sub < cfg_.substeps; ++sub, t += h) {
      plant->derivative(t, x, u, k1);
      for (std::size_t i = 0; i < S; ++i) xt[i] = x[i] + 0.5 * h * k1[i];
      plant->derivative(t + 0.5 * h, xt, u, k2);
      for (std::size_t i = 0; i < S; ++i) xt[i] = x[i] + 0.5 * h * k2[i];
      plant->derivative(t + 0.5 * h, xt, u, k3);
      for (std::size_t i = 0; i < S; ++i) xt[i] = x[i] + h * k3[i];
      plant->derivative(t + h, xt, u, k4);
      for (std::size_t i = 0; i < S; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    if (std::abs(x[0]) > 1e3) return false;
  }
  return true;
}

void SegmentModel::initial_state(const PamRigConfig& rig, const PamArmPlant& plant, const double* p0,
                                 std::vector<double>& x) const {
  const RunLog& L = *s_.log;
  const std::size_t n = L.n;
  const double patm = rig.atmospheric_pressure;
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = L.q[j][s_.a];
    x[n + j] = s_.dq0[j];
    const std::size_t o = plant.offset(j);
    if (fitted_) {
      x[o] = patm + p0[2 * j] * 1e5;
      x[o + 1] = patm + p0[2 * j + 1] * 1e5;
    } else {
      x[o] = L.pag[j][s_.a];
      x[o + 1] = L.pan[j][s_.a];
    }
    const auto& V = rig.joints[j].valve;
    const double uc = std::clamp(L.u[j][s_.a], V.u_min, V.u_max) - V.u_centre;
    double sp = uc >= 0.0 ? uc / (V.u_max - V.u_centre) : uc / (V.u_centre - V.u_min);
    if (V.invert) sp = -sp;
    x[o + 2] = sp;  // the spool at rest at the first command
    // Hysteresis elements: their state depends on the contraction history only (ż = ε̇ (1 − …)),
    // so it is rebuilt from the logged angles before the segment, in steps of ε.
    const std::size_t N = plant.hysteresis_elements(j);
    if (N > 0) {
      const pam::MaxwellSlip slip(rig.joints[j].hysteresis);
      const double g = rig.joints[j].pulley_radius / plant.muscle(j).l0;
      double* z_ag = x.data() + o + 3;
      double* z_an = z_ag + N;
      std::vector<double> dz(N);
      for (std::size_t k = 0; k < s_.a; ++k) {
        const double de = g * (L.q[j][k + 1] - L.q[j][k]);
        slip.rates(z_ag, de, dz.data());
        for (std::size_t i = 0; i < N; ++i) z_ag[i] += dz[i];
        slip.rates(z_an, -de, dz.data());
        for (std::size_t i = 0; i < N; ++i) z_an[i] += dz[i];
      }
    }
  }
}

/// Builds segments and models for `logs`; adds residual blocks to `problem` over `blocks`.
void build(Fit& f, const std::vector<RunLog>& logs, const IdentifyConfig& cfg, bool fitted, ceres::Problem* problem,
           std::vector<double*>& blocks, const std::vector<double>& scale, std::size_t& residuals) {
  for (const auto& l : logs) {
    auto s = segments_of(l, cfg);
    for (auto& x : s) f.segs.push_back(std::move(x));
  }
  f.nuisance.assign(f.segs.size(), {});
  for (std::size_t i = 0; i < f.segs.size(); ++i) {
    const Segment& s = f.segs[i];
    const bool compare_p = cfg.fit_pressures && s.log->has_pressures();
    f.models.push_back(std::make_unique<SegmentModel>(s, cfg, fitted, compare_p));
    const std::size_t m = f.models.back()->residual_count();
    residuals += m;
    if (fitted)
      f.nuisance[i].assign(2 * s.log->n, std::clamp(cfg.base.initial_pressure, 0.0, cfg.base.supply_pressure) / 1e5);
    if (!problem) continue;
    ceres::NumericDiffOptions nd;
    nd.relative_step_size = 1e-6;
    auto* cost = new ceres::DynamicNumericDiffCostFunction<SegmentCost, ceres::FORWARD>(
        new SegmentCost{f.models.back().get(), &cfg, &scale, fitted}, ceres::TAKE_OWNERSHIP, nd);
    std::vector<double*> pb = blocks;
    for (std::size_t k = 0; k < blocks.size(); ++k) cost->AddParameterBlock(1);
    if (fitted) {
      cost->AddParameterBlock(static_cast<int>(2 * s.log->n));
      pb.push_back(f.nuisance[i].data());
    }
    cost->SetNumResiduals(static_cast<int>(m));
    problem->AddResidualBlock(cost, nullptr, pb);
    if (fitted) {
      const double top = cfg.base.supply_pressure / 1e5;
      for (int k = 0; k < static_cast<int>(2 * s.log->n); ++k) {
        problem->SetParameterLowerBound(f.nuisance[i].data(), k, 0.0);
        problem->SetParameterUpperBound(f.nuisance[i].data(), k, top);
      }
    }
  }
}

namespace {

/// Ends a solve at the next iteration when SIGINT/SIGTERM asked the work to stop (interrupt.hpp).
struct InterruptCallback final : ceres::IterationCallback {
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupt_requested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

}  // namespace

ceres::Solver::Options solver_options(int iterations) {
  static InterruptCallback interrupt;
  ceres::Solver::Options o;
  o.callbacks.push_back(&interrupt);
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = iterations;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.function_tolerance = 1e-8;
  o.parameter_tolerance = 1e-8;
  o.gradient_tolerance = 1e-10;
  return o;
}

}  // namespace pamctl::identify::detail
