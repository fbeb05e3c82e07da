#include "pamctl/study/k_selection.hpp"

#include <cmath>

#include "pamctl/control/smc.hpp"
#include "pamctl/error.hpp"

namespace pamctl {

KSelection select_k(Scenario s, const std::vector<double>& k_trial) {
  if (s.controller.type != "smc")
    throw InputError(s.source + ": key 'controller.type': select-k needs an smc controller (got " + s.controller.type +
                     ")");
  const std::size_t n = 2;
  if (k_trial.size() != n)
    throw InputError("--k-trial: expected " + std::to_string(n) + " values (one per joint), got " +
                     std::to_string(k_trial.size()));
  s.controller.get<SmcConfig>().K = Eigen::Map<const Eigen::VectorXd>(k_trial.data(), static_cast<Eigen::Index>(n));
  auto plant = make_plant(s);
  auto ref = make_reference(s);
  auto ctrl = make_controller(s);
  const SimulationResult sim = simulate(*plant, *ref, *ctrl, s.simulation);
  if (sim.aborted) throw NumericalError("select-k: the trial run aborted: " + sim.abort_reason);

  const TwoLinkArm truth(s.plant.arm), est(s.controller.get<SmcConfig>().estimate);
  KSelection ks;
  ks.k_trial = k_trial;
  ks.max_abs_df.assign(n, 0.0);
  ks.t_at_max.assign(n, 0.0);
  const auto& log = sim.log;
  const std::size_t ct = log.index("t"), cq1 = log.index("q1"), cq2 = log.index("q2"), cdq1 = log.index("dq1"),
                    cdq2 = log.index("dq2"), cr1 = log.index("ctrl.qr_dot1"), cr2 = log.index("ctrl.qr_dot2"),
                    ca1 = log.index("ctrl.qr_ddot1"), ca2 = log.index("ctrl.qr_ddot2");
  for (std::size_t r = 0; r < log.rows(); ++r) {
    const double q2 = log.at(r, cq2), dq1 = log.at(r, cdq1), dq2 = log.at(r, cdq2);
    const Eigen::Vector2d qr(log.at(r, cr1), log.at(r, cr2)), ar(log.at(r, ca1), log.at(r, ca2));
    Eigen::Vector2d df = (est.M(q2) - truth.M(q2)) * ar + (est.C1(q2, dq1, dq2) - truth.C1(q2, dq1, dq2)) * qr;
    df += est.G(log.at(r, cq1), q2) - truth.G(log.at(r, cq1), q2);
    for (std::size_t i = 0; i < n; ++i) {
      if (std::abs(df[idx(i)]) > ks.max_abs_df[i]) {
        ks.max_abs_df[i] = std::abs(df[idx(i)]);
        ks.t_at_max[i] = log.at(r, ct);
      }
    }
  }
  for (double m : ks.max_abs_df) ks.suggested.push_back(std::ceil(m));
  return ks;
}

}  // namespace pamctl
