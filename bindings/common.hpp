#pragma once
// Shared helpers of the turbojav_core bindings: argument conversion (aero= / javelin= take an
// object or a path), the model/environment builders with the CLI's defaults, and numpy helpers.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <map>
#include <string>
#include <vector>

#include "turbojav/dynamics.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::py_bindings {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_model(py::module_& m);
void bind_simulate(py::module_& m);
void bind_aero_reduction(py::module_& m);
void bind_release(py::module_& m);
void bind_optimize(py::module_& m);
void bind_fit(py::module_& m);
void bind_track(py::module_& m);

/// str or os.PathLike -> std::string; anything else -> empty optional (caller decides).
bool as_path(const py::handle& obj, std::string& out);

/// aero=None (default table), an AeroTable, or a path to an aero CSV.
AeroTable aero_from_arg(const py::object& aero);
/// javelin=None (default data/javelin.json or Table 1), a Javelin, or a path to a JSON file.
JavelinModel javelin_from_arg(const py::object& javelin);
/// Flight model as the CLI builds it: k > 0 adds pitch_damping_quadratic(k); effects adds
/// more terms {name: params}. @throws InvalidInput (k < 0, unknown effect, k given twice)
FlightModel make_model(double k, const py::object& aero, const py::object& javelin,
                       const py::object& effects);
Environment make_env(double temperature_C, double pressure_Pa);
/// "adams"|"bdf" and "com"|"tip" -> enums. @throws InvalidInput
Method parse_method(const std::string& s);
GroundContact parse_ground(const std::string& s);

/// A CSV text (header + rows) as {column: float64 array}; non-numeric columns stay lists of str.
py::dict csv_columns(const std::string& text);
/// json.loads(text).
py::object json_loads(const std::string& text);

/// 1-D float64 numpy array copied from a vector.
py::array_t<double> to_array(const std::vector<double>& v);

}  // namespace turbojav::py_bindings
