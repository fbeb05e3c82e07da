#pragma once
/// @file segments.hpp
/// A log cut into segments of `segment` seconds (private to src/identify/), each with the
/// initial velocities the least-squares slope of its logged angles gives.

#include <cstddef>
#include <vector>

#include "pamctl/identify/identify.hpp"

namespace pamctl::identify::detail {

struct Segment {
  const RunLog* log = nullptr;
  std::size_t a = 0, b = 0;  ///< rows [a, b)
  std::vector<double> dq0;   ///< initial velocity per joint
};

/// The segments of `log`: cfg.segment seconds each, a short remainder (under half a segment)
/// joined to the last.
std::vector<Segment> segments_of(const RunLog& log, const IdentifyConfig& cfg);

}  // namespace pamctl::identify::detail
