/// @file campaign_fdi.cpp
/// A campaign run's fault and diagnosis columns (campaign_fdi.hpp).

#include "pamctl/study/campaign_fdi.hpp"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "pamctl/study/campaign_sampling.hpp"

namespace pamctl {

FaultExcursion fault_excursion(const SignalLog& log, std::size_t dof, double onset, double t_safe) {
  FaultExcursion out;
  if (log.rows() == 0 || !log.has("t")) return out;
  const std::size_t tc = log.index("t");
  std::vector<std::size_t> qc, ec;
  for (std::size_t j = 1; j <= dof; ++j) {
    qc.push_back(log.index("q" + std::to_string(j)));
    ec.push_back(log.index("e" + std::to_string(j)));
  }
  std::vector<double> envelope(dof, 0.0), q_safe(dof, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < log.rows(); ++i) {
    const double t = log.at(i, tc);
    if (t >= onset) break;
    if (t < 0.5) continue;
    for (std::size_t j = 0; j < dof; ++j)
      if (const double e = std::abs(log.at(i, ec[j])); std::isfinite(e)) envelope[j] = std::max(envelope[j], e);
  }
  for (std::size_t i = 0; i < log.rows(); ++i) {
    const double t = log.at(i, tc);
    if (t < onset) continue;
    for (std::size_t j = 0; j < dof; ++j) {
      const double e = std::abs(log.at(i, ec[j])), q = log.at(i, qc[j]);
      if (std::isfinite(e) && e > 2.0 * envelope[j] && std::isnan(out.doubling_s)) out.doubling_s = t;
      if (t <= t_safe && std::isfinite(e)) out.excursion = std::max(out.excursion, e - envelope[j]);
      if (t >= t_safe && std::isfinite(q)) {
        if (std::isnan(q_safe[j])) q_safe[j] = q;
        out.excursion = std::max(out.excursion, std::abs(q - q_safe[j]));
      }
    }
  }
  return out;
}

void campaign_fill_fdi(const Campaign& c, std::size_t index, const RunOutcome* r, CampaignRow& row) {
  const CampaignFaultPoint p = campaign_fault_point(c, index);
  row.fault = p.type;
  row.fault_joint = p.joint;
  row.fault_muscle = p.muscle;
  row.magnitude = p.magnitude;
  row.onset = p.onset;
  if (!r || !row.has_metrics()) return;
  const SimulationResult& sim = r->sim;
  CampaignFdiResult& d = row.fdi;
  d.detected = sim.fdi.detected;
  if (d.detected) d.detection_s = sim.fdi.detection_time;
  d.component = sim.fdi.component;
  if (!d.component.empty()) {
    d.isolation_s = sim.fdi.isolation_time;
    d.joint = sim.fdi.joint;
  }
  if (sim.safe_state) d.safe_state_s = sim.safe_state_time;
  const SignalLog& log = sim.log;
  const double t_end = log.rows() && log.has("t") ? log.at(log.rows() - 1, log.index("t")) : 0.0;
  const bool fault = p.type != "none" && p.type != "base";
  d.healthy_s = p.type == "base" ? 0.0 : fault ? std::min(p.onset_s, t_end) : t_end;
  if (fault) {
    const FaultExcursion x = fault_excursion(
        log, c.dof, p.onset_s, sim.safe_state ? sim.safe_state_time : std::numeric_limits<double>::infinity());
    d.excursion_rad = x.excursion;
    d.doubling_s = x.doubling_s;
  }
  d.peak_encoder = sim.fdi.peak_encoder;
  d.peak_chamber = sim.fdi.peak_chamber;
  d.peak_torque = sim.fdi.peak_torque;
  campaign_fdi_derive(p, d);
}

}  // namespace pamctl
