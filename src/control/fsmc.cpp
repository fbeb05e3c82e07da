#include "pamctl/control/fsmc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace pamctl {

namespace {
fuzzy::InputPartition triangular_partition(int k) {
  static const char* names7[] = {"NB", "NM", "NS", "ZE", "PS", "PM", "PB"};
  const double half = 0.5 * (k - 1);
  std::vector<fuzzy::MembershipFunction> mfs;
  for (int a = 0; a < k; ++a) {
    const double c = (a - half) / half, w = 1.0 / half;
    fuzzy::MembershipFunction mf;
    mf.name = k == 7 ? names7[a] : "A" + std::to_string(a);
    mf.shape = fuzzy::MfShape::Triangular;
    mf.p = {a == 0 ? -1.0 : c - w, c, a == k - 1 ? 1.0 : c + w};
    mfs.push_back(mf);
  }
  return fuzzy::InputPartition(std::move(mfs));
}

std::size_t input_count(const FsmcConfig& c) {
  return c.inputs == FsmcInputs::SurfacePair ? 2u : 2u * static_cast<std::size_t>(c.lambda.size());
}

double sat1(double x) noexcept { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }
}  // namespace

FuzzySlidingModeController::FuzzySlidingModeController(const FsmcConfig& c)
    : Controller(c.lambda), c_(c), basis_([&] {
        if (c.mfs < 3 || c.mfs % 2 == 0 || c.mfs > 15)
          throw std::invalid_argument("fsmc: mfs must be odd and in [3, 15]");
        return fuzzy::GridBasis(std::vector<fuzzy::InputPartition>(input_count(c), triangular_partition(c.mfs)));
      }()) {
  const Eigen::Index n = c_.lambda.size();
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("fsmc: ") + what);
  };
  need(n >= 1 && (c_.lambda.array() > 0).all(), "lambda must be > 0, one per joint");
  need(c_.G_u.size() == n && (c_.G_u.array() > 0).all(), "G_u must be > 0, one per joint");
  need(c_.G_s > 0 && c_.G_ds > 0 && c_.G_e > 0 && c_.G_de > 0, "input gains must be > 0");
  need(c_.ds_cutoff_hz > 0, "ds_cutoff must be > 0");
  need(c_.eta >= 0 && c_.W_s >= 0 && c_.W_s <= 1, "eta >= 0 and W_s in [0, 1]");
  need(c_.delay >= 0 && c_.delay <= 1000, "delay must be in [0, 1000] samples");
  need(c_.dead_zone >= 0 && c_.gamma_eta >= 0 && c_.gamma_W >= 0, "dead_zone and adaptation gains must be >= 0");
  need(c_.eta_min >= 0 && c_.eta_max >= c_.eta_min, "0 <= eta_min <= eta_max");
  robust_ = RobustAdaptation(c_.adaptation, n);  // throws ParamError at adaptation.<key>
  s_scale_ = Eigen::VectorXd::Constant(n, c_.G_s);
  ws_ = basis_.make_workspace();
  const auto R = static_cast<Eigen::Index>(basis_.rule_count());
  const std::size_t slots = static_cast<std::size_t>(c_.delay) + 1;
  // With e-de-all every joint sees the same inputs: one firing vector serves all joints.
  const std::size_t hist_sets = c_.inputs == FsmcInputs::AllJointErrors ? 1 : static_cast<std::size_t>(n);
  U_.assign(static_cast<std::size_t>(n), Eigen::VectorXd::Zero(R));
  hist_.assign(hist_sets, std::vector<Eigen::VectorXd>(slots, Eigen::VectorXd::Zero(R)));
  sn_hist_.assign(static_cast<std::size_t>(n), std::vector<double>(slots, 0.0));
  dsn_hist_.assign(static_cast<std::size_t>(n), std::vector<double>(slots, 0.0));
  for (auto* v : {&e_, &de_, &s_prev_, &ds_, &sn_, &dsn_, &eta_, &Ws_, &uf_, &tau_, &p_}) *v = Eigen::VectorXd::Zero(n);
  x_.assign(basis_.inputs(), 0.0);
  init_tables();
  U0_ = U_;
  for (Eigen::Index j = 0; j < n; ++j) internal_names_.push_back("uf" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < n; ++j) internal_names_.push_back("ds" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < n; ++j) internal_names_.push_back("eta" + std::to_string(j + 1));
  for (Eigen::Index j = 0; j < n; ++j) internal_names_.push_back("Ws" + std::to_string(j + 1));
}

