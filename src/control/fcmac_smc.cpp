#include "pamctl/control/fcmac_smc.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace pamctl {

namespace {
constexpr double sat(double x) noexcept { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }
constexpr std::size_t kMaxCellsPerJoint = std::size_t{1} << 24;
}  // namespace

FcmacSmc::FcmacSmc(const FcmacSmcConfig& c) : Controller(c.lambda), c_(c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("fcmac-smc: " + what);
  };
  const Eigen::Index m = c_.lambda.size();
  need(m >= 1, "needs at least one joint (lambda is empty)");
  need(c_.G_s.size() == m && c_.G_ds.size() == m && c_.K_s.size() == m && c_.phi.size() == m && c_.A.size() == m,
       "lambda, G_s, G_ds, K_s, phi and A need one entry per joint (" + std::to_string(m) + ")");
  for (const auto* v : {&c_.lambda, &c_.G_s, &c_.G_ds, &c_.K_s, &c_.phi, &c_.A})
    need(v->allFinite(), "lambda, G_s, G_ds, K_s, phi and A must be finite");
  need((c_.lambda.array() > 0).all(), "lambda must be > 0");
  need((c_.G_s.array() > 0).all(), "G_s must be > 0");
  need((c_.G_ds.array() >= 0).all(), "G_ds must be >= 0");
  need((c_.K_s.array() >= 0).all(), "K_s must be >= 0");
  need((c_.phi.array() > 0).all(), "phi (boundary layer) must be > 0");
  need((c_.A.array() >= 0).all(), "A must be >= 0");
  need(std::isfinite(c_.ds_cutoff_hz) && c_.ds_cutoff_hz > 0, "ds_cutoff_hz must be finite and > 0");
  need(c_.n_layers >= 1, "n_layers must be >= 1");
  need(c_.n_fields >= 2, "n_fields must be >= 2");
  const auto layers = static_cast<std::size_t>(c_.n_layers), fields = static_cast<std::size_t>(c_.n_fields);
  if (!(fields <= kMaxCellsPerJoint && layers * fields * fields <= kMaxCellsPerJoint))
    throw ParamError("fields", "fcmac-smc: n_layers * n_fields^2 must not exceed 2^24 cells per joint");
  need(std::isfinite(c_.width) && c_.width >= 0, "width must be finite and >= 0 (0 = grid spacing)");
  need(c_.support_widths > 0, "support_widths must be > 0");
  need(std::isfinite(c_.eta) && c_.eta >= 0, "eta must be finite and >= 0");
  need(std::isfinite(c_.gamma) && c_.gamma >= 0, "gamma must be finite and >= 0");
  need(std::isfinite(c_.sigma) && c_.sigma >= 0, "sigma must be finite and >= 0");
  need(std::isfinite(c_.w_max) && c_.w_max > 0, "w_max must be finite and > 0");
  if (!(std::isfinite(c_.w0) && std::abs(c_.w0) <= c_.w_max))
    throw ParamError("w0", "fcmac-smc: w0 must be finite and within [-w_max, w_max]");
  robust_ = RobustAdaptation(c_.adaptation, m);  // throws ParamError at adaptation.<key>

  nl_ = c_.n_layers;
  ne_ = c_.n_fields;
  cells_ = static_cast<std::size_t>(nl_) * static_cast<std::size_t>(ne_) * static_cast<std::size_t>(ne_);
  spacing_ = 2.0 / static_cast<double>(ne_ - 1);
  width_ = c_.width > 0 ? c_.width : spacing_;
  fine_ = nl_ * ne_;
  r2_ = c_.support_widths * c_.support_widths;
  floor_ = std::exp(-r2_);
  d_ = spacing_ / (static_cast<double>(nl_) * width_);
  p_ = std::exp(-d_ * d_);
  q_ = p_ * p_;
  // Every layer must cover [−1, 1]: a shifted layer's nearest centre can be almost Δ away (at
  // x = −1), so the support radius must reach one spacing. Then Σ b > 0 for every input.
  if (!(c_.support_widths * width_ >= spacing_))
    throw ParamError("support_widths",
                     "fcmac-smc: support_widths * width must be at least the grid spacing "
                     "2/(n_fields - 1) so every layer covers [-1, 1]");

  w_ = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(cells_), m, c_.w0);
  mu1_ = Eigen::MatrixXd::Zero(fine_, m);
  mu2_ = Eigen::MatrixXd::Zero(fine_, m);
  ranges_.assign(4 * static_cast<std::size_t>(nl_) * static_cast<std::size_t>(m), 0);
  for (auto* v : {&bsum_, &e_, &de_, &s_prev_, &ds_, &sn_, &dsn_, &u_fcmac_, &u_smc_, &tau_})
    *v = Eigen::VectorXd::Zero(m);
  for (const char* p : {"u_fcmac", "u_smc", "ds", "sn", "dsn", "wabs"})
    for (Eigen::Index j = 0; j < m; ++j) internal_names_.push_back(p + std::to_string(j + 1));
}

