/// @file identify.cpp
/// Segment-wise output-error fitting of the PAM rig (identify.hpp) with Ceres.

#include "pamctl/identify/identify.hpp"

#include <ceres/ceres.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/config_reader.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::identify {

// ---- the parameters -------------------------------------------------------------------

namespace {

struct Accessor {
  const char* name;
  const char* unit;
  double* (*at)(PamRigConfig&, std::size_t joint);  ///< joint ignored for rig-level values
  bool per_joint;
};

const std::vector<Accessor>& accessors() {
  static const std::vector<Accessor> a{
      {"muscle.force_scale", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.force_scale; }, true},
      {"muscle.alpha0_deg", "deg", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.alpha0_deg; }, true},
      {"muscle.eps_max", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.eps_max; }, true},
      {"muscle.r0", "m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.r0; }, true},
      {"muscle.dead_volume", "m^3", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].muscle.dead_volume; },
       true},
      {"valve.sonic_conductance", "m^3/(s Pa)",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.sonic_conductance; }, true},
      {"valve.critical_ratio", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.critical_ratio; },
       true},
      {"valve.dead_band", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.dead_band; }, true},
      {"valve.bandwidth", "Hz", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.bandwidth_hz; }, true},
      {"valve.leakage_conductance", "m^3/(s Pa)",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].valve.leakage_conductance; }, true},
      {"friction.coulomb", "N m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.coulomb; }, true},
      {"friction.stiction", "N m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.stiction; }, true},
      {"friction.stribeck_velocity", "rad/s",
       [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.stribeck_velocity; }, true},
      {"friction.viscous", "N m s/rad", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].friction.viscous; },
       true},
      {"hysteresis.width", "N", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].hysteresis.width; }, true},
      {"hysteresis.slip_range", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].hysteresis.slip_range; },
       true},
      {"pulley_radius", "m", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].pulley_radius; }, true},
      {"kappa0", "", [](PamRigConfig& r, std::size_t j) { return &r.joints[j].kappa0; }, true},
      {"P1", "kg m^2", [](PamRigConfig& r, std::size_t) { return &r.arm.P1; }, false},
      {"P2", "kg m^2", [](PamRigConfig& r, std::size_t) { return &r.arm.P2; }, false},
      {"payload", "kg", [](PamRigConfig& r, std::size_t) { return &r.payload; }, false},
      {"polytropic_index", "", [](PamRigConfig& r, std::size_t) { return &r.polytropic_index; }, false},
  };
  return a;
}

const Accessor* find_accessor(const std::string& name) {
  for (const auto& a : accessors())
    if (name == a.name) return &a;
  return nullptr;
}

std::string parameter_list() {
  std::string s;
  for (const auto& a : accessors()) s += (s.empty() ? "" : ", ") + std::string(a.name);
  return s;
}

}  // namespace

const std::vector<ParameterInfo>& fittable_parameters() {
  static const std::vector<ParameterInfo> v = [] {
    std::vector<ParameterInfo> out;
    for (const auto& a : accessors()) out.push_back({a.name, a.unit});
    return out;
  }();
  return v;
}

double parameter_value(const PamRigConfig& rig, const std::string& name) {
  const Accessor* a = find_accessor(name);
  if (!a) throw std::invalid_argument("unknown parameter " + name);
  return *a->at(const_cast<PamRigConfig&>(rig), 0);
}

void set_parameter(PamRigConfig& rig, const std::string& name, double value) {
  const Accessor* a = find_accessor(name);
  if (!a) throw std::invalid_argument("unknown parameter " + name);
  if (!a->per_joint) {
    *a->at(rig, 0) = value;
    return;
  }
  for (std::size_t j = 0; j < rig.joints.size(); ++j) *a->at(rig, j) = value;
}

// ---- the declaration ------------------------------------------------------------------

