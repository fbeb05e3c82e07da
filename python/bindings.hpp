#pragma once
// What the module's files share (pamctl_py.cpp: scenarios, runs, the user's loop; studies.cpp:
// campaigns and tunings; law.cpp: laws written in Python).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <filesystem>

#include "pamctl/error.hpp"
#include "pamctl/interrupt.hpp"
#include "pamctl/io/scenario.hpp"

namespace pamctl::python {

namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A scenario from what Python users hand over: a pamctl.Scenario, a dict, a path, a YAML text
/// or a built-in scenario's name.
[[nodiscard]] Scenario to_scenario(const py::object& obj);
/// A str or os.PathLike as a path.
[[nodiscard]] std::filesystem::path to_path(const py::object& obj);

/// f() with the GIL released (a Python law takes it per sample); pamctl's Interrupted (Ctrl-C,
/// or a KeyboardInterrupt raised in a law) comes back to Python as KeyboardInterrupt.
template <class F>
auto without_gil(F&& f) {
  try {
    py::gil_scoped_release unlocked;
    return f();
  } catch (const Interrupted&) {
    clear_interrupt();
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
}

/// pamctl.campaign, pamctl.campaign_merge, pamctl.tune (studies.cpp).
void bind_studies(py::module_& m);

}  // namespace pamctl::python