void FcmacSmc::reset(const Measurement& m, const ReferenceSample& r) {
  w_.setConstant(c_.w0);
  compute_surface(m, r, e_, de_);
  robust_.resolve(sensing_noise(), lambda_);
  s_prev_ = s_;
  for (auto* v : {&bsum_, &ds_, &sn_, &dsn_, &u_fcmac_, &u_smc_, &tau_}) v->setZero();
  started_ = false;
  clamps_ = 0;
}

std::string_view FcmacSmc::adapts() const noexcept {
  if (!c_.learning) return "nothing (memory fixed at its initial weights)";
  if (c_.law == FcmacLaw::FeedbackError) return "FCMAC memory weights (feedback-error learning, SMC as teacher)";
  return c_.sigma_modification ? "FCMAC memory weights (Lyapunov law with sigma-modification)"
                               : "FCMAC memory weights (Lyapunov law)";
}

void FcmacSmc::set_weights(const Eigen::MatrixXd& w) {
  if (w.rows() != w_.rows() || w.cols() != w_.cols())
    throw std::invalid_argument("fcmac-smc: weights must be " + std::to_string(w_.rows()) + " x " +
                                std::to_string(w_.cols()) + " (cells per joint x joints)");
  if (!w.allFinite() || (w.array().abs() > c_.w_max).any())
    throw std::invalid_argument("fcmac-smc: weights must be finite and within [-w_max, w_max]");
  w_ = w;
}

void FcmacSmc::memberships(double x, double* mu, int& lo, int& hi) const noexcept {
  // Start at the fine-grid centre nearest x (|z0| ≤ d/2 with z = (x − c)/v) and walk outwards
  // with the Gaussian ratio recurrence
  //   g_{i+1} / g_i = exp(2 z_i d − d²),   g_{i−1} / g_i = exp(−2 z_i d − d²),
  // whose factors shrink by exp(−2d²) per step: two exponentials per input instead of one per
  // field, and every factor is ≤ 1 (no overflow). The walk stops at |z| ≥ R. Fine index
  // i = a n_l + ℓ is written to mu[ℓ n_e + a]; (a, ℓ) are stepped along with i.
  const double h = spacing_ / static_cast<double>(nl_);
  const int ic = std::clamp(static_cast<int>(std::lround((x + 1.0) / h)), 0, fine_ - 1);
  const double z0 = (x - (-1.0 + static_cast<double>(ic) * h)) / width_;
  const double g0 = std::exp(-z0 * z0);
  const double e = std::exp(2.0 * z0 * d_);
  const int a_c = ic / nl_, l_c = ic % nl_;
  mu[l_c * ne_ + a_c] = std::max(0.0, g0 - floor_);
  lo = hi = ic;
  double g = g0, f = e * p_, z = z0;
  for (int i = ic + 1, a = a_c, l = l_c; i < fine_; ++i) {
    z -= d_;
    if (z * z >= r2_) break;
    g *= f;
    f *= q_;
    if (++l == nl_) {
      l = 0;
      ++a;
    }
    mu[l * ne_ + a] = std::max(0.0, g - floor_);
    hi = i;
  }
  g = g0;
  f = p_ / e;
  z = z0;
  for (int i = ic - 1, a = a_c, l = l_c; i >= 0; --i) {
    z += d_;
    if (z * z >= r2_) break;
    g *= f;
    f *= q_;
    if (--l < 0) {
      l = nl_ - 1;
      --a;
    }
    mu[l * ne_ + a] = std::max(0.0, g - floor_);
    lo = i;
  }
}

