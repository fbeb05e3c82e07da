#include "pamctl/io/scenario.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "pamctl/io/config_reader.hpp"

namespace pamctl {

namespace {

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

Eigen::VectorXd repeat(const Eigen::VectorXd& v, std::size_t n) {
  return Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), v.size() ? v[0] : 0.0);
}
Eigen::MatrixXd repeat_diag(const Eigen::MatrixXd& m, std::size_t n) {
  const auto N = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(N, N, m.size() ? m(0, 1) : 0.0);
  out.diagonal().setConstant(m.size() ? m(0, 0) : 0.0);
  return out;
}

void read_two_link(ConfigSection& sec, TwoLinkParams& p) {
  p.P1 = sec.number("P1", p.P1, Range::positive());
  p.P2 = sec.number("P2", p.P2, Range::positive());
  p.length = sec.number("length", p.length, Range::positive());
  p.gravity = sec.boolean("gravity", p.gravity);
  p.g = sec.number("g", p.g, Range::non_negative());
}

void read_plant(ConfigSection sec, PlantConfig& p) {
  p.type = sec.choice("type", p.type, {"two-link", "serial"});
  if (p.type == "two-link") {
    read_two_link(sec, p.arm);
  } else {
    if (!sec.is_list("links"))
      sec.fail("links", "required for type serial: a list of {length, mass, com, inertia} per link, base to tip");
    p.serial.links.clear();
    for (auto& item : sec.section_list("links")) {
      SerialLink l;
      l.length = item.number("length", l.length, Range::positive());
      l.mass = item.number("mass", l.mass, Range::non_negative());
      l.com = item.number("com", l.length, Range::closed(0.0, l.length));
      l.inertia = item.number("inertia", l.inertia, Range::non_negative());
      item.finish();
      p.serial.links.push_back(l);
    }
    if (p.serial.links.size() > 12) sec.fail("links", "at most 12 links");
    p.serial.gravity = sec.boolean("gravity", p.serial.gravity);
    p.serial.g = sec.number("g", p.serial.g, Range::non_negative());
    try {
      p.serial.validate();
    } catch (const std::invalid_argument& e) {
      sec.fail("links", e.what());
    }
  }
  const std::size_t n = p.dof();
  if (p.q0.size() != n) p.q0.assign(n, 0.0);
  if (p.dq0.size() != n) p.dq0.assign(n, 0.0);
  p.q0 = sec.vector("initial_q", p.q0, n);
  p.dq0 = sec.vector("initial_dq", p.dq0, n);
  p.start_on_reference = sec.boolean("start_on_reference", p.start_on_reference);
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

Eigen::MatrixXd to_eigen(const std::vector<std::vector<double>>& m) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(m.size()), static_cast<Eigen::Index>(m.empty() ? 0 : m[0].size()));
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = 0; j < m[i].size(); ++j) out(idx(i), idx(j)) = m[i][j];
  return out;
}
std::vector<std::vector<double>> to_std(const Eigen::MatrixXd& m) {
  std::vector<std::vector<double>> out(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out[static_cast<std::size_t>(i)].push_back(m(i, j));
  return out;
}

Eigen::MatrixXd square(ConfigSection& sec, const std::string& key, const Eigen::MatrixXd& def, std::size_t n, Range r) {
  const auto m = sec.matrix(key, to_std(def), n, r);
  for (const auto& row : m)
    if (row.size() != n) sec.fail(key, "expected " + std::to_string(n) + " rows of " + std::to_string(n) + " numbers");
  return to_eigen(m);
}

const std::vector<std::string> kMfPresets{"paper-eq46", "paper-eq46-5"};

fuzzy::InputPartition read_partition(ConfigSection& sec, const std::string& key, const std::string& def) {
  if (!sec.is_list(key)) {
    const std::string name = sec.choice(key, def, kMfPresets);
    return name == "paper-eq46" ? fuzzy::paper_eq46_partition() : fuzzy::paper_eq46_partition5();
  }
  std::vector<fuzzy::MembershipFunction> mfs;
  for (auto& item : sec.section_list(key)) {
    fuzzy::MembershipFunction mf;
    mf.name = item.text("name", "MF" + std::to_string(mfs.size() + 1));
    const std::string shape =
        item.choice("shape", "gaussian", {"gaussian", "triangular", "sigmoid-left", "sigmoid-right"});
    const std::size_t np = shape == "triangular" ? 3 : 2;
    const auto p = item.vector("params", {}, np);
    mf.shape = shape == "gaussian"       ? fuzzy::MfShape::Gaussian
               : shape == "triangular"   ? fuzzy::MfShape::Triangular
               : shape == "sigmoid-left" ? fuzzy::MfShape::SigmoidLeft
                                         : fuzzy::MfShape::SigmoidRight;
    for (std::size_t i = 0; i < np; ++i) mf.p[i] = p[i];
    try {
      mf.validate();
    } catch (const std::invalid_argument& e) {
      item.fail("params", e.what());
    }
    item.finish();
    mfs.push_back(mf);
  }
  return fuzzy::InputPartition(std::move(mfs));
}

void read_eafsmc(ConfigSection& sec, EafsmcConfig& c, std::size_t n) {
  const std::string set = sec.choice("parameter_set", "tuned", {"tuned", "paper-corrected", "paper-literal"});
  c = eafsmc_preset(set);
  if (static_cast<std::size_t>(c.lambda.size()) != n) {  // presets are written for two joints
    for (auto* v : {&c.lambda, &c.chi_f, &c.chi_h, &c.robust_K, &c.robust_phi}) *v = repeat(*v, n);
    c.chi_b = repeat_diag(c.chi_b, n);
    c.B0 = repeat_diag(c.B0, n);
  }
  c.lambda = to_eigen(sec.vector("lambda", to_std(c.lambda), n, Range::positive()));
  c.mf_grid = read_partition(sec, "mf_grid", "paper-eq46");
  c.mf_single = read_partition(sec, "mf_single", "paper-eq46");
  c.chi_f = to_eigen(sec.vector("chi_f", to_std(c.chi_f), n, Range::non_negative()));
  c.chi_b = square(sec, "chi_b", c.chi_b, n, Range::non_negative());
  c.chi_h = to_eigen(sec.vector("chi_h", to_std(c.chi_h), n, Range::non_negative()));
  c.B0 = square(sec, "B0", c.B0, n, Range::any());
  c.theta_f0 = sec.number("theta_f0", c.theta_f0);
  c.theta_h0 = sec.number("theta_h0", c.theta_h0);
  c.printed_sign =
      sec.choice("adaptation_sign", c.printed_sign ? "printed" : "corrected", {"corrected", "printed"}) == "printed";
  c.tau_in_b_law = sec.boolean("tau_in_b_law", c.tau_in_b_law);
  auto pr = sec.section("projection");
  c.projection = pr.boolean("enabled", c.projection);
  c.sigma_min = pr.number("sigma_min", c.sigma_min, Range::positive());
  c.sigma_max = pr.number("sigma_max", c.sigma_max, Range::positive());
  c.skew_max = pr.number("skew_max", c.skew_max, Range::non_negative());
  if (c.projection && c.sigma_max <= c.sigma_min) pr.fail("sigma_max", "must be greater than sigma_min");
  pr.finish();
  auto rb = sec.section("robust");
  c.robust_K = to_eigen(rb.vector("K", to_std(c.robust_K), n, Range::non_negative()));
  c.robust_phi = to_eigen(rb.vector("boundary_layer", to_std(c.robust_phi), n, Range::positive()));
  rb.finish();
  c.lyapunov_s_bound = sec.number("lyapunov_s_bound", c.lyapunov_s_bound, Range::positive());
  c.sparse_threshold = sec.number("sparse_threshold", c.sparse_threshold, {0.0, 1.0, false, true});
  c.sparse_rule_threshold = sec.number("sparse_rule_threshold", c.sparse_rule_threshold, {0.0, 1.0, false, true});
  try {
    Eafsmc probe(c);  // validates cross-key constraints (B0 inside the projection set, ...)
  } catch (const std::invalid_argument& e) {
    sec.fail("B0", e.what());
  }
}

void read_smc(ConfigSection& sec, ControllerConfig& c, std::size_t n) {
  auto& s = c.smc;
  s.lambda = to_eigen(sec.vector("lambda", to_std(s.lambda), n, Range::positive()));
  s.A = to_eigen(sec.vector("A", to_std(s.A), n, Range::non_negative()));
  s.K = to_eigen(sec.vector("K", to_std(s.K), n, Range::non_negative()));
  s.switching =
      sec.choice("switching", s.switching == Switching::Sign ? "sign" : "saturation", {"sign", "saturation"}) == "sign"
          ? Switching::Sign
          : Switching::Saturation;
  s.phi = to_eigen(sec.vector("boundary_layer", to_std(s.phi), n, Range::positive()));
}

void read_estimate(ConfigSection& sec, ControllerConfig& c) {
  auto est = sec.section("estimate");
  read_two_link(est, c.estimate);
  est.finish();
}

void read_pid(ConfigSection& sec, PidConfig& p, std::size_t n) {
  p.lambda = to_eigen(sec.vector("lambda", to_std(p.lambda), n, Range::positive()));
  p.Kp = to_eigen(sec.vector("Kp", to_std(p.Kp), n, Range::non_negative()));
  p.Ki = to_eigen(sec.vector("Ki", to_std(p.Ki), n, Range::non_negative()));
  p.Kd = to_eigen(sec.vector("Kd", to_std(p.Kd), n, Range::non_negative()));
  p.derivative = sec.choice("derivative", p.derivative == PidDerivative::Velocity ? "velocity" : "filtered-difference",
                            {"velocity", "filtered-difference"}) == "velocity"
                     ? PidDerivative::Velocity
                     : PidDerivative::FilteredDifference;
  p.Tf = sec.number("Tf", p.Tf, Range::positive());
  p.u_max = to_eigen(sec.vector("u_max", to_std(p.u_max), n, Range::positive()));
}

void read_ctc(ConfigSection& sec, ControllerConfig& c, std::size_t n) {
  auto& k = c.ctc;
  k.lambda = to_eigen(sec.vector("lambda", to_std(k.lambda), n, Range::positive()));
  k.Kp = to_eigen(sec.vector("Kp", to_std(k.Kp), n, Range::non_negative()));
  k.Kd = to_eigen(sec.vector("Kd", to_std(k.Kd), n, Range::non_negative()));
  read_estimate(sec, c);
}

void read_fsmc(ConfigSection& sec, FsmcConfig& f, const std::string& type, std::size_t n) {
  f.mode = type == "fsmc" ? FsmcMode::Static : type == "sofsmc" ? FsmcMode::SelfOrganizing : FsmcMode::Adaptive;
  f.lambda = to_eigen(sec.vector("lambda", to_std(f.lambda), n, Range::positive()));
  f.inputs =
      sec.choice("input_set", f.inputs == FsmcInputs::SurfacePair ? "s-ds" : "e-de-all", {"s-ds", "e-de-all"}) == "s-ds"
          ? FsmcInputs::SurfacePair
          : FsmcInputs::AllJointErrors;
  f.mfs = static_cast<int>(sec.integer("mfs", f.mfs, 3, 15));
  if (f.mfs % 2 == 0) sec.fail("mfs", "expected an odd number of membership functions (3, 5, 7, ...)");
  f.G_s = sec.number("G_s", f.G_s, Range::positive());
  f.G_ds = sec.number("G_ds", f.G_ds, Range::positive());
  f.G_e = sec.number("G_e", f.G_e, Range::positive());
  f.G_de = sec.number("G_de", f.G_de, Range::positive());
  f.G_u = to_eigen(sec.vector("G_u", to_std(f.G_u), n, Range::positive()));
  f.ds_cutoff_hz = sec.number("ds_cutoff", f.ds_cutoff_hz, Range::positive());
  f.warm_start =
      sec.choice("table_init", f.warm_start ? "anti-diagonal" : "zero", {"anti-diagonal", "zero"}) == "anti-diagonal";
  if (f.mode != FsmcMode::Static) {
    f.eta = sec.number("eta", f.eta, Range::non_negative());
    f.W_s = sec.number("W_s", f.W_s, Range::closed(0.0, 1.0));
    f.delay = static_cast<int>(sec.integer("delay", f.delay, 0, 1000));
    f.dead_zone = sec.number("dead_zone", f.dead_zone, Range::non_negative());
  }
  if (f.mode == FsmcMode::Adaptive) {
    f.gamma_eta = sec.number("gamma_eta", f.gamma_eta, Range::non_negative());
    f.gamma_W = sec.number("gamma_W", f.gamma_W, Range::non_negative());
    f.eta_min = sec.number("eta_min", f.eta_min, Range::non_negative());
    f.eta_max = sec.number("eta_max", f.eta_max, Range::non_negative());
    if (f.eta_max < f.eta_min) sec.fail("eta_max", "must be >= eta_min");
  }
}

void read_fcmac(ConfigSection& sec, FcmacSmcConfig& f, std::size_t n) {
  f.lambda = to_eigen(sec.vector("lambda", to_std(f.lambda), n, Range::positive()));
  f.G_s = to_eigen(sec.vector("G_s", to_std(f.G_s), n, Range::positive()));
  f.G_ds = to_eigen(sec.vector("G_ds", to_std(f.G_ds), n, Range::non_negative()));
  f.ds_cutoff_hz = sec.number("ds_cutoff", f.ds_cutoff_hz, Range::positive());
  f.n_layers = static_cast<int>(sec.integer("layers", f.n_layers, 1, 64));
  f.n_fields = static_cast<int>(sec.integer("fields", f.n_fields, 2, 256));
  f.width = sec.number("width", f.width, Range::non_negative());
  f.support_widths = sec.number("support_widths", f.support_widths, Range::positive());
  f.K_s = to_eigen(sec.vector("K_s", to_std(f.K_s), n, Range::non_negative()));
  f.phi = to_eigen(sec.vector("boundary_layer", to_std(f.phi), n, Range::positive()));
  f.A = to_eigen(sec.vector("A", to_std(f.A), n, Range::non_negative()));
  f.learning = sec.boolean("learning", f.learning);
  f.law = sec.choice("law", f.law == FcmacLaw::FeedbackError ? "feedback-error" : "lyapunov",
                     {"feedback-error", "lyapunov"}) == "feedback-error"
              ? FcmacLaw::FeedbackError
              : FcmacLaw::Lyapunov;
  f.eta = sec.number("eta", f.eta, Range::non_negative());
  f.gamma = sec.number("gamma", f.gamma, Range::non_negative());
  f.sigma = sec.number("sigma", f.sigma, Range::non_negative());
  f.sigma_modification = sec.boolean("sigma_modification", f.sigma_modification);
  f.w_max = sec.number("w_max", f.w_max, Range::positive());
  f.w0 = sec.number("w0", f.w0);
  try {
    FcmacSmc probe(f);
  } catch (const std::invalid_argument& e) {
    sec.fail("layers", e.what());
  }
}

void broadcast_defaults(ControllerConfig& c, std::size_t n) {
  for (auto* v : {&c.smc.lambda,        &c.smc.A,        &c.smc.K,        &c.smc.phi,
                  &c.eafsmc.lambda,     &c.eafsmc.chi_f, &c.eafsmc.chi_h, &c.eafsmc.robust_K,
                  &c.eafsmc.robust_phi, &c.fsmc.lambda,  &c.fsmc.G_u,     &c.fcmac.lambda,
                  &c.fcmac.G_s,         &c.fcmac.G_ds,   &c.fcmac.K_s,    &c.fcmac.phi,
                  &c.fcmac.A,           &c.pid.Kp,       &c.pid.Ki,       &c.pid.Kd,
                  &c.pid.u_max,         &c.pid.lambda,   &c.ctc.Kp,       &c.ctc.Kd,
                  &c.ctc.lambda})
    *v = repeat(*v, n);
  c.eafsmc.chi_b = repeat_diag(c.eafsmc.chi_b, n);
  c.eafsmc.B0 = repeat_diag(c.eafsmc.B0, n);
}

void read_controller(ConfigSection sec, ControllerConfig& c, std::size_t n, const std::string& forced = "") {
  c.type = forced.empty() ? sec.choice("type", c.type, controller_types()) : forced;
  if (!forced.empty() && sec.has("type") && sec.choice("type", forced, controller_types()) != forced)
    sec.fail("type", "must be " + forced + " inside controllers." + forced);
  if (c.type == "eafsmc") {
    read_eafsmc(sec, c.eafsmc, n);
  } else if (c.type == "smc") {
    read_smc(sec, c, n);
    read_estimate(sec, c);
  } else if (c.type == "pid") {
    read_pid(sec, c.pid, n);
  } else if (c.type == "ctc") {
    read_ctc(sec, c, n);
  } else if (c.type == "fcmac-smc") {
    read_fcmac(sec, c.fcmac, n);
  } else {
    read_fsmc(sec, c.fsmc, c.type, n);
  }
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
  s.error_limit = sec.number("error_limit", s.error_limit, Range::positive());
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
    const std::vector<YAML::Node> docs = YAML::LoadAll(yaml_text);
    if (docs.size() > 1) {
      // Line of the separator that opens the second document: the first "---" at a line start,
      // or the second one when the text itself opens with "---".
      std::vector<std::size_t> marks;
      for (std::size_t p = yaml_text.find("---"); p != std::string::npos; p = yaml_text.find("---", p + 3))
        if (p == 0 || yaml_text[p - 1] == '\n') marks.push_back(p);
      const std::size_t at = !marks.empty() && marks[0] == 0 && marks.size() > 1 ? marks[1]
                             : !marks.empty() && marks[0] != 0                   ? marks[0]
                                                                                 : std::string::npos;
      const std::size_t line = at == std::string::npos
                                   ? static_cast<std::size_t>(docs[1].Mark().line + 1)
                                   : static_cast<std::size_t>(std::count(
                                         yaml_text.begin(), yaml_text.begin() + static_cast<long>(at), '\n')) +
                                         1;
      throw InputError(source + ":" + std::to_string(line) +
                       ": a second YAML document ('---') is not allowed: a scenario is one document");
    }
    if (!docs.empty()) root = docs[0];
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
  const std::size_t n = s.plant.dof();
  if (n != 2) {  // per-joint defaults are written for two joints: repeat joint 1's value
    broadcast_defaults(s.controller, n);
    s.reference.steps.initial.clear();
  }
  read_reference(top.section("reference"), s.reference, n, base_dir);
  read_controller(top.section("controller"), s.controller, n);
  if (s.plant.type == "serial" && (s.controller.type == "smc" || s.controller.type == "ctc"))
    throw InputError(s.source + ": key 'controller.type': " + s.controller.type +
                     " needs an estimated model and supports plant type two-link only (for serial plants use "
                     "eafsmc, fsmc, sofsmc, asofsmc, fcmac-smc or pid)");
  if (n != 2 && s.reference.type == "ellipse")
    throw InputError(s.source + ": key 'reference.type': ellipse needs the two-link plant");
  top.allow("controllers");
  if (top.has("controllers")) {
    auto cs = top.section("controllers");
    for (const auto& t : controller_types()) {
      cs.allow(t);
      if (cs.has(t)) read_controller(cs.section(t), s.controllers[t], n, t);
    }
    cs.finish();
  }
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
  bool content = false;  // anything but blank lines and comments?
  for (std::size_t p = 0; p < text.size() && !content;) {
    const std::size_t e = std::min(text.find('\n', p), text.size());
    const std::size_t f = text.find_first_not_of(" \t\r", p);
    content = f < e && text[f] != '#';
    p = e + 1;
  }
  if (!content)
    throw InputError(file.string() +
                     ": empty scenario file (only blank lines or comments; run pamctl without a file "
                     "for the built-in default)");
  return parse_scenario(text, file.string(), file.parent_path().empty() ? "." : file.parent_path());
}

std::vector<std::string> builtin_scenario_names() { return {"paper-steps", "paper-ellipse"}; }

Scenario builtin_scenario(const std::string& name) {
  if (name == "paper-steps")
    return parse_scenario("name: paper-steps\ndescription: SMC on the paper's filtered step sequence (SPEC 3-4)\n",
                          "<built-in paper-steps>");
  if (name == "paper-ellipse")
    return parse_scenario(
        "name: paper-ellipse\n"
        "description: end-effector ellipse of Figure 13 (SPEC 3), two laps, starting on the path\n"
        "plant: {start_on_reference: true}\n"
        "reference: {type: ellipse, link_length: 1, centre: [1, 1], semi_axes: [0.4, 0.2], period: 10, "
        "elbow: down}\n",
        "<built-in paper-ellipse>");
  std::string list;
  for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in scenario '" + name + "' (available: " + list + ")");
}

std::unique_ptr<RigidArm> make_arm(const TwoLinkParams& p) { return std::make_unique<TwoLinkArm>(p); }

std::unique_ptr<Plant> make_plant(const Scenario& s) {
  auto arm = [&]() -> std::unique_ptr<RigidArm> {
    if (s.plant.type == "serial") return std::make_unique<SerialArm>(s.plant.serial);
    return make_arm(s.plant.arm);
  };
  if (s.plant.start_on_reference) {
    const auto ref = make_reference(s);
    ReferenceSample r(ref->dof());
    ref->sample(0.0, r);
    return std::make_unique<RigidArmPlant>(arm(), r.q, r.dq);
  }
  return std::make_unique<RigidArmPlant>(arm(), to_eigen(s.plant.q0), to_eigen(s.plant.dq0));
}

std::unique_ptr<Reference> make_reference(const Scenario& s) {
  const auto& r = s.reference;
  if (r.type == "steps") return std::make_unique<StepSequenceReference>(r.steps);
  if (r.type == "sinusoid") return std::make_unique<SinusoidReference>(r.sinusoid);
  if (r.type == "ellipse") return std::make_unique<EllipseReference>(r.ellipse);
  return std::make_unique<CsvReference>(r.csv_file, s.plant.dof());
}

const std::vector<std::string>& controller_types() {
  static const std::vector<std::string> types{"smc", "eafsmc", "fsmc", "sofsmc", "asofsmc", "fcmac-smc", "pid", "ctc"};
  return types;
}

std::unique_ptr<Controller> make_controller(const ControllerConfig& c) {
  if (c.type == "eafsmc") return std::make_unique<Eafsmc>(c.eafsmc);
  if (c.type == "smc") return std::make_unique<SlidingModeController>(c.smc, make_arm(c.estimate));
  if (c.type == "pid") return std::make_unique<PidController>(c.pid);
  if (c.type == "fcmac-smc") return std::make_unique<FcmacSmc>(c.fcmac);
  if (c.type == "ctc") return std::make_unique<ComputedTorqueController>(c.ctc, make_arm(c.estimate));
  if (c.type == "fsmc" || c.type == "sofsmc" || c.type == "asofsmc") {
    FsmcConfig f = c.fsmc;
    f.mode = c.type == "fsmc" ? FsmcMode::Static : c.type == "sofsmc" ? FsmcMode::SelfOrganizing : FsmcMode::Adaptive;
    return std::make_unique<FuzzySlidingModeController>(f);
  }
  throw InputError("unknown controller type '" + c.type + "'");
}

std::unique_ptr<Controller> make_controller(const Scenario& s) { return make_controller(s.controller); }

Scenario with_controller(const Scenario& s, const std::string& type) {
  const auto& types = controller_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    std::string list;
    for (const auto& t : types) list += (list.empty() ? "" : ", ") + t;
    throw InputError("unknown controller '" + type + "' (available: " + list + ")");
  }
  Scenario out = s;
  if (s.controller.type == type) return out;
  if (const auto it = s.controllers.find(type); it != s.controllers.end()) {
    out.controller = it->second;
  } else {
    out.controller = ControllerConfig{};
    out.controller.type = type;
  }
  return out;
}

EafsmcConfig eafsmc_preset(const std::string& name) {
  // The struct defaults are the tuned set: from the sweep in docs/paper.md, a faster F̂
  // (χ_f = 2e4) and a slow B̂ (χ_b = 5) reach max |e| < 1.3e-3 rad for t >= 5 s, while
  // χ_b = 4.5e3 diverges in long runs. The paper sets restore the printed gains
  // (χ_f = χ_b = 4.5e3; χ_h = 0.02 and B0 = diag(1, 2) are printed values in every set).
  EafsmcConfig c;
  c.parameter_set = name;
  if (name == "paper-literal" || name == "paper-corrected") {
    c.chi_f.setConstant(4.5e3);
    c.chi_b.setConstant(4.5e3);
  }
  if (name == "paper-literal") {
    c.printed_sign = true;
    c.tau_in_b_law = false;
    c.projection = false;
  } else if (name != "paper-corrected" && name != "tuned") {
    throw InputError("unknown EAFSMC parameter set '" + name + "' (available: tuned, paper-corrected, paper-literal)");
  }
  return c;
}

}  // namespace pamctl