std::string_view FuzzySlidingModeController::name() const noexcept {
  switch (c_.mode) {
    case FsmcMode::Static:
      return "fsmc";
    case FsmcMode::SelfOrganizing:
      return "sofsmc";
    case FsmcMode::Adaptive:
      return "asofsmc";
  }
  return "fsmc";
}

void FuzzySlidingModeController::init_tables() {
  const double half = 0.5 * (c_.mfs - 1);
  for (std::size_t j = 0; j < U_.size(); ++j) {
    auto& U = U_[j];
    if (!c_.warm_start) {
      U.setZero();
      continue;
    }
    const std::size_t is = c_.inputs == FsmcInputs::SurfacePair ? 0 : 2 * j;
    for (Eigen::Index l = 0; l < U.size(); ++l) {
      const auto a = static_cast<double>(basis_.mf_index(static_cast<std::size_t>(l), is));
      const auto b = static_cast<double>(basis_.mf_index(static_cast<std::size_t>(l), is + 1));
      U[l] = -sat1((a + b - 2.0 * half) / half);
    }
  }
}

void FuzzySlidingModeController::reset(const Measurement& m, const ReferenceSample& r) {
  compute_surface(m, r, e_, de_);
  init_tables();
  s_prev_ = s_;
  ds_.setZero();
  eta_.setConstant(c_.eta);
  Ws_.setConstant(c_.W_s);
  robust_.resolve(sensing_noise(), lambda_, s_scale_);
  head_ = 0;
  filled_ = 0;
  started_ = false;
}

void FuzzySlidingModeController::inputs_of(std::size_t j, double* x) const noexcept {
  if (c_.inputs == FsmcInputs::SurfacePair) {
    x[0] = sn_[static_cast<Eigen::Index>(j)];
    x[1] = dsn_[static_cast<Eigen::Index>(j)];
    return;
  }
  for (Eigen::Index i = 0; i < e_.size(); ++i) {
    x[2 * i] = sat1(c_.G_e * e_[i]);
    x[2 * i + 1] = sat1(c_.G_de * de_[i]);
  }
}

ControlStatus FuzzySlidingModeController::update(double /*t*/, double dt_period, const Measurement& m,
                                                 const ReferenceSample& r, VecRef u) noexcept {
  compute_surface(m, r, e_, de_);
  const Eigen::Index n = s_.size();
  const double dt = started_ ? dt_period : 0.0;  // no previous s at the first sample
  // ṡ: backward difference through a first-order low-pass, discretised by backward Euler:
  // a = dt/(τ + dt) (fuzzy-CMAC uses the exact ZOH factor 1 − e^{−dt/τ}; at 1 kHz and 20 Hz they
  // are 0.112 and 0.118). Kept: the FSMC family's documented results (Table 2, rig-robustness.md) use it.
  if (dt > 0) {
    const double tau = 1.0 / (2.0 * std::numbers::pi * c_.ds_cutoff_hz);
    const double a = dt / (tau + dt);
    for (Eigen::Index j = 0; j < n; ++j) ds_[j] += a * ((s_[j] - s_prev_[j]) / dt - ds_[j]);
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    sn_[j] = sat1(c_.G_s * s_[j]);
    dsn_[j] = sat1(c_.G_ds * ds_[j]);
  }
  const std::size_t slots = static_cast<std::size_t>(c_.delay) + 1;
  const std::size_t slot = head_;               // sample k
  const std::size_t old = (head_ + 1) % slots;  // sample k − d (same slot when d = 0)
  const bool have_old = filled_ >= static_cast<std::size_t>(c_.delay);
  const std::size_t old_slot = c_.delay == 0 ? slot : old;

  for (std::size_t j = 0; j < static_cast<std::size_t>(n); ++j) {
    const auto J = static_cast<Eigen::Index>(j);
    auto& xi = hist_[c_.inputs == FsmcInputs::AllJointErrors ? 0 : j][slot];
    if (j == 0 || c_.inputs == FsmcInputs::SurfacePair) {
      inputs_of(j, x_.data());
      const double fired = basis_.eval(x_, std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws_);
      if (!(fired > 0.0)) return ControlStatus::InputOutOfRange;
    }
    sn_hist_[j][slot] = sn_[J];
    dsn_hist_[j][slot] = dsn_[J];
    const bool learns = c_.mode != FsmcMode::Static && !adaptation_frozen();
    // Leakage toward the initial values (robust_adaptation.hpp), before this sample's correction.
    if (const double a = learns && robust_.leaks() ? robust_.leak_factor(dt, std::abs(sn_[J])) : 1.0; a < 1.0) {
      U_[j] = U0_[j] + a * (U_[j] - U0_[j]);
      if (c_.mode == FsmcMode::Adaptive) {
        eta_[J] = c_.eta + a * (eta_[J] - c_.eta);
        Ws_[J] = c_.W_s + a * (Ws_[J] - c_.W_s);
      }
    }
    // Self-organising correction of the rules that fired d samples ago; with a robust dead zone
    // s_n(k) enters as s_Δ (s_n itself without one).
    if (learns && have_old && std::abs(sn_[J]) >= c_.dead_zone && !robust_.inside(J, sn_[J])) {
      const double sd = robust_.dead_zone(J, sn_[J]);
      const auto& xi_old = hist_[c_.inputs == FsmcInputs::AllJointErrors ? 0 : j][old_slot];
      p_[J] = Ws_[J] * sd + (1.0 - Ws_[J]) * dsn_[J];
      U_[j] = (U_[j] - (eta_[J] * p_[J]) * xi_old).cwiseMax(-1.0).cwiseMin(1.0);
      if (c_.mode == FsmcMode::Adaptive) {
        const double sn_old = sn_hist_[j][old_slot], dsn_old = dsn_hist_[j][old_slot];
        const double p_old = Ws_[J] * sn_old + (1.0 - Ws_[J]) * dsn_old;
        eta_[J] = std::clamp(eta_[J] + c_.gamma_eta * sd * p_old, c_.eta_min, c_.eta_max);
        Ws_[J] = std::clamp(Ws_[J] + c_.gamma_W * sd * eta_[J] * (sn_old - dsn_old), 0.0, 1.0);
      }
    }
    uf_[J] = U_[j].dot(xi);
    tau_[J] = c_.G_u[J] * uf_[J];
  }
  if (!tau_.allFinite()) return ControlStatus::NonFinite;
  u = tau_;
  head_ = (head_ + 1) % slots;
  ++filled_;
  s_prev_ = s_;
  started_ = true;
  return ControlStatus::Ok;
}

