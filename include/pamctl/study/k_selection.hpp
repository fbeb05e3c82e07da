#pragma once
/// @file k_selection.hpp
/// The paper's K-selection procedure (SPEC §4, eq 11–12): run SMC with trial gains, record
/// Δf = (M̂ − M) q̈_r + (Ĉ1 − C1) q̇_r along the run (true model M, C1 of the plant; estimate
/// M̂, Ĉ1 of the controller), and suggest K_i = ceil(max |Δf_i|).

#include <vector>

#include "pamctl/io/scenario.hpp"

namespace pamctl {

struct KSelection {
  std::vector<double> k_trial;
  std::vector<double> max_abs_df;
  std::vector<double> t_at_max;
  std::vector<double> suggested;
};

/// Throws InputError when the scenario's controller is not SMC or k_trial has the wrong size.
KSelection select_k(Scenario s, const std::vector<double>& k_trial);

}  // namespace pamctl
