#pragma once
/// @file campaign_fdi.hpp
/// A campaign run's fault and diagnosis columns (docs/campaigns.md "Fault campaigns"): the
/// diagnosis of the run (SimulationResult::fdi, the supervisor's safe state) and the joints'
/// excursion beyond their pre-fault tracking envelope, from the run's log.

#include <cmath>
#include <cstddef>

#include "pamctl/sim/log.hpp"
#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/run.hpp"

namespace pamctl {

struct FaultExcursion {
  double excursion = 0.0;   ///< [rad] the peak excursion beyond the envelope
  double doubling_s = NAN;  ///< [s] when |e_j| first exceeded 2 E_j on some joint after the onset (NaN: never)
};

/// From a run's log (columns t, q<j>, e<j>; q the true angle, e = q − q_d): per joint the
/// envelope E_j = max |e_j| over [0.5 s, onset); the excursion is the largest over the joints of
///   max( max over t in [onset, t_safe] of (|e_j(t)| − E_j)+ ,  max over t ≥ t_safe of |q_j(t) − q_j(t_safe)| )
/// (what the fault did to the tracking until the safe state, then how far the joint moved from
/// where the safe state found it; no safe state: t_safe = the run's end, the second term 0).
/// Non-finite entries are skipped. The logged samples only (simulation.log_every).
[[nodiscard]] FaultExcursion fault_excursion(const SignalLog& log, std::size_t dof, double onset, double t_safe);

/// Fills row's fault texts (campaign_fault_point) and, for a run with metrics, row.fdi from the
/// run `r` of run `index`.
void campaign_fill_fdi(const Campaign& c, std::size_t index, const RunOutcome* r, CampaignRow& row);

}  // namespace pamctl