IdentifyConfig parse_identify_config(const std::string& yaml_text, const std::string& source,
                                     const std::filesystem::path& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  if (!root || !root.IsMap()) throw InputError(source + ": an identification file is a YAML mapping with parameters:");
  IdentifyConfig c;
  c.source = source;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff);
  const std::string base = top.text("base", "");
  if (base.empty()) {
    c.base = parse_scenario("plant: {type: pam-rig}\n", "<built-in pam-rig>").plant.rig;
  } else {
    const std::filesystem::path p =
        std::filesystem::path(base).is_absolute() ? std::filesystem::path(base) : base_dir / base;
    const Scenario s = load_scenario(p);
    if (s.plant.type != "pam-rig")
      top.fail("base", "the scenario " + p.string() + " has plant type " + s.plant.type + ", not pam-rig");
    c.base = s.plant.rig;
    c.base_source = "the plant section of " + p.string();
  }
  c.segment = top.number("segment", c.segment, Range::positive());
  c.substeps = static_cast<int>(top.integer("substeps", c.substeps, 1, 50));
  c.velocity_window = top.number("velocity_window", c.velocity_window, Range::positive());
  const std::string ip = top.choice("initial_pressures", "auto", {"auto", "logged", "fitted"});
  c.initial_pressures = ip == "logged"   ? InitialPressures::Logged
                        : ip == "fitted" ? InitialPressures::Fitted
                                         : InitialPressures::Auto;
  c.fit_pressures = top.boolean("fit_pressures", c.fit_pressures);
  c.weight_q = top.number("weight_q", c.weight_q, Range::positive());
  c.weight_p = top.number("weight_p", c.weight_p, Range::positive());
  c.max_iterations = static_cast<int>(top.integer("max_iterations", c.max_iterations, 1, 10000));
  c.max_relative_std = top.number("max_relative_std", c.max_relative_std, Range::positive());
  if (!root["parameters"] || !root["parameters"].IsMap() || root["parameters"].size() == 0)
    top.fail("parameters",
             "expected a mapping of parameter names to {min, max[, initial]}, e.g. parameters: "
             "{muscle.force_scale: {min: 0.5, max: 1.5}}; parameters: " +
                 parameter_list());
  ConfigSection ps = top.section("parameters");
  for (const auto& kv : root["parameters"]) {
    const std::string name = kv.first.as<std::string>();
    if (!find_accessor(name)) ps.fail(name, "not a fittable parameter (allowed: " + parameter_list() + ")");
    if (c.parameters.size() == 32) ps.fail(name, "at most 32 parameters");
    ConfigSection p = ps.section(name);
    ParameterSpec s;
    s.name = name;
    const double base_value = parameter_value(c.base, name);
    s.min = p.number("min", 0.0, Range::any());
    s.max = p.number("max", 0.0, Range::any());
    if (!p.has("min") || !p.has("max"))
      p.fail(p.has("min") ? "max" : "min", "every parameter needs min and max bounds");
    if (!(s.max > s.min)) p.fail("max", "must be above min (" + number_text(s.min) + ")");
    s.initial = p.number("initial", std::clamp(base_value, s.min, s.max), Range::closed(s.min, s.max));
    p.finish();
    for (const auto& q : c.parameters)
      if (q.name == name) ps.fail(name, "given twice");
    c.parameters.push_back(s);
  }
  top.finish();
  // Every start value must make a valid rig.
  PamRigConfig probe = c.base;
  for (const auto& s : c.parameters) set_parameter(probe, s.name, s.initial);
  try {
    probe.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(source + ": the initial values make an invalid rig: " + e.what());
  }
  return c;
}

IdentifyConfig read_identify_config(const std::filesystem::path& file) {
  // A regular file of at most 1 MiB, without NUL bytes (read_text_input names the file otherwise).
  return parse_identify_config(read_text_input(file, "identification file", 1u << 20), file.string(),
                               file.parent_path().empty() ? "." : file.parent_path());
}

// ---- simulation of segments -----------------------------------------------------------

namespace {

struct Segment {
  const RunLog* log = nullptr;
  std::size_t a = 0, b = 0;  ///< rows [a, b)
  std::vector<double> dq0;   ///< initial velocity per joint
};

double slope(const std::vector<double>& t, const std::vector<double>& q, std::size_t a, double window) {
  std::size_t lo = a, hi = a;
  while (lo > 0 && t[a] - t[lo - 1] <= window) --lo;
  while (hi + 1 < t.size() && t[hi + 1] - t[a] <= window) ++hi;
  if (hi == lo) {
    if (hi + 1 < t.size())
      ++hi;
    else if (lo > 0)
      --lo;
  }
  double mt = 0, mq = 0;
  const double n = static_cast<double>(hi - lo + 1);
  for (std::size_t i = lo; i <= hi; ++i) mt += t[i], mq += q[i];
  mt /= n;
  mq /= n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = lo; i <= hi; ++i) sxy += (t[i] - mt) * (q[i] - mq), sxx += (t[i] - mt) * (t[i] - mt);
  return sxx > 0 ? sxy / sxx : 0.0;
}

