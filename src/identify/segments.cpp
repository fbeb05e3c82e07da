/// @file segments.cpp
/// Segmentation of the logs (segments.hpp).

#include "segments.hpp"

namespace pamctl::identify::detail {

namespace {

double slope(const std::vector<double>& t, const std::vector<double>& q, std::size_t a, double window) {
  std::size_t lo = a, hi = a;
  while (lo > 0 && t[a] - t[lo - 1] <= window) --lo;
  while (hi + 1 < t.size() && t[hi + 1] - t[a] <= window) ++hi;
  if (hi == lo) {
    if (hi + 1 < t.size())
      ++hi;
    else if (lo > 0)
      --lo;
  }
  double mt = 0, mq = 0;
  const double n = static_cast<double>(hi - lo + 1);
  for (std::size_t i = lo; i <= hi; ++i) mt += t[i], mq += q[i];
  mt /= n;
  mq /= n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = lo; i <= hi; ++i) sxy += (t[i] - mt) * (q[i] - mq), sxx += (t[i] - mt) * (t[i] - mt);
  return sxx > 0 ? sxy / sxx : 0.0;
}

}  // namespace

std::vector<Segment> segments_of(const RunLog& log, const IdentifyConfig& cfg) {
  std::vector<Segment> out;
  std::size_t a = 0;
  const std::size_t N = log.rows();
  while (a + 1 < N) {
    std::size_t b = a + 1;
    while (b < N && log.t[b] - log.t[a] < cfg.segment) ++b;
    // A short remainder (under half a segment) joins this segment.
    if (b < N && log.t[N - 1] - log.t[b] < 0.5 * cfg.segment) b = N;
    Segment s;
    s.log = &log;
    s.a = a;
    s.b = b;
    for (std::size_t j = 0; j < log.n; ++j) s.dq0.push_back(slope(log.t, log.q[j], a, cfg.velocity_window));
    out.push_back(std::move(s));
    a = b;
  }
  return out;
}

}  // namespace pamctl::identify::detail
