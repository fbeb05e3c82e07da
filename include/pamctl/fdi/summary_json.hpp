#pragma once
/// @file summary_json.hpp
/// A run's fault diagnosis (FdiSummary) as the "fdi" block of metrics.json / rt.json.

#include <nlohmann/json.hpp>

#include "pamctl/fdi/diagnoser.hpp"

namespace pamctl::fdi {

/// {detected, detection_time_s, isolation_time_s, component, joint, detail, peak: {encoder,
/// chamber, torque}, threshold: {…}} (times and the decision null when nothing was detected).
[[nodiscard]] nlohmann::ordered_json summary_json(const FdiSummary& s);

}  // namespace pamctl::fdi
