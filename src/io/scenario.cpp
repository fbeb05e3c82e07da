#include "pamctl/io/scenario.hpp"

#include <fstream>
#include <sstream>

#include "pamctl/io/config_reader.hpp"

namespace pamctl {

namespace {

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

void read_two_link(ConfigSection& sec, TwoLinkParams& p) {
  p.P1 = sec.number("P1", p.P1, Range::positive());
  p.P2 = sec.number("P2", p.P2, Range::positive());
  p.length = sec.number("length", p.length, Range::positive());
  p.gravity = sec.boolean("gravity", p.gravity);
  p.g = sec.number("g", p.g, Range::non_negative());
}

void read_plant(ConfigSection sec, PlantConfig& p) {
  p.type = sec.choice("type", p.type, {"two-link"});
  read_two_link(sec, p.arm);
  p.q0 = sec.vector("initial_q", p.q0, 2);
  p.dq0 = sec.vector("initial_dq", p.dq0, 2);
  sec.finish();
}

void read_prefilter(ConfigSection sec, PrefilterConfig& f) {
  f.gain = sec.number("gain", f.gain, Range::positive());
  f.a1 = sec.number("a1", f.a1, Range::positive());
  f.a0 = sec.number("a0", f.a0, Range::positive());
  sec.finish();
}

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
    const auto c = sec.vector("centre", {e.cx, e.cy}, 2);
    const auto a = sec.vector("semi_axes", {e.ax, e.ay}, 2, Range::positive());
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

void read_controller(ConfigSection sec, ControllerConfig& c, std::size_t n) {
  c.type = sec.choice("type", c.type, {"smc"});
  auto& s = c.smc;
  s.lambda = to_eigen(sec.vector("lambda", to_std(s.lambda), n, Range::positive()));
  s.A = to_eigen(sec.vector("A", to_std(s.A), n, Range::non_negative()));
  s.K = to_eigen(sec.vector("K", to_std(s.K), n, Range::non_negative()));
  s.switching =
      sec.choice("switching", s.switching == Switching::Sign ? "sign" : "saturation", {"sign", "saturation"}) == "sign"
          ? Switching::Sign
          : Switching::Saturation;
  s.phi = to_eigen(sec.vector("boundary_layer", to_std(s.phi), n, Range::positive()));
  auto est = sec.section("estimate");
  read_two_link(est, c.estimate);
  est.finish();
  sec.finish();
}

void read_simulation(ConfigSection sec, SimulationConfig& s) {
  s.duration = sec.number("duration", s.duration, {0.0, 1e7, true, false});
  s.period = sec.number("period", s.period, {0.0, 1.0, true, false});
  s.integrator =
      sec.choice("integrator", s.integrator == Integrator::Rk4 ? "rk4" : "dopri5", {"rk4", "dopri5"}) == "rk4"
          ? Integrator::Rk4
          : Integrator::Dopri5;
  s.substeps = static_cast<int>(sec.integer("substeps", s.substeps, 1, 100000));
  s.abs_tol = sec.number("abs_tol", s.abs_tol, Range::positive());
  s.rel_tol = sec.number("rel_tol", s.rel_tol, Range::positive());
  s.divergence_limit = sec.number("divergence_limit", s.divergence_limit, Range::positive());
  if (s.duration / s.period > 1e9) sec.fail("duration", "duration / period exceeds 1e9 samples");
  sec.finish();
}

void read_metrics(ConfigSection sec, MetricsConfig& m, double duration) {
  m.t_from = sec.number("from", m.t_from, Range::non_negative());
  m.t_to = sec.number("to", std::min(m.t_to, duration), Range::non_negative());
  if (m.t_to <= m.t_from) sec.fail("to", "must be greater than 'from' (" + std::to_string(m.t_from) + ")");
  m.hf_cutoff_hz = sec.number("hf_cutoff", m.hf_cutoff_hz, Range::positive());
  sec.finish();
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& source,
                        const std::filesystem::path& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& ex) {
    throw InputError(source + ":" + std::to_string(ex.mark.line + 1) + ": YAML syntax error: " + ex.msg);
  }
  Scenario s;
  s.source = source;
  YAML::Node eff(YAML::NodeType::Map);
  ConfigSection top(root, "", source, eff);
  s.name = top.text("name", s.name);
  s.description = top.text("description", s.description);
  read_plant(top.section("plant"), s.plant);
  const std::size_t n = 2;  // the two-link plant; n-link plants come with their own type
  read_reference(top.section("reference"), s.reference, n, base_dir);
  read_controller(top.section("controller"), s.controller, n);
  read_simulation(top.section("simulation"), s.simulation);
  read_metrics(top.section("metrics"), s.metrics, s.simulation.duration);
  top.finish();
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << eff;
  s.effective_yaml = std::string(out.c_str()) + "\n";
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find('\0') != std::string::npos) throw InputError(file.string() + ": not a text file (contains NUL bytes)");
  if (text.size() > (16u << 20)) throw InputError(file.string() + ": scenario file larger than 16 MiB");
  return parse_scenario(text, file.string(), file.parent_path().empty() ? "." : file.parent_path());
}

std::vector<std::string> builtin_scenario_names() { return {"paper-steps"}; }

Scenario builtin_scenario(const std::string& name) {
  if (name == "paper-steps")
    return parse_scenario("name: paper-steps\ndescription: SMC on the paper's filtered step sequence (SPEC 3-4)\n",
                          "<built-in paper-steps>");
  std::string list;
  for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in scenario '" + name + "' (available: " + list + ")");
}

std::unique_ptr<RigidArm> make_arm(const TwoLinkParams& p) { return std::make_unique<TwoLinkArm>(p); }

std::unique_ptr<Plant> make_plant(const Scenario& s) {
  return std::make_unique<RigidArmPlant>(make_arm(s.plant.arm), to_eigen(s.plant.q0), to_eigen(s.plant.dq0));
}

std::unique_ptr<Reference> make_reference(const Scenario& s) {
  const auto& r = s.reference;
  if (r.type == "steps") return std::make_unique<StepSequenceReference>(r.steps);
  if (r.type == "sinusoid") return std::make_unique<SinusoidReference>(r.sinusoid);
  if (r.type == "ellipse") return std::make_unique<EllipseReference>(r.ellipse);
  return std::make_unique<CsvReference>(r.csv_file, 2);
}

std::unique_ptr<Controller> make_controller(const Scenario& s) {
  const auto& c = s.controller;
  return std::make_unique<SlidingModeController>(c.smc, make_arm(c.estimate));
}

}  // namespace pamctl
