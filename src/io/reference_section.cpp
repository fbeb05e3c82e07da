/// @file reference_section.cpp
/// reference: filtered steps, sinusoids, the end-effector ellipse or a CSV file.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sections.hpp"

namespace pamctl::io {

namespace {

void read_prefilter(ConfigSection sec, PrefilterConfig& f) {
  f.gain = sec.number("gain", f.gain, Range::positive());
  f.a1 = sec.number("a1", f.a1, Range::positive());
  f.a0 = sec.number("a0", f.a0, Range::positive());
  sec.finish();
}

}  // namespace

void read_reference(ConfigSection sec, ReferenceConfig& r, std::size_t n, const std::filesystem::path& base) {
  r.type = sec.choice("type", r.type, {"steps", "sinusoid", "ellipse", "csv"});
  if (r.type == "steps") {
    read_prefilter(sec.section("prefilter"), r.steps.prefilter);
    r.steps.hold = sec.number("hold", r.steps.hold, Range::positive());
    r.steps.levels = sec.matrix("levels", r.steps.levels, n);
    if (r.steps.initial.empty()) r.steps.initial.assign(n, 0.0);
    r.steps.initial = sec.vector("initial", r.steps.initial, n);
  } else if (r.type == "sinusoid") {
    r.sinusoid.offset = sec.vector("offset", r.sinusoid.offset, n);
    r.sinusoid.amplitude = sec.vector("amplitude", r.sinusoid.amplitude, n);
    r.sinusoid.frequency = sec.vector("frequency", r.sinusoid.frequency, n, Range::non_negative());
    r.sinusoid.phase = sec.vector("phase", r.sinusoid.phase, n);
  } else if (r.type == "ellipse") {
    auto& e = r.ellipse;
    e.link_length = sec.number("link_length", e.link_length, Range::positive());
    const auto c = sec.list("centre", {e.cx, e.cy}, 2);
    const auto a = sec.list("semi_axes", {e.ax, e.ay}, 2, Range::positive());
    e.cx = c[0];
    e.cy = c[1];
    e.ax = a[0];
    e.ay = a[1];
    e.period = sec.number("period", e.period, Range::positive());
    e.elbow_up = sec.choice("elbow", e.elbow_up ? "up" : "down", {"up", "down"}) == "up";
  } else {
    if (!sec.has("file"))
      sec.fail("file", "required for type csv: path of a CSV with columns t, q1..qn [, dq.., ddq..]");
    const std::string f = sec.text("file", "");
    r.csv_file = std::filesystem::path(f).is_absolute() ? std::filesystem::path(f) : base / f;
  }
  sec.finish();
}

}  // namespace pamctl::io