double FuzzySlidingModeController::input_gain(std::size_t i) const noexcept {
  if (c_.inputs == FsmcInputs::SurfacePair) return i == 0 ? c_.G_s : c_.G_ds;
  return i % 2 == 0 ? c_.G_e : c_.G_de;
}

std::vector<fuzzy::FuzzySystem> FuzzySlidingModeController::fuzzy_systems() const {
  std::vector<fuzzy::FuzzySystem> out;
  const auto n = static_cast<std::size_t>(lambda_.size());
  for (std::size_t j = 0; j < n; ++j) {
    fuzzy::FuzzySystem f;
    f.name = "U_" + std::to_string(j + 1);
    if (c_.inputs == FsmcInputs::SurfacePair) {
      f.inputs = {"s" + std::to_string(j + 1), "ds" + std::to_string(j + 1)};
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        f.inputs.push_back("e" + std::to_string(i + 1));
        f.inputs.push_back("de" + std::to_string(i + 1));
      }
    }
    for (std::size_t i = 0; i < f.inputs.size(); ++i) {
      f.partitions.push_back(&basis_.partition(i));
      f.gains.push_back(input_gain(i));
    }
    const Eigen::VectorXd theta = c_.G_u[static_cast<Eigen::Index>(j)] * U_[j];
    f.consequents.assign(theta.data(), theta.data() + theta.size());
    out.push_back(std::move(f));
  }
  return out;
}

double FuzzySlidingModeController::table_output(std::size_t j, std::span<const double> x) const {
  if (j >= U_.size() || x.size() != basis_.inputs())
    throw std::invalid_argument("fsmc: table_output needs a joint < dof and one value per input");
  std::vector<double> xn(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) xn[i] = sat1(input_gain(i) * x[i]);
  auto ws = basis_.make_workspace();
  Eigen::VectorXd xi(static_cast<Eigen::Index>(basis_.rule_count()));
  if (!(basis_.eval(xn, std::span<double>(xi.data(), static_cast<std::size_t>(xi.size())), ws) > 0.0))
    return std::numeric_limits<double>::quiet_NaN();
  return c_.G_u[static_cast<Eigen::Index>(j)] * U_[j].dot(xi);
}

void FuzzySlidingModeController::internals(double* out) const noexcept {
  const Eigen::Index n = uf_.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    out[j] = uf_[j];
    out[n + j] = ds_[j];
    out[2 * n + j] = eta_[j];
    out[3 * n + j] = Ws_[j];
  }
}

