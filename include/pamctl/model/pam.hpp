#pragma once
/// @file pam.hpp
/// The umbrella header of the PAM rig model: it only includes the headers of model/pam/, one
/// concept each, so that code written against the one header keeps compiling:
///   muscle.hpp      the muscle: Tondu–Lopez force, volume, wall, hysteresis (MaxwellSlip)
///   pneumatics.hpp  the valves (flow valve, pressure regulators) and the polytropic chamber
///   friction.hpp    the joint friction
///   rig_config.hpp  PamRigConfig, every parameter of the rig, and its validation
///   plant.hpp       PamArmPlant, the rig as a plant
/// New code may include the one it needs.
///
/// The PAM rig as a plant (SPEC §7): a rigid arm whose joints are each driven by an
/// antagonistic pair of pneumatic artificial muscles (FESTO MAS-10-N-220) on a pulley, fed by
/// one 5/3 proportional flow valve (FESTO MPYE-5-1/8HF-710B) per joint, or (valve.type pressure)
/// one proportional pressure regulator (VPPM-like) per muscle. Input: one voltage per joint.
///
/// Per joint j (θ = q_j − neutral_angle), per muscle m ∈ {ag, an}:
///   ε_ag = κ0 + R θ / l0,  ε_an = κ0 − R θ / l0            (l = l0 (1 − κ0) ∓ R θ, ε = (l0 − l)/l0)
///   F_TL(P, ε) = π r0² P_g [a (1 − k ε)² − b],  a = 3/tan²α0, b = 1/sin²α0   (Tondu–Lopez)
///   F = max(0, F_TL(P_g, clamp(ε, 0, ε_max)) − (P_g/p_ref) F_h(z)) + F_wall(ε, ε̇)
///   V = V_m(clamp(ε, 0, ε_max)) + V_dead,  V_m = π r0² l0 [1 + a (1 − (1 − k_v ε)³)/(3 k_v) − b ε]
///   Ṗ = (n / V) (R_gas T ṁ − P V̇)                              (polytropic chamber)
///   valve.type flow (default, MPYE-like 5/3 proportional flow valve):
///     ṁ = ISO 6358 flow through the valve's supply and exhaust edges (opening from the spool ξ)
///     ξ̇ = ω_v ((u − 5)/5 − ξ)                                   (first-order spool)
///   valve.type pressure (one VPPM-like proportional pressure regulator per muscle):
///     x = (u − u_min)/(u_max − u_min) to the agonist's regulator, 1 − x to the antagonist's
///     P_set = min(p_range · max(0, (c − d)/(1 − d)), P_s(t)) gauge, c = x (order 1) or ξ (order 2)
///     ξ̇ = (x − ξ)/τ2 (order 2; ξ̇ = 0 for order 1)
///     Ṗ = −n P V̇/V + dz(P_set − P_g, h/2)/τ1                    (dz: C¹ dead zone = hysteresis)
///   ż_i = ε̇ (1 − H(ε̇ z_i) |z_i/Δ_i|^p)                          (smooth Maxwell-slip elements)
///   τ_j = R (F_ag − F_an) − τ_friction(q̇_j);   M(q) q̈ + C1 q̇ + G(q) = τ
/// docs/pam-model.md derives every equation and gives every default with its source.
///
/// State x = [q (n), q̇ (n), then per joint j: P_ag, P_an (absolute, Pa), ξ, z_ag (N_j), z_an (N_j)];
/// ξ is the spool (flow) or the lagged normalised agonist command (pressure, order 2; constant for order 1).

// The standard headers the one pam.hpp included, for code that relied on them.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pamctl/model/pam/friction.hpp"
#include "pamctl/model/pam/muscle.hpp"
#include "pamctl/model/pam/plant.hpp"
#include "pamctl/model/pam/pneumatics.hpp"
#include "pamctl/model/pam/rig_config.hpp"
