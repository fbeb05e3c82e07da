#include "pamctl/fdi/summary_json.hpp"

namespace pamctl::fdi {

nlohmann::ordered_json summary_json(const FdiSummary& s) {
  using J = nlohmann::ordered_json;
  const bool isolated = !s.component.empty();
  J j;
  j["detected"] = s.detected;
  j["detection_time_s"] = s.detected ? J(s.detection_time) : J(nullptr);
  j["isolation_time_s"] = isolated ? J(s.isolation_time) : J(nullptr);
  j["component"] = isolated ? J(s.component) : J(nullptr);
  j["joint"] = isolated ? J(s.joint) : J(nullptr);
  j["detail"] = s.detail;
  j["peak_statistic"] = {{"encoder", s.peak_encoder}, {"chamber", s.peak_chamber}, {"torque", s.peak_torque}};
  j["threshold"] = {{"encoder", s.threshold_encoder}, {"chamber", s.threshold_chamber}, {"torque", s.threshold_torque}};
  return j;
}

}  // namespace pamctl::fdi
