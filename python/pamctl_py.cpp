// The Python module `pamctl` (issue 21, part 3; python/README.md): scenarios run in memory
// (run, compare) and the library's controllers, plants and references for users' own loops.
// The objects are the C++ ones; the bindings allocate their numpy outputs (the real-time path,
// Controller::update, is untouched).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/error.hpp"
#include "pamctl/io/scenario.hpp"
#include "pamctl/model/plant.hpp"
#include "pamctl/reference/reference.hpp"
#include "pamctl/study/run.hpp"
#include "pamctl/types.hpp"
#include "pamctl/version.hpp"

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A scenario from what Python users hand over: a dict (serialised as JSON, which is YAML flow),
/// an os.PathLike or a str naming an existing file, a YAML text (a newline or a ':'), or the name
/// of a built-in scenario.
pamctl::Scenario to_scenario(const py::object& obj) {
  if (py::isinstance<pamctl::Scenario>(obj)) return obj.cast<pamctl::Scenario>();
  if (py::isinstance<py::dict>(obj)) {
    const std::string text = py::module_::import("json").attr("dumps")(obj).cast<std::string>();
    return pamctl::parse_scenario(text, "<dict>");
  }
  if (!py::isinstance<py::str>(obj)) {
    if (py::hasattr(obj, "__fspath__")) {
      const std::string path = py::module_::import("os").attr("fspath")(obj).cast<std::string>();
      return pamctl::load_scenario(path);
    }
    throw py::type_error("scenario: expected a built-in name, a YAML string, a path or a dict");
  }
  const std::string s = obj.cast<std::string>();
  if (s.find('\n') != std::string::npos) return pamctl::parse_scenario(s, "<string>");
  std::error_code ec;
  if (!s.empty() && std::filesystem::is_regular_file(s, ec)) return pamctl::load_scenario(s);
  if (s.find(':') != std::string::npos) return pamctl::parse_scenario(s, "<string>");
  return pamctl::builtin_scenario(s);
}

pamctl::Scenario to_scenario(const py::object& obj, const py::object& controller) {
  pamctl::Scenario s = to_scenario(obj);
  if (!controller.is_none()) s = pamctl::with_controller(s, controller.cast<std::string>());
  return s;
}

py::array_t<double> to_array(const double* data, std::size_t n) {
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  std::copy(data, data + n, a.mutable_data());
  return a;
}

/// Copies a 1-D array of `n` values into `out` (ValueError naming `what` on a wrong size).
void from_array(const Array& a, std::size_t n, const char* what, double* out) {
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
    throw py::value_error(std::string(what) + ": expected a 1-D array of " + std::to_string(n) + " values");
  std::copy(a.data(), a.data() + n, out);
}

void from_array(const Array& a, const char* what, Eigen::VectorXd& out) {
  from_array(a, static_cast<std::size_t>(out.size()), what, out.data());
}

/// One run's outcome as Python objects (built once).
struct Result {
  py::dict log;
  py::dict metrics;
  std::string config;
  std::string controller;
  std::string scenario;
  bool aborted = false;
  std::string abort_reason;
  bool safe_state = false;

  [[nodiscard]] py::dict to_dict() const {
    py::dict d;
    py::dict log_lists;
    for (auto item : log) log_lists[item.first] = item.second.attr("tolist")();
    d["scenario"] = scenario;
    d["controller"] = controller;
    d["log"] = log_lists;
    d["metrics"] = py::module_::import("copy").attr("deepcopy")(metrics);
    d["config"] = config;
    d["aborted"] = aborted;
    d["abort_reason"] = abort_reason;
    d["safe_state"] = safe_state;
    return d;
  }
};

