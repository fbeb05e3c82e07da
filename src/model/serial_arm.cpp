#include "pamctl/model/serial_arm.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

// Derivation (planar, 0-based indices; cross(a, b) = a_x b_y − a_y b_x, ẑ × a = (−a_y, a_x)).
//
// Kinematics. ∂u_a/∂q_p = [p ≤ a] ẑ × u_a, hence the COM Jacobian column
//   J_vi,k = ∂c_i/∂q_k = ẑ × (c_i − o_k)  for k ≤ i (0 otherwise),   J_ωi,k = [k ≤ i],
// and, for k, p ≤ i,  ∂J_vi,k/∂q_p = ẑ × (ẑ × (c_i − o_max(k,p))) = −(c_i − o_max(k,p)).
//
// Composite sums from the tip (s = n−1 … 0, all relative to joint s, no large-number cancellation):
//   μ_s = Σ_{i≥s} m_i,  W_s = Σ_{i≥s} m_i (c_i − o_s),  Q_s = Σ_{i≥s} m_i |c_i − o_s|²,  I_s = Σ_{i≥s} I_i
//   μ_s = m_s + μ_{s+1},  W_s = (m_s r_s + μ_{s+1} l_s) u_s + W_{s+1},
//   Q_s = m_s r_s² + Q_{s+1} + 2 l_s u_s·W_{s+1} + μ_{s+1} l_s²        (c_i − o_s = c_i − o_{s+1} + l_s u_s).
//
// Mass matrix, k ≤ j: (ẑ × a)·(ẑ × b) = a·b and c_i − o_k = (c_i − o_j) + (o_j − o_k), so
//   M_kj = Σ_{i≥j} m_i (c_i − o_k)·(c_i − o_j) + I_j = Q_j + (o_j − o_k)·W_j + I_j.
//
// Its partial derivatives, k ≤ j. ∂M_kj/∂q_p = Σ_{i ≥ max(k,j,p)} m_i [∂J_vi,k/∂q_p · J_vi,j + J_vi,k · ∂J_vi,j/∂q_p]
// (the rotational part is constant), and a · (ẑ × b) = cross(b, a), so each term is
//   m_i [cross(c_i − o_max(k,p), c_i − o_j) + cross(c_i − o_max(j,p), c_i − o_k)].
// With Σ_{i≥s} m_i cross(c_i − o_a, c_i − o_b) = cross(W_s, o_a − o_b) + μ_s cross(o_s − o_a, o_s − o_b):
//   p ≤ k      : the two terms cancel                          ∂M_kj/∂q_p = 0
//   k < p ≤ j  : s = j, a = p, b = j and a = j, b = k          ∂M_kj/∂q_p = cross(W_j, o_p − o_k)
//   p > j      : s = p, a = p, b = j and a = p, b = k          ∂M_kj/∂q_p = cross(W_p, 2 o_p − o_j − o_k)
// (two-link check: ∂M_01/∂q_1 = cross(m_2 r_2 u_2, l_1 u_1) = −m_2 r_2 l_1 sin q_2.)
//
// Gravity: G_k = g Σ_{i≥k} m_i ∂y(c_i)/∂q_k = g Σ_{i≥k} m_i (c_i − o_k)_x = g W_k,x.