double FcmacSmc::basis(double x1, double x2, double* mu1, double* mu2, int* rng) const noexcept {
  int lo1, hi1, lo2, hi2;
  memberships(x1, mu1, lo1, hi1);
  memberships(x2, mu2, lo2, hi2);
  // Fields a of layer ℓ with a n_l + ℓ in [lo, hi].
  auto range = [this](int l, int lo, int hi, int& a_lo, int& a_hi) {
    a_lo = lo <= l ? 0 : (lo - l + nl_ - 1) / nl_;
    a_hi = hi < l ? -1 : (hi - l) / nl_;
  };
  double total = 0;
  for (int l = 0; l < nl_; ++l) {
    int* r = rng + 4 * l;
    range(l, lo1, hi1, r[0], r[1]);
    range(l, lo2, hi2, r[2], r[3]);
    const double* m1 = mu1 + l * ne_;
    const double* m2 = mu2 + l * ne_;
    double s1 = 0, s2 = 0;
    for (int a = r[0]; a <= r[1]; ++a) s1 += m1[a];
    for (int b = r[2]; b <= r[3]; ++b) s2 += m2[b];
    total += s1 * s2;  // Σ_(a,b) μ1_a μ2_b over the cells of layer l
  }
  return total;
}

double FcmacSmc::weighted_sum(const double* w, const double* mu1, const double* mu2, const int* rng) const noexcept {
  double total = 0;
  for (int l = 0; l < nl_; ++l) {
    const int* r = rng + 4 * l;
    const double* m1 = mu1 + l * ne_;
    const double* m2 = mu2 + l * ne_;
    for (int a = r[0]; a <= r[1]; ++a) {
      const double* row = w + (static_cast<std::ptrdiff_t>(l) * ne_ + a) * ne_;
      double acc = 0;
      for (int b = r[2]; b <= r[3]; ++b) acc += row[b] * m2[b];
      total += m1[a] * acc;
    }
  }
  return total;
}

void FcmacSmc::add_to_active(Eigen::Index j, double scale) noexcept {
  double* w = w_.col(j).data();
  const double* mu1 = mu1_.col(j).data();
  const double* mu2 = mu2_.col(j).data();
  const int* rng = ranges_.data() + 4 * static_cast<std::ptrdiff_t>(nl_) * j;
  const double lim = c_.w_max;
  std::size_t clamped = 0;
  for (int l = 0; l < nl_; ++l) {
    const int* r = rng + 4 * l;
    const double* m1 = mu1 + l * ne_;
    const double* m2 = mu2 + l * ne_;
    for (int a = r[0]; a <= r[1]; ++a) {
      double* row = w + (static_cast<std::ptrdiff_t>(l) * ne_ + a) * ne_;
      const double f = scale * m1[a];
      for (int b = r[2]; b <= r[3]; ++b) {
        const double v = row[b] + f * m2[b];
        clamped += static_cast<std::size_t>(v > lim) + static_cast<std::size_t>(v < -lim);
        row[b] = std::clamp(v, -lim, lim);
      }
    }
  }
  clamps_ += clamped;
}

