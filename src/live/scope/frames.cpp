/// @file frames.cpp
/// The live scope's frames (frames.hpp): rows and loop state to the text of an SSE event.

#include "frames.hpp"

#include <nlohmann/json.hpp>
#include <vector>

namespace pamctl::live::scope_detail {

using nlohmann::json;

std::string number(double x) { return json(x).dump(); }  // non-finite: null

Frame make_frame(std::uint64_t seq, const double* rows, std::size_t n, std::size_t width, const LoopState& s) {
  json r = json::array();
  for (std::size_t i = 0; i < n; ++i) r.push_back(std::vector<double>(rows + i * width, rows + (i + 1) * width));
  Frame f{seq, {}, {}};
  f.head = R"({"seq":)" + std::to_string(seq) + R"(,"rows":)" + r.dump() + R"(,"loop":{"latency_p99_us":)" +
           number(s.p99) + R"(,"latency_max_us":)" + number(s.max) + R"(,"overruns":)" + std::to_string(s.overruns) +
           R"(,"dropped_rows":)" + std::to_string(s.dropped_rows) + R"(,"dropped_frames":)";
  f.tail = R"(},"supervisor":{"safe":)" + std::string(s.safe ? "true" : "false") + R"(,"reason":)" +
           json(s.reason).dump(-1, ' ', false, json::error_handler_t::replace) + R"(,"time":)" + number(s.safe_time) +
           R"(},"finishing":)" +
           (s.finishing.empty() ? std::string("null")
                                : json(s.finishing).dump(-1, ' ', false, json::error_handler_t::replace)) +
           "}";
  return f;
}

std::string frame_event(const Frame& f, std::uint64_t dropped) {
  return "event: frame\ndata: " + f.head + std::to_string(dropped) + f.tail + "\n\n";
}

std::string end_event(const std::string& status) {
  return "event: end\ndata: " + json{{"status", status}}.dump(-1, ' ', false, json::error_handler_t::replace) + "\n\n";
}

}  // namespace pamctl::live::scope_detail
