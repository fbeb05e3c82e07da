#pragma once
/// @file serial_arm.hpp
/// A planar serial arm with n revolute joints: the n-link generalisation of the paper's
/// two-link arm (rigid_arm.hpp), M(q) q̈ + C1(q, q̇) q̇ + G(q) = τ.
///
/// Geometry. All joint axes are parallel to z; the arm moves in the x-y plane. Joint 1 sits at
/// the origin, q_1 is measured from the x axis and q_i (i > 1) from link i−1. With the absolute
/// angles θ_i = q_1 + … + q_i and u_i = (cos θ_i, sin θ_i):
///   joint origins  o_1 = 0,  o_{i+1} = o_i + l_i u_i
///   centre of mass c_i = o_i + r_i u_i          (r_i = l_i: point mass at the tip, as the paper)
/// Link i has mass m_i and moment of inertia I_i about its COM (axis z). Gravity, when enabled,
/// acts along −y: U(q) = g Σ m_i y(c_i).
///
/// Formulation (all derivatives analytic; see serial_arm.cpp for the derivation):
///   M      = Σ_i m_i J_viᵀ J_vi + I_i J_ωiᵀ J_ωi,  J_vi column k = ẑ × (c_i − o_k) for k ≤ i
///            evaluated in O(n²) from tip-to-base composite sums (planar composite-rigid-body)
///   ∂M/∂q_p analytic, O(n³) for all p
///   C1_kj  = Σ_p ½ (∂M_kj/∂q_p + ∂M_kp/∂q_j − ∂M_pj/∂q_k) q̇_p   (Christoffel symbols of the
///            first kind: the factorisation for which Ṁ − 2 C1 is skew-symmetric, paper eq 15–16)
///   G_k    = Σ_i m_i g ∂y(c_i)/∂q_k
///   q̈      = M⁻¹ (τ − C1 q̇ − G)  by a Cholesky (LLT) factorisation
///
/// Cross-checked against KDL::ChainDynParam and against TwoLinkArm (tests/model/test_serial_arm.cpp).
///
/// Real-time use and threads: every RigidArm method is noexcept and allocation-free when its
/// outputs are preallocated to dof() (n × n for matrices); the work buffers are `mutable`
/// members sized in the constructor. Consequently one SerialArm instance must NOT be used by
/// several threads at once, not even through const methods: give each thread its own copy
/// (copy construction or clone()).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "pamctl/model/rigid_arm.hpp"

namespace pamctl {

/// One link of a planar serial arm (joint i drives link i).
struct SerialLink {
  double length = 1.0;        ///< l_i [m], > 0
  double mass = 1.0;          ///< m_i [kg], ≥ 0
  std::optional<double> com;  ///< r_i [m]: COM distance from joint i along the link, in [0, l_i];
                              ///< unset: r_i = l_i (point mass at the tip)
  double inertia = 0.0;       ///< I_i [kg m²] about the COM, ≥ 0

  /// r_i with the default applied.
  [[nodiscard]] double com_or_tip() const noexcept { return com.value_or(length); }
};

struct SerialArmParams {
  std::vector<SerialLink> links;  ///< base to tip, n = links.size() ≥ 1
  bool gravity = false;           ///< as TwoLinkParams: the paper's arm lies in a horizontal plane
  double g = 9.81;                ///< [m/s²] ≥ 0, acts along −y when gravity is enabled

  /// Throws std::invalid_argument naming the link and the field when a value is out of range:
  /// n ≥ 1; every value finite; l_i > 0; m_i ≥ 0; r_i in [0, l_i]; I_i ≥ 0; g ≥ 0; and every
  /// link has a positive inertia about its own joint, m_i r_i² + I_i > 0, which guarantees that
  /// M(q) is positive definite for every q.
  void validate() const;

