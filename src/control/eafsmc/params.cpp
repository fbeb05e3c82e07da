/// @file params.cpp
/// EAFSMC's parameters, declared once, and its presets: where each default number comes from.

#include <cmath>
#include <cstdio>

#include "pamctl/control/eafsmc.hpp"
#include "pamctl/error.hpp"

namespace pamctl {

namespace {
constexpr double kMaxGridValues = 16777216.0;  // 2^24 doubles (128 MiB) of grid consequents
}  // namespace

void visit_params(ParamVisitor& v, EafsmcConfig& c) {
  const std::string before = c.parameter_set;
  v.choice({"parameter_set", "",
            "preset the other keys start from: tuned (project default), paper-corrected (printed gains, "
            "corrected laws), paper-literal (as printed: diverges), rig (the PAM rig's own set)"},
           c.parameter_set, {"tuned", "paper-corrected", "paper-literal", "rig"});
  if (c.parameter_set == "rig" && before != "rig")
    v.fail("parameter_set", "'rig' is the PAM rig's own set (plant type pam-rig)");
  if (c.parameter_set != before || v.given("parameter_set")) {
    if (c.parameter_set != "rig") c = eafsmc_preset(c.parameter_set);
    if (v.joints() > 0) {  // presets are written for two joints
      JointBroadcast b(v.joints());
      visit_params(b, c);
    }
  }
  v.joint_vector({"lambda", "1/s", "surface slope: s = de + lambda e (eq 23)", Range::positive()}, c.lambda);
  v.membership_functions({"mf_grid", "", "membership functions of each s_i in the grid basis xi(s) (eq 27-29, 46)"},
                         c.mf_grid, "paper-eq46");
  // k functions on n joints make k^n grid rules of n + n^2 consequents each; refuse what the
  // constructor could not allocate (fuzz/fuzz_scenario: 7 functions on 8 joints asked for 3.3 GB).
  if (const std::size_t n = v.joints(); n > 0) {
    const double values =
        std::pow(static_cast<double>(c.mf_grid.size()), static_cast<double>(n)) * static_cast<double>(n + n * n);
    if (values > kMaxGridValues) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.4g", values);
      v.fail("mf_grid", std::to_string(c.mf_grid.size()) + " membership functions on " + std::to_string(n) +
                            " joints make " + buf + " grid consequents; at most 2^24 (use fewer functions or joints)");
    }
  }
  v.membership_functions({"mf_single", "", "membership functions of s_j in the single-input basis xi_j (eq 30)"},
                         c.mf_single, "paper-eq46");
  v.joint_vector({"chi_f", "", "adaptation gain of F (eq 31)", Range::non_negative()}, c.chi_f);
  v.joint_matrix({"chi_b", "", "adaptation gains of b_jk (eq 31)", Range::non_negative()}, c.chi_b);
  v.joint_vector({"chi_h", "", "adaptation gain of H (eq 31)", Range::non_negative()}, c.chi_h);
  v.joint_matrix({"B0", "", "every rule's initial B_l (the initial B estimate)", Range::any()}, c.B0);
  v.number({"theta_f0", "", "initial consequents of F"}, c.theta_f0);
  v.number({"theta_h0", "", "initial consequents of H"}, c.theta_h0);
  v.choice({"adaptation_sign", "", "corrected (erratum E3) or printed (eq 31 as printed: diverges)"}, c.printed_sign,
           {{"corrected", false}, {"printed", true}});
  v.boolean({"tau_in_b_law", "", "erratum E4: the b law carries tau_k (false = as printed)"}, c.tau_in_b_law);
  v.begin_section("projection", "docs/paper.md, gap G1: keeps every rule's B_l, hence B, invertible");
  v.boolean({"enabled", "", "project B_l onto P after every adaptation step"}, c.projection);
  v.number({"sigma_min", "", "smallest eigenvalue of sym(B_l)", Range::positive()}, c.sigma_min);
  v.number({"sigma_max", "", "largest eigenvalue of sym(B_l)", Range::positive()}, c.sigma_max);
  v.number({"theta_f_max", "", "box |theta_f| <= theta_f_max (0 = off)", Range::non_negative()}, c.theta_f_max);
  v.number({"theta_h_max", "", "box |theta_h| <= theta_h_max (0 = off)", Range::non_negative()}, c.theta_h_max);
  v.number({"skew_max", "", "bound of ||skew(B_l)||_F", Range::non_negative()}, c.skew_max);
  if (c.projection && c.sigma_max <= c.sigma_min) v.fail("sigma_max", "must be greater than sigma_min");
  v.end_section();
  v.begin_section("robust", "optional robust term -K_r sat(s/Phi_r) (an extension; K_r = 0 is the paper)");
  v.joint_vector({"K", "N m", "robust gain K_r", Range::non_negative()}, c.robust_K);
  v.joint_vector({"boundary_layer", "rad/s", "boundary layer Phi_r", Range::positive()}, c.robust_phi);
  v.end_section();
  v.joint_vector(
      {"premise_gain", "s/rad",
       "input gain of the premise: the membership functions see premise_gain * s (1 = the paper)", Range::positive()},
      c.premise_gain);
  visit_params(v, c.adaptation);
  v.number({"lyapunov_s_bound", "rad/s", "|s| outside which the monitor counts dV_j/dt > 0 (eq 38)", Range::positive()},
           c.lyapunov_s_bound);
  v.boolean({"log_lyapunov", "", "log V_j of eq 38 every sample (a pass over every consequent)"}, c.log_lyapunov);
  v.number({"sparse_threshold",
            "",
            "> 0: evaluate only MFs with normalised membership >= this (0 = dense)",
            {0.0, 1.0, false, true}},
           c.sparse_threshold);
  v.number({"sparse_rule_threshold", "", "> 0: also drop rules whose firing is below this", {0.0, 1.0, false, true}},
           c.sparse_rule_threshold);
}