void visit_params(ParamVisitor& v, FsmcConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e", Range::positive()}, c.lambda);
  v.choice({"input_set", "", "s-ds: (s_j, ds_j) per joint; e-de-all: (e, de) of every joint"}, c.inputs,
           {{"s-ds", FsmcInputs::SurfacePair}, {"e-de-all", FsmcInputs::AllJointErrors}});
  v.integer({"mfs", "", "triangular membership functions per input (odd)"}, c.mfs, 3, 15);
  if (c.mfs % 2 == 0) v.fail("mfs", "expected an odd number of membership functions (3, 5, 7, ...)");
  v.number({"G_s", "s/rad", "input scale of s: s_n = sat(G_s s)", Range::positive()}, c.G_s);
  v.number({"G_ds", "s^2/rad", "input scale of ds", Range::positive()}, c.G_ds);
  v.number({"G_e", "1/rad", "input scale of e (e-de-all)", Range::positive()}, c.G_e);
  v.number({"G_de", "s/rad", "input scale of de (e-de-all)", Range::positive()}, c.G_de);
  v.joint_vector({"G_u", "N m", "output scale: tau_j = G_u,j u_f", Range::positive()}, c.G_u);
  v.number({"ds_cutoff", "Hz", "low-pass cut-off of the ds estimate", Range::positive()}, c.ds_cutoff_hz);
  v.choice({"table_init", "", "initial rule table: anti-diagonal (a PD-like table) or all zeros"}, c.warm_start,
           {{"anti-diagonal", true}, {"zero", false}});
  if (c.mode != FsmcMode::Static) {
    v.number(
        {"eta", "", "learning rate of the self-organising law (normalised units per sample)", Range::non_negative()},
        c.eta);
    v.number({"W_s", "", "weighting distribution of s in the performance index p", Range::closed(0.0, 1.0)}, c.W_s);
    v.integer({"delay", "samples", "delay in reward d"}, c.delay, 0, 1000);
    v.number({"dead_zone", "", "no learning while |s_n| < dead_zone", Range::non_negative()}, c.dead_zone);
  }
  if (c.mode == FsmcMode::Adaptive) {
    v.number({"gamma_eta", "", "adaptation gain of eta", Range::non_negative()}, c.gamma_eta);
    v.number({"gamma_W", "", "adaptation gain of W_s", Range::non_negative()}, c.gamma_W);
    v.number({"eta_min", "", "lower bound of eta", Range::non_negative()}, c.eta_min);
    v.number({"eta_max", "", "upper bound of eta", Range::non_negative()}, c.eta_max);
    if (c.eta_max < c.eta_min) v.fail("eta_max", "must be >= eta_min");
  }
  if (c.mode != FsmcMode::Static) visit_params(v, c.adaptation, "");  // on s_n (normalised)
  // k functions on i inputs make k^i rules per joint; e-de-all has 2 inputs per joint.
  if (const std::size_t n = v.joints(); n > 0) {
    const double inputs = c.inputs == FsmcInputs::SurfacePair ? 2.0 : 2.0 * static_cast<double>(n);
    const double rules = std::pow(static_cast<double>(c.mfs), inputs);
    if (rules > 1048576.0)
      v.fail(c.inputs == FsmcInputs::SurfacePair ? "mfs" : "input_set",
             std::to_string(c.mfs) + " membership functions on " + std::to_string(static_cast<int>(inputs)) +
                 " inputs make more than 2^20 rules per joint (use fewer functions, or input_set s-ds)");
  }
}

FsmcConfig fsmc_defaults(FsmcMode mode, std::string_view plant) {
  FsmcConfig c;  // a reconstruction of Chang's settings (SPEC 6)
  c.mode = mode;
  if (plant == "pam-rig") {
    // Provenance: `pamctl tune scenarios/tuning/rig-fsmc.yaml`, `rig-sofsmc.yaml`,
    // `rig-asofsmc.yaml` (issue 20; CMA-ES, 150 evaluations each, worst of three rig cases), 4
    // significant digits; each better than the earlier hand-swept set (lambda = 20, G_u = paper
    // x 1/40, from 24 runs) on the tuning and the held-out cases (docs/tuning.md "Used on
    // ourselves"). fsmc's lambda is at its tuning bound (80).
    switch (mode) {
      case FsmcMode::Static:
        c.lambda = Eigen::Vector2d::Constant(80.0);
        c.G_s = 4.233;
        c.G_u = Eigen::Vector2d(2.356, 1.322);
        break;
      case FsmcMode::SelfOrganizing:
        c.lambda = Eigen::Vector2d::Constant(51.42);
        c.G_u = Eigen::Vector2d(2.406, 1.020);
        c.eta = 0.00124;
        break;
      case FsmcMode::Adaptive:
        c.lambda = Eigen::Vector2d::Constant(33.53);
        c.G_u = Eigen::Vector2d(2.430, 0.8518);
        c.eta_max = 0.02229;
        break;
    }
  }
  return c;
}

}  // namespace pamctl