namespace pamctl {

namespace {

[[noreturn]] void bad(std::size_t link, const char* field, double value, const char* rule) {
  std::ostringstream os;
  os << "SerialArmParams: links[" << link << "]." << field << " = " << value << ": " << rule;
  throw std::invalid_argument(os.str());
}

inline double cross(double ax, double ay, double bx, double by) noexcept { return ax * by - ay * bx; }

}  // namespace

void SerialArmParams::validate() const {
  if (links.empty()) throw std::invalid_argument("SerialArmParams: links is empty (need at least one link)");
  if (!std::isfinite(g) || g < 0.0) {
    std::ostringstream os;
    os << "SerialArmParams: g = " << g << ": must be finite and >= 0 (gravity acts along -y)";
    throw std::invalid_argument(os.str());
  }
  for (std::size_t i = 0; i < links.size(); ++i) {
    const SerialLink& L = links[i];
    if (!std::isfinite(L.length) || !(L.length > 0.0)) bad(i, "length", L.length, "must be finite and > 0");
    if (!std::isfinite(L.mass) || L.mass < 0.0) bad(i, "mass", L.mass, "must be finite and >= 0");
    if (L.com && (!std::isfinite(*L.com) || *L.com < 0.0 || *L.com > L.length))
      bad(i, "com", *L.com, "must lie in [0, length] (distance of the centre of mass from the joint)");
    if (!std::isfinite(L.inertia) || L.inertia < 0.0) bad(i, "inertia", L.inertia, "must be finite and >= 0");
    const double r = L.com_or_tip();
    if (!(L.mass * r * r + L.inertia > 0.0))
      bad(i, "mass * com^2 + inertia", L.mass * r * r + L.inertia,
          "must be > 0 (each link needs inertia about its own joint for M(q) to be positive definite)");
  }
}

SerialArmParams SerialArmParams::from_two_link(const TwoLinkParams& p) {
  SerialArmParams s;
  const double l2 = p.length * p.length;
  s.links = {SerialLink{p.length, p.P1 / l2, p.length, 0.0}, SerialLink{p.length, p.P2 / l2, p.length, 0.0}};
  s.gravity = p.gravity;
  s.g = p.g;
  return s;
}

SerialArm::SerialArm(SerialArmParams p) : p_(std::move(p)), n_(0) {
  p_.validate();
  n_ = p_.links.size();
  const auto n = static_cast<Eigen::Index>(n_);
  l_.resize(n);
  m_.resize(n);
  r_.resize(n);
  inertia_sum_.resize(n);
  double isum = 0.0;
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    SerialLink& L = p_.links[static_cast<std::size_t>(i)];
    L.com = L.com_or_tip();
    l_[i] = L.length;
    m_[i] = L.mass;
    r_[i] = *L.com;
    isum += L.inertia;
    inertia_sum_[i] = isum;
  }
  u_.setZero(2, n);
  o_.setZero(2, n);
  mu_.setZero(n);
  w_.setZero(2, n);
  qq_.setZero(n);
  dM_.setZero(n, n * n);
  M_.setZero(n, n);
  C_.setZero(n, n);
  v_.setZero(n);
  // Size the factorisation (and initialise its status) once; compute() reuses the storage.
  llt_.compute(Eigen::MatrixXd::Identity(n, n));
}

void SerialArm::kinematics(CVecRef q) const noexcept {
  const auto n = static_cast<Eigen::Index>(n_);
  double theta = 0.0, ox = 0.0, oy = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    theta += q[i];
    const double c = std::cos(theta), s = std::sin(theta);
    u_(0, i) = c;
    u_(1, i) = s;
    o_(0, i) = ox;
    o_(1, i) = oy;
    ox += l_[i] * c;
    oy += l_[i] * s;
  }
  double mu = 0.0, wx = 0.0, wy = 0.0, qq = 0.0;  // the sums of link s+1 (0 beyond the tip)
  for (Eigen::Index s = n - 1; s >= 0; --s) {
    const double ux = u_(0, s), uy = u_(1, s), l = l_[s], m = m_[s], r = r_[s];
    qq = m * r * r + qq + 2.0 * l * (ux * wx + uy * wy) + mu * l * l;
    const double a = m * r + mu * l;
    wx += a * ux;
    wy += a * uy;
    mu += m;
    mu_[s] = mu;
    w_(0, s) = wx;
    w_(1, s) = wy;
    qq_[s] = qq;
  }
}

double SerialArm::dm_entry(Eigen::Index p, Eigen::Index k, Eigen::Index j) const noexcept {
  if (k > j) std::swap(k, j);
  if (p <= k) return 0.0;
  if (p <= j) return cross(w_(0, j), w_(1, j), o_(0, p) - o_(0, k), o_(1, p) - o_(1, k));
  return cross(w_(0, p), w_(1, p), 2.0 * o_(0, p) - o_(0, j) - o_(0, k), 2.0 * o_(1, p) - o_(1, j) - o_(1, k));
}

void SerialArm::fill_mass(MatRef M) const noexcept {
  const auto n = static_cast<Eigen::Index>(n_);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double wx = w_(0, j), wy = w_(1, j), base = qq_[j] + inertia_sum_[j];
    for (Eigen::Index k = 0; k <= j; ++k) {
      const double mkj = base + (o_(0, j) - o_(0, k)) * wx + (o_(1, j) - o_(1, k)) * wy;
      M(k, j) = mkj;
      M(j, k) = mkj;
    }
  }
}

