#pragma once
/// @file campaign_check.hpp
/// A campaign's support check (parse_campaign's last step, campaign_file.hpp: every varied path
/// over a few values of its support, for every controller). Internal to the campaign's sources.

#include <functional>
#include <string>
#include <vector>

#include "pamctl/io/scenario.hpp"
#include "pamctl/study/campaign_file.hpp"

namespace pamctl::campaign_detail {

/// A listed value that is a number as the scenario reader reads one (the whole text), finite.
bool list_number(const std::string& s, double& v);

/// Applies the fixed settings and then each parameter's support probes to every controller's
/// base (campaign_controller_base(), which it leaves in `bases`, one per controller), the
/// controllers on `threads` threads (parallel_for; 0: every hardware thread).
/// Throws the InputError of the first refusal in controller order (the same whatever the
/// thread count): a refused `set:` as `set_prefix()` (the file and line of the key 'set',
/// called on this thread) + the complaint; Interrupted when an interrupt is requested meanwhile.
void check_support(const Campaign& c, const std::string& source, const std::function<std::string()>& set_prefix,
                   unsigned threads, std::vector<Scenario>& bases);

}  // namespace pamctl::campaign_detail