EafsmcConfig eafsmc_preset(const std::string& name) {
  // The struct defaults are the tuned set: from the sweep in docs/paper.md, a faster F̂
  // (χ_f = 2e4) and a slow B̂ (χ_b = 5) reach max |e| < 1.3e-3 rad for t >= 5 s, while
  // χ_b = 4.5e3 diverges in long runs. The paper sets restore the printed gains
  // (χ_f = χ_b = 4.5e3; χ_h = 0.02 and B0 = diag(1, 2) are printed values in every set).
  EafsmcConfig c;
  c.parameter_set = name;
  if (name == "paper-literal" || name == "paper-corrected") {
    c.chi_f.setConstant(4.5e3);
    c.chi_b.setConstant(4.5e3);
  }
  if (name == "paper-literal") {
    c.printed_sign = true;
    c.tau_in_b_law = false;
    c.projection = false;
  } else if (name != "paper-corrected" && name != "tuned") {
    throw InputError("unknown EAFSMC parameter set '" + name + "' (available: tuned, paper-corrected, paper-literal)");
  }
  return c;
}

EafsmcConfig eafsmc_defaults(std::string_view plant) {
  EafsmcConfig c;  // the tuned preset
  if (plant == "pam-rig") {
    // B = M⁻¹ is 20 × the paper's, so B0 and the projection set scale with it. The encoder-
    // difference velocity puts noise into s (σ_s ≈ 0.064 rad/s at 1.15 counts of angle noise):
    // through the premise the noise teaches F̂(s) a slope that grows until the loop chatters
    // (0.19 / 0.22 rad on the noisy sinusoid). The premise gain 0.25 keeps that noise to a
    // small part of an eq-46 set (g σ_s ≈ 0.016 against their spacing 0.5), χ_f = 700 and the
    // σ-modification 0.01/s bound θ over hours. From the sweep in docs/rig-robustness.md ("Noise and
    // the premise"): noisy sinusoid 0.0047 / 0.0129 rad (noise-free 0.0053 / 0.0130),
    // nominal steps 0.016 / 0.015 rad. Before: premise gain 1, χ_f = 500, no leakage.
    c.parameter_set = "rig";
    c.chi_f = Eigen::Vector2d::Constant(700.0);
    c.premise_gain = Eigen::Vector2d::Constant(0.25);
    c.adaptation.leakage = LeakageMode::Sigma;
    c.adaptation.leakage_rate = 0.01;
    c.B0 = (Eigen::Matrix2d() << 20.0, 0.0, 0.0, 40.0).finished();
    c.sigma_min = 1.0;
    c.sigma_max = 1000.0;
  }
  return c;
}

}  // namespace pamctl