  /// The paper's two-link arm (SPEC §2): l_1 = l_2 = l, m_i = P_i / l², r_i = l, I_i = 0, same
  /// gravity flag and g. SerialArm(from_two_link(p)) has the dynamics of TwoLinkArm(p).
  [[nodiscard]] static SerialArmParams from_two_link(const TwoLinkParams& p);
};

class SerialArm final : public RigidArm {
 public:
  /// Validates (SerialArmParams::validate, may throw) and allocates the work buffers.
  explicit SerialArm(SerialArmParams p);

  /// The parameters, with every unset COM resolved to the tip (com has a value).
  [[nodiscard]] const SerialArmParams& params() const noexcept { return p_; }

  [[nodiscard]] std::size_t dof() const noexcept override { return n_; }
  void mass_matrix(CVecRef q, MatRef M) const noexcept override;
  void coriolis_matrix(CVecRef q, CVecRef dq, MatRef C) const noexcept override;
  void gravity(CVecRef q, VecRef G) const noexcept override;
  void forward_dynamics(CVecRef q, CVecRef dq, CVecRef tau, VecRef ddq) const noexcept override;
  void inverse_dynamics(CVecRef q, CVecRef dq, CVecRef ddq, VecRef tau) const noexcept override;
  /// T = Σ ½ m_i |ċ_i|² + ½ I_i ω_i², evaluated from the link velocities in O(n) (equal to
  /// ½ q̇ᵀ M q̇, computed independently of M).
  [[nodiscard]] double kinetic_energy(CVecRef q, CVecRef dq) const noexcept override;
  [[nodiscard]] std::unique_ptr<RigidArm> clone() const override { return std::make_unique<SerialArm>(*this); }

  /// U = g Σ m_i y(c_i) (0 when gravity is disabled), so that G = ∂U/∂q.
  [[nodiscard]] double potential_energy(CVecRef q) const noexcept;
  /// ∂M/∂q_p (analytic), p in [0, dof()). Allocation-free, noexcept.
  void mass_matrix_derivative(CVecRef q, std::size_t p, MatRef dM) const noexcept;
  /// C1(q, q̇) q̇ without forming C1.
  void coriolis_vector(CVecRef q, CVecRef dq, VecRef c) const noexcept;

 private:
  /// Fills u_, o_ and the tip-to-base composite sums mu_, w_, qq_ for configuration q.
  void kinematics(CVecRef q) const noexcept;
  /// ∂M_kj/∂q_p for k ≤ j from the current kinematics (O(1) each).
  [[nodiscard]] double dm_entry(Eigen::Index p, Eigen::Index k, Eigen::Index j) const noexcept;
  /// M from the current kinematics.
  void fill_mass(MatRef M) const noexcept;
  /// dM_ (all ∂M/∂q_p) from the current kinematics, then C1 into C.
  void fill_coriolis(CVecRef dq, MatRef C) const noexcept;
  /// G from the current kinematics.
  void fill_gravity(VecRef G) const noexcept;

  SerialArmParams p_;
  std::size_t n_;
  Eigen::VectorXd l_, m_, r_, inertia_sum_;  ///< per link; inertia_sum_[s] = Σ_{i≥s} I_i

  // ---- work buffers (mutable: see "Real-time use and threads" above) ----
  mutable Eigen::Matrix2Xd u_;  ///< u_i = (cos θ_i, sin θ_i)
  mutable Eigen::Matrix2Xd o_;  ///< joint origins o_i
  mutable Eigen::VectorXd mu_;  ///< μ_s = Σ_{i≥s} m_i
  mutable Eigen::Matrix2Xd w_;  ///< W_s = Σ_{i≥s} m_i (c_i − o_s)
  mutable Eigen::VectorXd qq_;  ///< Q_s = Σ_{i≥s} m_i |c_i − o_s|²
  mutable Eigen::MatrixXd dM_;  ///< [∂M/∂q_0 | … | ∂M/∂q_{n−1}], n × n²
  mutable Eigen::MatrixXd M_, C_;
  mutable Eigen::VectorXd v_;  ///< right-hand side / C1 q̇ / G
  mutable Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace pamctl