Result make_result(const pamctl::Scenario& s, const pamctl::RunOutcome& r) {
  Result out;
  const pamctl::SignalLog& log = r.sim.log;
  const std::size_t rows = log.rows();
  for (std::size_t c = 0; c < log.cols(); ++c) {
    py::array_t<double> a(static_cast<py::ssize_t>(rows));
    double* p = a.mutable_data();
    for (std::size_t k = 0; k < rows; ++k) p[k] = log.at(k, c);
    out.log[py::str(log.names()[c])] = a;
  }
  const pamctl::Metrics& m = r.metrics;
  auto joints = [&m](double pamctl::JointMetrics::*field) {
    py::list l;
    for (const auto& j : m.joints) l.append(j.*field);
    return l;
  };
  out.metrics["rmse"] = joints(&pamctl::JointMetrics::rmse);
  out.metrics["max_abs_e"] = joints(&pamctl::JointMetrics::max_abs_e);
  out.metrics["iae"] = joints(&pamctl::JointMetrics::iae);
  out.metrics["itae"] = joints(&pamctl::JointMetrics::itae);
  out.metrics["energy"] = joints(&pamctl::JointMetrics::energy);
  out.metrics["total_variation"] = joints(&pamctl::JointMetrics::total_variation);
  out.metrics["tv_rate"] = joints(&pamctl::JointMetrics::tv_rate);
  out.metrics["hf_ratio"] = joints(&pamctl::JointMetrics::hf_ratio);
  out.metrics["rms_s"] = joints(&pamctl::JointMetrics::rms_s);
  out.metrics["window_from"] = m.window_from;
  out.metrics["window_to"] = m.window_to;
  out.metrics["samples"] = m.samples;
  out.config = s.effective_yaml;
  out.controller = r.controller;
  out.scenario = s.name;
  out.aborted = r.sim.aborted;
  out.abort_reason = r.sim.abort_reason;
  out.safe_state = r.sim.safe_state;
  return out;
}

Result run_scenario(const pamctl::Scenario& s, bool lyapunov) {
  pamctl::RunOutcome r;
  {
    py::gil_scoped_release unlocked;
    r = pamctl::simulate_scenario(s, lyapunov);
  }
  return make_result(s, r);
}

/// A scenario's controller, driven by the user's loop.
class PyController {
 public:
  PyController(const py::object& scenario, const py::object& controller)
      : s_(to_scenario(scenario, controller)), ctrl_(pamctl::make_controller(s_)), m_(ctrl_->dof()), r_(ctrl_->dof()) {}

  [[nodiscard]] std::size_t dof() const noexcept { return ctrl_->dof(); }
  [[nodiscard]] std::string name() const { return std::string(ctrl_->name()); }

  void reset(const Array& q, const Array& dq, const Array& q_d, const Array& dq_d, const Array& ddq_d,
             const std::optional<Array>& p) {
    fill(q, dq, q_d, dq_d, ddq_d, p);
    ctrl_->reset(m_, r_);
  }

  py::array_t<double> update(double t, double dt, const Array& q, const Array& dq, const Array& q_d, const Array& dq_d,
                             const Array& ddq_d, const std::optional<Array>& p) {
    fill(q, dq, q_d, dq_d, ddq_d, p);
    py::array_t<double> u(static_cast<py::ssize_t>(dof()));
    std::fill(u.mutable_data(), u.mutable_data() + dof(), 0.0);
    Eigen::Map<Eigen::VectorXd> um(u.mutable_data(), static_cast<Eigen::Index>(dof()));
    if (const auto st = ctrl_->update(t, dt, m_, r_, um); st != pamctl::ControlStatus::Ok)
      throw std::runtime_error(std::string(pamctl::to_string(st)));
    return u;
  }

  [[nodiscard]] py::array_t<double> surface() const {
    const Eigen::VectorXd& s = ctrl_->surface();
    return to_array(s.data(), static_cast<std::size_t>(s.size()));
  }

 private:
  void fill(const Array& q, const Array& dq, const Array& q_d, const Array& dq_d, const Array& ddq_d,
            const std::optional<Array>& p) {
    from_array(q, "q", m_.q);
    from_array(dq, "dq", m_.dq);
    from_array(q_d, "q_d", r_.q);
    from_array(dq_d, "dq_d", r_.dq);
    from_array(ddq_d, "ddq_d", r_.ddq);
    if (p) {
      const Array& pa = *p;
      if (pa.ndim() != 1) throw py::value_error("p: expected a 1-D array");
      m_.p.resize(pa.shape(0));
      from_array(pa, "p", m_.p);
    } else {
      m_.p.resize(0);
    }
  }