ControlStatus FcmacSmc::update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept {
  if (!std::isfinite(t) || !std::isfinite(dt) || !m.q.allFinite() || !m.dq.allFinite() || !r.q.allFinite() ||
      !r.dq.allFinite())
    return ControlStatus::NonFinite;
  compute_surface(m, r, e_, de_);
  if (!s_.allFinite()) return ControlStatus::NonFinite;
  const Eigen::Index n = s_.size();

  if (!started_) {
    ds_.setZero();
    s_prev_ = s_;
    started_ = true;
  } else if (dt > 0) {
    // Learning step for [t_{k−1}, t_k] from the sample k−1 values still held in the buffers.
    if (c_.learning && !adaptation_frozen()) {
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!(bsum_[j] > 0)) continue;
        const double s = s_prev_[j];  // the sample k−1 surface the step is for
        if (c_.law == FcmacLaw::Lyapunov && c_.sigma_modification && c_.sigma > 0)
          w_.col(j) *= std::max(0.0, 1.0 - dt * c_.gamma * c_.sigma);
        if (const double a = robust_.leaks() ? robust_.leak_factor(dt, std::abs(s)) : 1.0; a < 1.0) {
          w_.col(j).array() = c_.w0 + a * (w_.col(j).array() - c_.w0);
        }
        if (robust_.inside(j, s)) continue;  // robust dead zone: no increment
        const double sd = robust_.dead_zone(j, s);
        if (c_.law == FcmacLaw::FeedbackError) {
          // The teacher u_SMC at s_Δ (the one held from sample k−1 without a dead zone).
          const double teacher = robust_.has_dead_zone() ? -c_.K_s[j] * sat(sd / c_.phi[j]) - c_.A[j] * sd : u_smc_[j];
          add_to_active(j, c_.eta / static_cast<double>(nl_) * teacher / bsum_[j]);
        } else {
          add_to_active(j, -dt * c_.gamma * sd / bsum_[j]);
        }
      }
    }
    const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * c_.ds_cutoff_hz * dt);
    for (Eigen::Index j = 0; j < n; ++j) ds_[j] += alpha * ((s_[j] - s_prev_[j]) / dt - ds_[j]);
    s_prev_ = s_;
  }

  for (Eigen::Index j = 0; j < n; ++j) {
    sn_[j] = sat(c_.G_s[j] * s_[j]);
    dsn_[j] = sat(c_.G_ds[j] * ds_[j]);
    int* rng = ranges_.data() + 4 * static_cast<std::ptrdiff_t>(nl_) * j;
    const double B = basis(sn_[j], dsn_[j], mu1_.col(j).data(), mu2_.col(j).data(), rng);
    bsum_[j] = B;
    if (!(B > 0)) return ControlStatus::InputOutOfRange;  // excluded by the constructor's coverage check
    u_fcmac_[j] = weighted_sum(w_.col(j).data(), mu1_.col(j).data(), mu2_.col(j).data(), rng) / B;
    u_smc_[j] = -c_.K_s[j] * sat(s_[j] / c_.phi[j]) - c_.A[j] * s_[j];
    tau_[j] = u_fcmac_[j] + u_smc_[j];
  }
  if (!tau_.allFinite()) return ControlStatus::NonFinite;
  u = tau_;
  return ControlStatus::Ok;
}

double FcmacSmc::evaluate(std::size_t joint, double sn, double dsn) const {
  if (joint >= dof()) throw std::out_of_range("fcmac-smc: joint " + std::to_string(joint) + " out of range");
  if (!std::isfinite(sn) || !std::isfinite(dsn)) throw std::invalid_argument("fcmac-smc: non-finite input");
  std::vector<double> mu1(static_cast<std::size_t>(fine_)), mu2(mu1.size());
  std::vector<int> rng(4 * static_cast<std::size_t>(nl_));
  const double B = basis(sat(sn), sat(dsn), mu1.data(), mu2.data(), rng.data());
  return weighted_sum(w_.col(static_cast<Eigen::Index>(joint)).data(), mu1.data(), mu2.data(), rng.data()) / B;
}

void FcmacSmc::internals(double* out) const noexcept {
  const Eigen::Index n = s_.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    out[j] = u_fcmac_[j];
    out[n + j] = u_smc_[j];
    out[2 * n + j] = ds_[j];
    out[3 * n + j] = sn_[j];
    out[4 * n + j] = dsn_[j];
    out[5 * n + j] = w_.col(j).cwiseAbs().maxCoeff();
  }
}