std::vector<Segment> segments_of(const RunLog& log, const IdentifyConfig& cfg) {
  std::vector<Segment> out;
  std::size_t a = 0;
  const std::size_t N = log.rows();
  while (a + 1 < N) {
    std::size_t b = a + 1;
    while (b < N && log.t[b] - log.t[a] < cfg.segment) ++b;
    // A short remainder (under half a segment) joins this segment.
    if (b < N && log.t[N - 1] - log.t[b] < 0.5 * cfg.segment) b = N;
    Segment s;
    s.log = &log;
    s.a = a;
    s.b = b;
    for (std::size_t j = 0; j < log.n; ++j) s.dq0.push_back(slope(log.t, log.q[j], a, cfg.velocity_window));
    out.push_back(std::move(s));
    a = b;
  }
  return out;
}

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
           double* residuals, std::vector<std::vector<double>>* q_out) const {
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
    const double patm = rig.atmospheric_pressure;
    for (std::size_t j = 0; j < n; ++j) {
      x[j] = L.q[j][s_.a];
      x[n + j] = s_.dq0[j];
      const std::size_t o = plant->offset(j);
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
      const std::size_t N = plant->hysteresis_elements(j);
      if (N > 0) {
        const pam::MaxwellSlip slip(rig.joints[j].hysteresis);
        const double g = rig.joints[j].pulley_radius / plant->muscle(j).l0;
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

 private:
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

/// Ends a solve at the next iteration when SIGINT/SIGTERM asked the work to stop (interrupt.hpp).
struct InterruptCallback final : ceres::IterationCallback {
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupt_requested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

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

/// Segment-wise trajectories of a fit's segments into q[j][k] of `log` (rows in order).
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

/// The segment-wise prediction of `log` with fixed parameters theta (nuisance pressures fitted
/// per segment when the log has none).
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

}  // namespace

std::vector<std::vector<double>> predict(const RunLog& log, const PamRigConfig& rig, const IdentifyConfig& cfg) {
  IdentifyConfig c = cfg;
  c.base = rig;
  c.parameters.clear();
  check_logs({log}, c);
  return predict_theta(log, c, {});
}

// ---- the fit --------------------------------------------------------------------------

IdentifyResult identify(const std::vector<RunLog>& logs, const IdentifyConfig& cfg,
                        const std::vector<RunLog>& held_out) {
  const auto t0 = std::chrono::steady_clock::now();
  if (logs.empty()) throw InputError("identify: no logs to fit");
  if (cfg.parameters.empty()) throw InputError(cfg.source + ": no parameters declared");
  check_logs(logs, cfg);
  check_logs(held_out, cfg);
  bool fitted = use_fitted(cfg, logs[0]);
  for (const auto& l : logs)
    if (use_fitted(cfg, l) != fitted)
      throw InputError(l.source + ": " + (fitted ? "has" : "has no") + " pressure columns, unlike " + logs[0].source +
                       "; fit logs of one kind together (or set initial_pressures: fitted)");
  const std::size_t p = cfg.parameters.size();
  IdentifyResult res;
  res.pressures_fitted = fitted;

  std::vector<double> scale(p), theta0(p);
  std::vector<std::vector<double>> x(p);
  std::vector<double*> blocks;
  for (std::size_t i = 0; i < p; ++i) {
    const auto& s = cfg.parameters[i];
    theta0[i] = s.initial;
    scale[i] = s.initial != 0.0 ? std::abs(s.initial) : std::max(std::abs(s.max), std::abs(s.min));
    x[i] = {s.initial / scale[i]};
    blocks.push_back(x[i].data());
  }
  ceres::Problem problem;
  Fit f;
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
    for (auto* b : blocks) problem.SetParameterBlockConstant(b);
    ceres::Solver::Summary s0;
    ceres::Solve(solver_options(cfg.max_iterations), &problem, &s0);
    if (interrupt_requested()) throw Interrupted("identify interrupted");
    for (auto* b : blocks) problem.SetParameterBlockVariable(b);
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
  for (std::size_t i = 0; i < p; ++i) theta[i] = x[i][0] * scale[i];

  // Identifiability: Jacobian columns of the declared parameters.
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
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
  double maxnorm = 0;
  for (auto& c : colnorm) maxnorm = std::max(maxnorm, c = std::sqrt(c));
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
      char b[160];
      std::snprintf(b, sizeof b, "NOT identifiable from these data: relative standard error %.3g %% above %.3g %%",
                    100.0 * r.relative_std, 100.0 * cfg.max_relative_std);
      r.note = b;
    } else {
      r.identifiable = true;
      r.note = r.at_bound ? "identified, but at a bound (the bound, not the data, limits it)" : "identified";
    }
  }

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
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pamctl::identify