  pamctl::Scenario s_;
  std::unique_ptr<pamctl::Controller> ctrl_;
  pamctl::Measurement m_;
  pamctl::ReferenceSample r_;
};

/// A scenario's plant ẋ = f(t, x, u), for users' own integrators.
class PyPlant {
 public:
  explicit PyPlant(const py::object& scenario) : s_(to_scenario(scenario)), plant_(pamctl::make_plant(s_)) {}
  [[nodiscard]] const pamctl::Plant& plant() const noexcept { return *plant_; }

  [[nodiscard]] py::array_t<double> initial_state() const {
    py::array_t<double> x(static_cast<py::ssize_t>(plant_->state_size()));
    plant_->initial_state(std::span<double>(x.mutable_data(), plant_->state_size()));
    return x;
  }

  [[nodiscard]] py::array_t<double> derivative(double t, const Array& x, const Array& u) const {
    const std::size_t nx = plant_->state_size(), nu = plant_->input_size();
    std::vector<double> xv(nx), uv(nu);
    from_array(x, nx, "x", xv.data());
    from_array(u, nu, "u", uv.data());
    py::array_t<double> dx(static_cast<py::ssize_t>(nx));
    plant_->derivative(t, xv, uv, std::span<double>(dx.mutable_data(), nx));
    return dx;
  }

  [[nodiscard]] py::tuple joints(const Array& x) const {
    const std::size_t nx = plant_->state_size();
    std::vector<double> xv(nx);
    from_array(x, nx, "x", xv.data());
    pamctl::Measurement m(plant_->dof());
    plant_->joints(xv, m);
    return py::make_tuple(to_array(m.q.data(), plant_->dof()), to_array(m.dq.data(), plant_->dof()));
  }

 private:
  pamctl::Scenario s_;
  std::unique_ptr<pamctl::Plant> plant_;
};

/// A scenario's reference trajectory.
class PyReference {
 public:
  explicit PyReference(const py::object& scenario) : s_(to_scenario(scenario)), ref_(pamctl::make_reference(s_)) {}
  [[nodiscard]] std::size_t dof() const noexcept { return ref_->dof(); }
  [[nodiscard]] py::tuple sample(double t) const {
    pamctl::ReferenceSample r(ref_->dof());
    ref_->sample(t, r);
    const std::size_t n = ref_->dof();
    return py::make_tuple(to_array(r.q.data(), n), to_array(r.dq.data(), n), to_array(r.ddq.data(), n));
  }

 private:
  pamctl::Scenario s_;
  std::unique_ptr<pamctl::Reference> ref_;
};

}  // namespace

