#pragma once
// A control law written in Python, in pamctl's loop (issue 36, part 1; docs/own-law.md).
//
// A law class (a pamctl.Law subclass, or any class or instance with `update(t, dt, m, r) -> u`,
// an optional `reset(m, r)`, `parameters`, `signals` and `name`) becomes one row of the
// controller table (control/registry.hpp) for as long as a call of the module runs with it
// (LawRegistration). The row's parameters are the law's declared ones, so the scenario reader
// reads and range-checks them, config.yaml records them, `tune` can tune them and a campaign can
// vary them, exactly as for a built-in; the row's controller (PythonLaw) calls the Python object
// once per sample with the GIL held.
//
// What the route cannot give: the real-time contract. A Python call allocates and takes the
// GIL, so PythonLaw::update is not real-time safe, and runs of a Python law on several threads
// take turns at the GIL (docs/own-law.md "The Python route").
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "pamctl/control/controller.hpp"
#include "pamctl/params.hpp"

namespace pamctl::python {

namespace py = pybind11;

/// One declared parameter of a Python law, with its default.
struct LawParam {
  enum class Kind { Number, JointVector, Boolean, Choice };
  Kind kind = Kind::Number;
  std::string key, unit, help;
  Range range;
  double number = 0.0;
  Eigen::VectorXd vector;
  bool flag = false;
  std::string text;
  std::vector<std::string> choices;
};

/// The Python side of one law: what was declared and what makes a controller. Shared by its row
/// and every controller made from it; `factory` is touched with the GIL held only.
struct LawSource {
  std::string type;     ///< the row's name (the law's `name`, else "python:" + its class name)
  std::string summary;  ///< one line for `controllers`: the docstring's first line and the class
  std::string origin;   ///< "module.QualName" (config.yaml's comment, messages)
  std::vector<LawParam> params;
  std::vector<std::string> signals;  ///< log columns ctrl.<name>
  py::object factory;                ///< a class (called with the parameters) or an instance (deep-copied)
  bool is_class = true;
  LawSource() = default;
  LawSource(const LawSource&) = delete;
  LawSource& operator=(const LawSource&) = delete;
  ~LawSource();
};

/// The row's Config: the declaration and one value per parameter (the declared defaults, then
/// what the scenario gives).
struct LawConfig {
  std::shared_ptr<const LawSource> source;
  std::vector<LawParam> values;  ///< parallel to source->params (their value fields)
  std::size_t dof = 2;           ///< the plant's joints (the reader's and JointBroadcast's count)
};

void visit_params(ParamVisitor& v, LawConfig& c);

/// Reads a law's declaration (GIL held): throws py::value_error naming the law and the problem.
[[nodiscard]] std::shared_ptr<LawSource> read_law(const py::object& law);

/// The controller of a Python law: one Python call per update.
class PythonLaw final : public Controller {
 public:
  /// Makes the Python object (the class called with the parameters, or a deep copy of the instance
  /// with them set); throws std::invalid_argument with the traceback when that raises.
  explicit PythonLaw(const LawConfig& c);
  ~PythonLaw() override;
  PythonLaw(const PythonLaw&) = delete;
  PythonLaw& operator=(const PythonLaw&) = delete;

  [[nodiscard]] std::string_view name() const noexcept override { return source_->type; }
  /// Calls the law's reset(m, r) when it has one; an error there is kept and the first update
  /// returns it (so that it ends the run as an aborted run at t = 0, like an error in update).
  void reset(const Measurement& m, const ReferenceSample& r) override;
  /// Not real-time safe (the class comment): takes the GIL, calls update(t, dt, m, r), checks u.
  ControlStatus update(double t, double dt, const Measurement& m, const ReferenceSample& r, VecRef u) noexcept override;
  void internals(double* out) const noexcept override;
  [[nodiscard]] std::string_view fault_detail() const noexcept override { return detail_; }

  /// The Python object that ran (its state after the run); GIL held.
  [[nodiscard]] py::object instance() const { return law_; }

 private:
  void fill(const Measurement& m, const ReferenceSample& r) noexcept;
  ControlStatus take_command(const py::handle& out, VecRef u);

  std::shared_ptr<const LawSource> source_;
  py::object law_, update_, m_obj_, r_obj_;
  std::vector<py::array_t<double>> arrays_;  // q, dq, p, q_d, dq_d, ddq_d
  std::vector<double*> data_;
  std::vector<double> signals_;
  std::string detail_;
  bool reset_failed_ = false;
};

/// The law's row in the controller table while it lives (its name must be free).
class LawRegistration {
 public:
  explicit LawRegistration(std::shared_ptr<LawSource> source);
  ~LawRegistration();
  LawRegistration(const LawRegistration&) = delete;
  LawRegistration& operator=(const LawRegistration&) = delete;
  [[nodiscard]] const std::string& type() const noexcept { return type_; }

 private:
  std::string type_;
};

/// Every law in `laws` (None, a law, or a list of laws) registered; GIL held.
class LawRegistrations {
 public:
  explicit LawRegistrations(const py::object& laws);
  [[nodiscard]] const std::vector<std::string>& types() const noexcept { return types_; }
  /// "module.QualName" of each law, in the order of types().
  [[nodiscard]] const std::vector<std::string>& origins() const noexcept { return origins_; }

 private:
  std::vector<std::unique_ptr<LawRegistration>> rows_;
  std::vector<std::string> types_, origins_;
};

/// The Python object inside a run's final controller (a PythonLaw, or one inside a PamDrive);
/// None for a built-in law.
[[nodiscard]] py::object law_instance(const Controller* c);

}  // namespace pamctl::python