void visit_params(ParamVisitor& v, FcmacSmcConfig& c) {
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e", Range::positive()}, c.lambda);
  v.joint_vector({"G_s", "s/rad", "input normalisation s_n = sat(G_s s)", Range::positive()}, c.G_s);
  v.joint_vector({"G_ds", "s^2/rad", "input normalisation ds_n = sat(G_ds ds); 0 ignores ds", Range::non_negative()},
                 c.G_ds);
  v.number({"ds_cutoff", "Hz", "low-pass cut-off f_c of the ds estimate", Range::positive()}, c.ds_cutoff_hz);
  v.integer({"layers", "", "CMAC layers n_l"}, c.n_layers, 1, 64);
  v.integer({"fields", "", "receptive fields n_e per input per layer"}, c.n_fields, 2, 256);
  v.number(
      {"width", "", "Gaussian width v in normalised units; 0 = the grid spacing 2/(n_e - 1)", Range::non_negative()},
      c.width);
  v.number({"support_widths", "", "R: fields beyond R widths are not evaluated", Range::positive()}, c.support_widths);
  v.joint_vector({"K_s", "N m", "switching gain of u_SMC = -K_s sat(s/Phi) - A s", Range::non_negative()}, c.K_s);
  v.joint_vector({"boundary_layer", "rad/s", "boundary layer Phi", Range::positive()}, c.phi);
  v.joint_vector({"A", "N m s/rad", "linear term of u_SMC", Range::non_negative()}, c.A);
  v.boolean({"learning", "", "false: the memory keeps its initial weights"}, c.learning);
  v.choice({"law", "", "feedback-error: w += eta/n_l u_SMC b; lyapunov: dw/dt = Gamma (-s b - sigma w)"}, c.law,
           {{"feedback-error", FcmacLaw::FeedbackError}, {"lyapunov", FcmacLaw::Lyapunov}});
  v.number({"eta", "", "feedback-error learning rate (per sample)", Range::non_negative()}, c.eta);
  v.number({"gamma", "N m/rad", "Lyapunov adaptation gain Gamma", Range::non_negative()}, c.gamma);
  v.number({"sigma", "rad/s", "sigma of the sigma-modification", Range::non_negative()}, c.sigma);
  v.boolean({"sigma_modification", "", "Lyapunov law: include -sigma w"}, c.sigma_modification);
  v.number({"w_max", "N m", "weights are clamped to [-w_max, w_max]", Range::positive()}, c.w_max);
  v.number({"w0", "N m", "initial weight of every cell"}, c.w0);
  visit_params(v, c.adaptation, "rad/s");
}

FcmacSmcConfig fcmac_smc_defaults(std::string_view plant) {
  FcmacSmcConfig c;  // the paper's arm (sources in fcmac_smc.hpp)
  if (plant == "pam-rig") {
    // Phi = 2 rad/s (12 runs on the nominal rig: Phi = 0.1 chatters); the torque-valued A and
    // w_max scale with the rig's 1/20 arm. lambda, K_s and eta: provenance `pamctl tune
    // scenarios/tuning/rig-fcmac-smc.yaml` (issue 20; CMA-ES, 150 evaluations), 4 significant
    // digits; better than the hand-swept lambda = 10, K_s = paper / 20, eta = 0.5 on the tuning
    // and the held-out cases (docs/tuning.md "Used on ourselves"). K_s of joint 2 is at its
    // tuning bound (0.2 N m).
    c.lambda = Eigen::Vector2d::Constant(25.68);
    c.phi = Eigen::Vector2d::Constant(2.0);
    c.K_s = Eigen::Vector2d(3.776, 0.2);
    c.eta = 0.8154;
    c.A *= 1.0 / 20.0;
    c.w_max *= 1.0 / 20.0;
  }
  return c;
}

}  // namespace pamctl