void SerialArm::fill_coriolis(CVecRef dq, MatRef C) const noexcept {
  const auto n = static_cast<Eigen::Index>(n_);
  // D_p = ∂M/∂q_p in columns [p n, (p+1) n) of dM_; symmetric, zero for p ≤ min(k, j).
  for (Eigen::Index p = 0; p < n; ++p)
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index k = 0; k <= j; ++k) {
        const double d = dm_entry(p, k, j);
        dM_(k, p * n + j) = d;
        dM_(j, p * n + k) = d;
      }
  // Christoffel symbols of the first kind, contracted with q̇.
  for (Eigen::Index k = 0; k < n; ++k)
    for (Eigen::Index j = 0; j < n; ++j) {
      double c = 0.0;
      for (Eigen::Index p = 0; p < n; ++p) c += (dM_(k, p * n + j) + dM_(k, j * n + p) - dM_(p, k * n + j)) * dq[p];
      C(k, j) = 0.5 * c;
    }
}

void SerialArm::fill_gravity(VecRef G) const noexcept {
  const auto n = static_cast<Eigen::Index>(n_);
  const double g = p_.gravity ? p_.g : 0.0;
  for (Eigen::Index k = 0; k < n; ++k) G[k] = g * w_(0, k);
}

void SerialArm::mass_matrix(CVecRef q, MatRef M) const noexcept {
  kinematics(q);
  fill_mass(M);
}

void SerialArm::mass_matrix_derivative(CVecRef q, std::size_t p, MatRef dM) const noexcept {
  kinematics(q);
  const auto n = static_cast<Eigen::Index>(n_);
  const auto pi = static_cast<Eigen::Index>(p);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index k = 0; k <= j; ++k) {
      const double d = dm_entry(pi, k, j);
      dM(k, j) = d;
      dM(j, k) = d;
    }
}

void SerialArm::coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept {
  kinematics(q);
  fill_coriolis(dq, C);
}

void SerialArm::coriolis_vector(CVecRef q, CVecRef dq, VecRef c) const noexcept {
  kinematics(q);
  fill_coriolis(dq, C_);
  c.noalias() = C_ * dq;
}

void SerialArm::gravity(CVecRef q, VecRef G) const noexcept {
  kinematics(q);
  fill_gravity(G);
}

void SerialArm::forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept {
  kinematics(q);
  fill_mass(M_);
  fill_coriolis(dq, C_);
  fill_gravity(v_);  // v = G
  v_.noalias() += C_ * dq;
  v_ = tau - v_;  // τ − C1 q̇ − G (coefficient-wise, no temporary)
  llt_.compute(M_);
  if (llt_.info() != Eigen::Success) {  // cannot happen for validated parameters; let the caller see it
    ddq.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  llt_.solveInPlace(v_);
  ddq = v_;
}

void SerialArm::inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept {
  kinematics(q);
  fill_mass(M_);
  fill_coriolis(dq, C_);
  fill_gravity(v_);
  v_.noalias() += C_ * dq;
  v_.noalias() += M_ * ddq;
  tau = v_;
}

double SerialArm::kinetic_energy(CVecRef q, CVecRef dq) const noexcept {
  // Link velocities: ω_i = q̇_1 + … + q̇_i, ċ_i = ȯ_i + ω_i r_i ẑ × u_i, ȯ_{i+1} = ȯ_i + ω_i l_i ẑ × u_i.
  const auto n = static_cast<Eigen::Index>(n_);
  double theta = 0.0, omega = 0.0, vx = 0.0, vy = 0.0, T = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    theta += q[i];
    omega += dq[i];
    const double c = std::cos(theta), s = std::sin(theta);
    const double cx = vx - omega * r_[i] * s, cy = vy + omega * r_[i] * c;
    T += 0.5 * m_[i] * (cx * cx + cy * cy) + 0.5 * p_.links[static_cast<std::size_t>(i)].inertia * omega * omega;
    vx -= omega * l_[i] * s;
    vy += omega * l_[i] * c;
  }
  return T;
}

double SerialArm::potential_energy(CVecRef q) const noexcept {
  if (!p_.gravity) return 0.0;
  const auto n = static_cast<Eigen::Index>(n_);
  double theta = 0.0, oy = 0.0, U = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    theta += q[i];
    const double s = std::sin(theta);
    U += m_[i] * (oy + r_[i] * s);
    oy += l_[i] * s;
  }
  return p_.g * U;
}

}  // namespace pamctl
