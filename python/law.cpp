// A control law written in Python, in pamctl's loop (law.hpp).
#include "law.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "pamctl/control/registry.hpp"
#include "pamctl/interrupt.hpp"

namespace pamctl::python {

namespace {

/// The error as Python prints it: the traceback and the exception (GIL held).
std::string describe(const py::error_already_set& e) {
  try {
    const py::object lines = py::module_::import("traceback").attr("format_exception")(e.type(), e.value(), e.trace());
    std::string text = py::str("").attr("join")(lines).cast<std::string>();
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
  } catch (...) {
    return e.what();
  }
}

std::string text_of(const py::handle& h) {
  try {
    std::string s = py::repr(h).cast<std::string>();
    return s.size() > 200 ? s.substr(0, 200) + "..." : s;
  } catch (...) {
    return "<unprintable>";
  }
}

bool valid_key(const std::string& k) {
  if (k.empty() || !(std::isalpha(static_cast<unsigned char>(k[0])) || k[0] == '_')) return false;
  return std::all_of(k.begin(), k.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

/// The keys a controller section keeps for itself (read_controller: type, drive and the valve
/// drive's, warm_start).
std::vector<std::string> reserved_keys() {
  std::vector<std::string> keys{"type", "drive", "warm_start"};
  PamDriveConfig declared;
  ParamTable t;
  visit_params(t, declared);
  for (const auto& row : t.rows()) keys.push_back(row.key);
  return keys;
}

/// One entry of `parameters`, its default taken from `holder` (an instance) when it has the attribute.
LawParam read_param(const py::handle& p, const py::object& holder, bool from_instance, const std::string& who,
                    const std::vector<std::string>& reserved) {
  LawParam d;
  if (!py::hasattr(p, "key")) throw py::value_error(who + ": parameters holds " + text_of(p) + ", not a pamctl.Param");
  d.key = py::str(p.attr("key")).cast<std::string>();
  const std::string at = who + ": parameter '" + d.key + "'";
  if (!valid_key(d.key)) throw py::value_error(at + ": a key is a name (letters, digits, _)");
  for (const auto& r : reserved)
    if (d.key == r) throw py::value_error(at + ": the controller section keeps '" + r + "' for itself");
  d.unit = py::hasattr(p, "unit") ? py::str(p.attr("unit")).cast<std::string>() : "";
  d.help = py::hasattr(p, "help") ? py::str(p.attr("help")).cast<std::string>() : "";
  if (py::hasattr(p, "range") && !p.attr("range").is_none()) {
    const py::tuple r = py::tuple(p.attr("range"));
    if (r.size() != 2) throw py::value_error(at + ": range is (lo, hi)");
    if (!r[0].is_none()) d.range.lo = r[0].cast<double>();
    if (!r[1].is_none()) d.range.hi = r[1].cast<double>();
    if (!(d.range.lo <= d.range.hi)) throw py::value_error(at + ": range (lo, hi) needs lo <= hi");
  }
  py::object v = from_instance && py::hasattr(holder, d.key.c_str()) ? holder.attr(d.key.c_str())
                                                                     : py::getattr(p, "default", py::float_(0.0));
  if (py::isinstance<py::bool_>(v)) {
    d.kind = LawParam::Kind::Boolean;
    d.flag = v.cast<bool>();
  } else if (py::isinstance<py::str>(v)) {
    d.kind = LawParam::Kind::Choice;
    d.text = v.cast<std::string>();
    if (!py::hasattr(p, "choices") || p.attr("choices").is_none())
      throw py::value_error(at + ": a text parameter needs choices=[...]");
    for (auto c : p.attr("choices")) d.choices.push_back(py::str(c).cast<std::string>());
    if (std::find(d.choices.begin(), d.choices.end(), d.text) == d.choices.end())
      throw py::value_error(at + ": default '" + d.text + "' is not among its choices");
  } else if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) {
    d.kind = LawParam::Kind::Number;
    d.number = v.cast<double>();
    if (!std::isfinite(d.number) || !d.range.contains(d.number))
      throw py::value_error(at + ": default " + text_of(v) + " must be " + d.range.bound_text());
  } else {
    d.kind = LawParam::Kind::JointVector;
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(v);
    if (!a || a.ndim() != 1 || a.size() < 1)
      throw py::value_error(at + ": default " + text_of(v) +
                            " is not a number, a list of numbers (one per joint), a bool or a choice");
    d.vector = Eigen::Map<const Eigen::VectorXd>(a.data(), a.size());
    for (const double x : d.vector)
      if (!std::isfinite(x) || !d.range.contains(x))
        throw py::value_error(at + ": default " + text_of(v) + ": every value must be " + d.range.bound_text());
  }
  return d;
}

}  // namespace

LawSource::~LawSource() {
  if (!Py_IsInitialized()) {
    (void)factory.release();  // the interpreter is gone: nothing to give back
    return;
  }
  py::gil_scoped_acquire gil;
  factory = py::object();
}

std::shared_ptr<LawSource> read_law(const py::object& law) {
  auto src = std::make_shared<LawSource>();
  src->is_class = PyType_Check(law.ptr()) != 0;
  const py::object cls = src->is_class ? law : py::type::of(law);
  src->origin = py::str(cls.attr("__module__")).cast<std::string>() + "." +
                py::str(py::getattr(cls, "__qualname__", cls.attr("__name__"))).cast<std::string>();
  const std::string who = "law " + src->origin;
  if (!py::hasattr(cls, "update") || !PyCallable_Check(cls.attr("update").ptr()))
    throw py::value_error(who + ": a law has update(t, dt, m, r) -> u (subclass pamctl.Law)");
  const py::object name = py::getattr(law, "name", py::none());
  src->type = name.is_none() ? "python:" + py::str(cls.attr("__name__")).cast<std::string>()
                             : py::str(name).cast<std::string>();
  if (src->type.empty() || src->type.find_first_of(" \t\n,[]{}#'\"") != std::string::npos)
    throw py::value_error(who + ": name '" + src->type + "' is not a usable controller type");
  const py::object doc = py::getattr(cls, "__doc__", py::none());
  std::string first = doc.is_none() ? "" : py::str(doc).cast<std::string>();
  first = first.substr(first.find_first_not_of(" \n") == std::string::npos ? 0 : first.find_first_not_of(" \n"));
  first = first.substr(0, first.find('\n'));
  src->summary = (first.empty() ? "a law written in Python" : first) + " (Python: " + src->origin + ")";
  const std::vector<std::string> reserved = reserved_keys();
  for (auto p : py::getattr(law, "parameters", py::tuple())) {
    src->params.push_back(read_param(p, law, !src->is_class, who, reserved));
    for (std::size_t i = 0; i + 1 < src->params.size(); ++i)
      if (src->params[i].key == src->params.back().key)
        throw py::value_error(who + ": parameter '" + src->params.back().key + "' is declared twice");
  }
  for (auto s : py::getattr(law, "signals", py::tuple())) {
    const std::string n = py::str(s).cast<std::string>();
    if (!valid_key(n)) throw py::value_error(who + ": signal '" + n + "' is not a name (letters, digits, _)");
    src->signals.push_back(n);
  }
  src->factory = law;
  return src;
}

void visit_params(ParamVisitor& v, LawConfig& c) {
  if (v.joints() > 0) c.dof = v.joints();
  for (std::size_t i = 0; i < c.values.size(); ++i) {
    const LawParam& d = c.source->params[i];
    LawParam& x = c.values[i];
    const Param p{d.key, d.unit, d.help, d.range};
    switch (d.kind) {
      case LawParam::Kind::Number:
        v.number(p, x.number);
        break;
      case LawParam::Kind::JointVector:
        v.joint_vector(p, x.vector);
        break;
      case LawParam::Kind::Boolean:
        v.boolean(p, x.flag);
        break;
      case LawParam::Kind::Choice:
        v.choice(p, x.text, d.choices);
        break;
    }
  }
}

namespace {

py::object param_value(const LawParam& x) {
  switch (x.kind) {
    case LawParam::Kind::Number:
      return py::float_(x.number);
    case LawParam::Kind::JointVector: {
      py::array_t<double> a(x.vector.size());
      std::copy(x.vector.begin(), x.vector.end(), a.mutable_data());
      return a;
    }
    case LawParam::Kind::Boolean:
      return py::bool_(x.flag);
    case LawParam::Kind::Choice:
      return py::str(x.text);
  }
  return py::none();
}

/// A read-only float64 array of n values whose buffer the law's controller fills.
py::array_t<double> signal_array(std::size_t n, std::vector<double*>& data) {
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  std::fill(a.mutable_data(), a.mutable_data() + n, 0.0);
  data.push_back(a.mutable_data());
  a.attr("flags").attr("writeable") = false;
  return a;
}

}  // namespace

PythonLaw::PythonLaw(const LawConfig& c) : Controller(c.dof, Eigen::VectorXd()), source_(c.source) {
  check_declared(c, source_->type, c.dof);
  internal_names_ = source_->signals;
  signals_.assign(source_->signals.size(), 0.0);
  py::gil_scoped_acquire gil;
  try {
    py::dict kw;
    for (const auto& x : c.values) kw[py::str(x.key)] = param_value(x);
    if (source_->is_class) {
      law_ = source_->factory(**kw);
    } else {
      law_ = py::module_::import("copy").attr("deepcopy")(source_->factory);
      for (auto item : kw) py::setattr(law_, item.first, item.second);
    }
    update_ = law_.attr("update");
  } catch (py::error_already_set& e) {
    throw std::invalid_argument("the Python law " + source_->origin + " could not be made:\n" + describe(e));
  }
}

PythonLaw::~PythonLaw() {
  if (!Py_IsInitialized()) {
    for (py::object* o : {&law_, &update_, &m_obj_, &r_obj_}) (void)o->release();
    for (auto& a : arrays_) (void)a.release();
    return;
  }
  py::gil_scoped_acquire gil;
  law_ = update_ = m_obj_ = r_obj_ = py::object();
  arrays_.clear();
}

void PythonLaw::fill(const Measurement& m, const ReferenceSample& r) noexcept {
  const auto put = [this](std::size_t i, const Eigen::VectorXd& v) {
    std::copy_n(v.data(), std::min<std::size_t>(static_cast<std::size_t>(v.size()), arrays_[i].size()), data_[i]);
  };
  put(0, m.q);
  put(1, m.dq);
  put(2, m.p);
  put(3, r.q);
  put(4, r.dq);
  put(5, r.ddq);
}

void PythonLaw::reset(const Measurement& m, const ReferenceSample& r) {
  py::gil_scoped_acquire gil;
  reset_failed_ = false;
  detail_.clear();
  if (arrays_.empty() || static_cast<Eigen::Index>(arrays_[2].size()) != m.p.size()) {
    arrays_.clear();
    data_.clear();
    const std::size_t n = dof();
    for (const std::size_t size : {n, n, static_cast<std::size_t>(m.p.size()), n, n, n})
      arrays_.push_back(signal_array(size, data_));
    const py::object ns = py::module_::import("types").attr("SimpleNamespace");
    m_obj_ = ns(py::arg("q") = arrays_[0], py::arg("dq") = arrays_[1], py::arg("p") = arrays_[2]);
    r_obj_ = ns(py::arg("q") = arrays_[3], py::arg("dq") = arrays_[4], py::arg("ddq") = arrays_[5]);
  }
  fill(m, r);
  try {
    if (py::hasattr(law_, "reset")) law_.attr("reset")(m_obj_, r_obj_);
  } catch (py::error_already_set& e) {
    reset_failed_ = true;
    detail_ = "in reset():\n" + describe(e);
  }
}

ControlStatus PythonLaw::take_command(const py::handle& out, VecRef u) {
  py::handle command = out;
  if (!signals_.empty()) {
    if (!py::isinstance<py::tuple>(out) || py::len(out) != 2) {
      detail_ = "update() of a law with signals returns (u, values); it returned " + text_of(out);
      return ControlStatus::LawError;
    }
    const auto pair = py::reinterpret_borrow<py::tuple>(out);
    command = pair[0];
    const auto s = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pair[1]);
    if (!s || s.ndim() != 1 || static_cast<std::size_t>(s.size()) != signals_.size()) {
      PyErr_Clear();
      detail_ = "update() returned signal values that are not " + std::to_string(signals_.size()) + " numbers";
      return ControlStatus::LawError;
    }
    std::copy_n(s.data(), signals_.size(), signals_.begin());
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(command);
  if (!a || a.ndim() != 1 || static_cast<std::size_t>(a.size()) != dof()) {
    PyErr_Clear();
    detail_ =
        "update() returned " + text_of(command) + "; expected u, " + std::to_string(dof()) + " numbers (one per joint)";
    return ControlStatus::LawError;
  }
  for (std::size_t i = 0; i < dof(); ++i) u[static_cast<Eigen::Index>(i)] = a.data()[i];
  if (!u.allFinite()) {
    detail_ = "update() returned a non-finite command " + text_of(command);
    return ControlStatus::NonFinite;
  }
  return ControlStatus::Ok;
}

ControlStatus PythonLaw::update(double t, double dt, const Measurement& m, const ReferenceSample& r,
                                VecRef u) noexcept {
  if (reset_failed_) return ControlStatus::LawError;
  py::gil_scoped_acquire gil;
  try {
    fill(m, r);
    const py::object out = update_(t, dt, m_obj_, r_obj_);
    return take_command(out, u);
  } catch (py::error_already_set& e) {
    if (e.matches(PyExc_KeyboardInterrupt)) {  // Ctrl-C while the law ran: the run is interrupted
      request_interrupt();                     // (the loop polls every 1024 samples; u keeps its value)
      return ControlStatus::Ok;
    }
    detail_ = describe(e);
  } catch (const std::exception& e) {
    detail_ = e.what();
  }
  return ControlStatus::LawError;
}

void PythonLaw::internals(double* out) const noexcept { std::copy(signals_.begin(), signals_.end(), out); }

LawRegistration::LawRegistration(std::shared_ptr<LawSource> source) : type_(source->type) {
  ControllerType t;
  t.name = source->type;
  t.summary = source->summary;
  std::shared_ptr<const LawSource> src = std::move(source);
  t.defaults = [src](std::string_view /*plant*/) -> std::any {
    LawConfig c;
    c.source = src;
    c.values = src->params;
    return c;
  };
  t.visit = [](ParamVisitor& v, std::any& p) { visit_params(v, std::any_cast<LawConfig&>(p)); };
  t.make = [](const std::any& p) -> std::unique_ptr<Controller> {
    return std::make_unique<PythonLaw>(std::any_cast<const LawConfig&>(p));
  };
  try {
    register_controller_type(std::move(t));
  } catch (const std::invalid_argument&) {
    throw py::value_error("law " + src->origin + ": controller type '" + type_ +
                          "' exists already (give the law another name = '...'; taken: " + controller_type_list() +
                          ")");
  }
}

LawRegistration::~LawRegistration() { unregister_controller_type(type_); }

LawRegistrations::LawRegistrations(const py::object& laws) {
  if (laws.is_none()) return;
  const bool many = py::isinstance<py::list>(laws) || py::isinstance<py::tuple>(laws);
  const auto add = [this](const py::handle& law) {
    std::shared_ptr<LawSource> src = read_law(py::reinterpret_borrow<py::object>(law));
    origins_.push_back(src->origin);
    rows_.push_back(std::make_unique<LawRegistration>(std::move(src)));
    types_.push_back(rows_.back()->type());
  };
  if (many)
    for (auto law : laws) add(law);
  else
    add(laws);
}

py::object law_instance(const Controller* c) {
  if (c == nullptr) return py::none();
  if (const auto* p = dynamic_cast<const PythonLaw*>(c)) return p->instance();
  if (const auto* d = dynamic_cast<const PamDrive*>(c)) return law_instance(&d->inner());
  return py::none();
}

}  // namespace pamctl::python