PYBIND11_MODULE(pamctl, m) {
  m.doc() = "pamctl: robust adaptive control of pneumatic-artificial-muscle manipulators";
  m.attr("__version__") = pamctl::version_string();
  py::register_exception<pamctl::InputError>(m, "InputError", PyExc_ValueError);

  py::class_<pamctl::Scenario>(m, "Scenario", "A parsed scenario (pamctl.scenario(...))")
      .def_readonly("name", &pamctl::Scenario::name)
      .def_readonly("description", &pamctl::Scenario::description)
      .def_readonly("source", &pamctl::Scenario::source)
      .def_property_readonly("config", [](const pamctl::Scenario& s) { return s.effective_yaml; })
      .def_property_readonly("controller", [](const pamctl::Scenario& s) { return s.controller.type; })
      .def("__repr__", [](const pamctl::Scenario& s) { return "<pamctl.Scenario '" + s.name + "'>"; });

  m.def(
      "scenario", [](const py::object& s, const py::object& c) { return to_scenario(s, c); }, py::arg("scenario"),
      py::arg("controller") = py::none(),
      "Parses a scenario (built-in name, YAML text, path or dict), optionally with its controller switched");
  m.def("builtin_scenarios", &pamctl::builtin_scenario_names, "The built-in scenarios' names");

  py::class_<Result>(m, "Result", "One run: log, metrics, effective configuration")
      .def_readonly("log", &Result::log, "dict signal name -> 1-D float64 array (the log's columns)")
      .def_readonly("metrics", &Result::metrics, "dict: per-joint lists (rmse, max_abs_e, ...), window_from/to")
      .def_readonly("config", &Result::config, "the effective configuration (YAML)")
      .def_readonly("controller", &Result::controller)
      .def_readonly("scenario", &Result::scenario)
      .def_readonly("aborted", &Result::aborted)
      .def_readonly("abort_reason", &Result::abort_reason)
      .def_readonly("safe_state", &Result::safe_state)
      .def("to_dict", &Result::to_dict, "plain dicts and lists")
      .def("__repr__", [](const Result& r) {
        return "<pamctl.Result " + r.scenario + " / " + r.controller + (r.aborted ? " (aborted)>" : ">");
      });

  m.def(
      "run",
      [](const py::object& s, const py::object& c, bool lyapunov) { return run_scenario(to_scenario(s, c), lyapunov); },
      py::arg("scenario"), py::arg("controller") = py::none(), py::arg("lyapunov") = true,
      "Runs a scenario in memory (no files written) and returns a Result");
  m.def(
      "compare",
      [](const py::object& s, const std::vector<std::string>& controllers, bool lyapunov) {
        const pamctl::Scenario base = to_scenario(s);
        py::dict out;
        for (const auto& c : controllers) out[py::str(c)] = run_scenario(pamctl::with_controller(base, c), lyapunov);
        return out;
      },
      py::arg("scenario"), py::arg("controllers"), py::arg("lyapunov") = true,
      "Runs the scenario with each controller: dict controller -> Result");

  py::class_<PyController>(m, "Controller", "A scenario's controller, for your own loop")
      .def(py::init<const py::object&, const py::object&>(), py::arg("scenario"), py::arg("controller") = py::none())
      .def_property_readonly("dof", &PyController::dof)
      .def_property_readonly("name", &PyController::name)
      .def("reset", &PyController::reset, py::arg("q"), py::arg("dq"), py::arg("q_d"), py::arg("dq_d"),
           py::arg("ddq_d"), py::arg("p") = py::none())
      .def("update", &PyController::update, py::arg("t"), py::arg("dt"), py::arg("q"), py::arg("dq"), py::arg("q_d"),
           py::arg("dq_d"), py::arg("ddq_d"), py::arg("p") = py::none(),
           "The command u (size dof); RuntimeError when the controller's status is not ok")
      .def("surface", &PyController::surface, "the sliding surface of the last update (empty without one)");

  py::class_<PyPlant>(m, "Plant", "A scenario's plant dx/dt = f(t, x, u), for your own integrator")
      .def(py::init<const py::object&>(), py::arg("scenario"))
      .def_property_readonly("dof", [](const PyPlant& p) { return p.plant().dof(); })
      .def_property_readonly("state_size", [](const PyPlant& p) { return p.plant().state_size(); })
      .def_property_readonly("input_size", [](const PyPlant& p) { return p.plant().input_size(); })
      .def_property_readonly("input_name", [](const PyPlant& p) { return p.plant().input_name(); })
      .def("initial_state", &PyPlant::initial_state)
      .def("derivative", &PyPlant::derivative, py::arg("t"), py::arg("x"), py::arg("u"))
      .def("joints", &PyPlant::joints, py::arg("x"), "(q, dq) of state x");

  py::class_<PyReference>(m, "Reference", "A scenario's reference trajectory")
      .def(py::init<const py::object&>(), py::arg("scenario"))
      .def_property_readonly("dof", &PyReference::dof)
      .def("sample", &PyReference::sample, py::arg("t"), "(q_d, dq_d, ddq_d) at time t");
}
