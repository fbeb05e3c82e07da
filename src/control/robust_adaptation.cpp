/// @file robust_adaptation.cpp
/// The dead zone and leakage of robust_adaptation.hpp: their parameters and the resolution of
/// the dead zone's width from the sensing noise.

#include "pamctl/control/robust_adaptation.hpp"

#include <cmath>
#include <string>

namespace pamctl {

void visit_params(ParamVisitor& v, RobustAdaptationConfig& c, const char* s_unit) {
  v.begin_section("adaptation",
                  "robust modifications of the adaptive law: dead zone and leakage (off = the law as published)");
  v.choice({"dead_zone", "",
            "no learning while |s| <= delta: off, width (delta = dead_zone_width) or noise (delta = "
            "dead_zone_sigmas x the std the sensing chain puts on s)"},
           c.dead_zone, {{"off", DeadZoneMode::Off}, {"width", DeadZoneMode::Width}, {"noise", DeadZoneMode::Noise}});
  v.joint_vector({"dead_zone_width", s_unit, "delta per joint with dead_zone: width", Range::non_negative()},
                 c.dead_zone_width);
  v.number({"dead_zone_sigmas", "", "k with dead_zone: noise (delta_j = k sigma_s,j)", Range::non_negative()},
           c.dead_zone_sigmas);
  v.choice({"leakage", "",
            "pull of the consequents toward their initial values: off, sigma (rate sigma [1/s]) or e "
            "(rate nu |s|)"},
           c.leakage, {{"off", LeakageMode::Off}, {"sigma", LeakageMode::Sigma}, {"e", LeakageMode::E}});
  v.number({"leakage_rate", "", "sigma [1/s] (leakage: sigma) or nu [1/unit of s] (leakage: e)", Range::non_negative()},
           c.leakage_rate);
  v.end_section();
}

RobustAdaptation::RobustAdaptation(const RobustAdaptationConfig& c, Eigen::Index joints)
    : c_(c), width_(Eigen::VectorXd::Zero(joints)) {
  if (c_.dead_zone == DeadZoneMode::Width) {
    if (c_.dead_zone_width.size() != joints)
      throw ParamError("adaptation.dead_zone_width", "needs one entry per joint (" + std::to_string(joints) + ")");
    if (!(c_.dead_zone_width.array() >= 0.0).all() || !c_.dead_zone_width.allFinite())
      throw ParamError("adaptation.dead_zone_width", "must be finite and >= 0");
  }
  if (!(c_.dead_zone_sigmas >= 0.0) || !std::isfinite(c_.dead_zone_sigmas))
    throw ParamError("adaptation.dead_zone_sigmas", "must be finite and >= 0");
  if (!(c_.leakage_rate >= 0.0) || !std::isfinite(c_.leakage_rate))
    throw ParamError("adaptation.leakage_rate", "must be finite and >= 0");
}

void RobustAdaptation::resolve(const SensingNoise& noise, const Eigen::VectorXd& lambda,
                               const Eigen::VectorXd& s_scale) {
  const Eigen::Index n = width_.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    switch (c_.dead_zone) {
      case DeadZoneMode::Off:
        width_[j] = 0.0;
        break;
      case DeadZoneMode::Width:
        width_[j] = c_.dead_zone_width[j];
        break;
      case DeadZoneMode::Noise: {
        const double lam = j < lambda.size() ? lambda[j] : 0.0;
        const double scale = j < s_scale.size() ? s_scale[j] : 1.0;
        width_[j] = c_.dead_zone_sigmas * scale * noise.surface_std(j, lam);
        break;
      }
    }
  }
}

}  // namespace pamctl
