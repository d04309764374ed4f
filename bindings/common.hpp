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
#include "turbojav/residuals.hpp"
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
void bind_analyze(py::module_& m);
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
/// d[key] as an owned object (an accessor of a temporary dict would outlive it).
py::object dict_item(const py::dict& d, const char* key);
/// A path argument (str or os.PathLike) as a string. @throws InvalidInput naming `what`
std::string path_arg(const py::object& o, const char* what);

/// The JSON's metrics object ("baseline" / "final" of fit and analyze) from a Metrics.
py::dict metrics_dict(const Metrics& m);
/// The throw ids of per-throw errors, in their order (int array).
py::array_t<int> throw_ids(const std::vector<ThrowErrors>& throws);
/// The columns common to the "throws" rows of `fit` and `analyze` (throw_id, tape_m,
/// baseline/final distance_m, error_pct, rmse_m, phi_rmse_deg) as arrays, campaign order.
py::dict throws_table(const std::vector<ThrowErrors>& baseline,
                      const std::vector<ThrowErrors>& final_throws);
/// A measured track as {t_s, x_m, y_m, phi_deg, alpha_deg} arrays (alpha_rad per sample).
py::dict track_series(const Track& t, const std::vector<double>& alpha_rad);
/// A simulation's samples as {t_s, x_m, y_m, phi_deg, alpha_deg} arrays.
py::dict sim_series(const SimResult& r);

/// 1-D float64 numpy array copied from a vector.
py::array_t<double> to_array(const std::vector<double>& v);

/// @brief pandas.DataFrame(columns) for a result's to_dataframe(); pandas is optional: without
/// it an ImportError that names pandas, the method (`owner`, e.g. "DistanceMap.to_dataframe()")
/// and `numpy_alternative` (the method giving the same columns as numpy arrays).
py::object to_dataframe(const py::dict& columns, const std::string& owner,
                        const std::string& numpy_alternative);

/// @brief A bound result struct as data: to_dict() (equal to the CLI's JSON object), and the
/// read-only mapping protocol of that dict -- r["key"], "key" in r, r.keys(), len(r), iter(r),
/// dict(r) -- with r == d comparing to_dict() to a dict d, so code written when the functions
/// returned dicts keeps working (with_eq = false: no ==, for a dict holding numpy arrays, whose
/// == is elementwise). The typed fields are bound by the caller.
template <class T, class ToDict>
void def_dict_view(py::class_<T>& c, ToDict to_dict, const char* doc, bool with_eq = true) {
  c.def("to_dict", to_dict, doc)
      .def("__getitem__",
           [to_dict](const T& r, const std::string& key) -> py::object {
             const py::dict d = to_dict(r);
             if (!d.contains(key)) throw py::key_error(key);
             return d[py::str(key)];
           })
      .def("__contains__",
           [to_dict](const T& r, const py::object& key) { return to_dict(r).contains(key); })
      .def(
          "keys", [to_dict](const T& r) { return to_dict(r).attr("keys")(); },
          "The keys of to_dict().")
      .def(
          "get",
          [to_dict](const T& r, const py::object& key, const py::object& dflt) {
            return to_dict(r).attr("get")(key, dflt);
          },
          py::arg("key"), py::arg("default") = py::none(), "to_dict().get(key, default).")
      .def("__len__", [to_dict](const T& r) { return py::len(to_dict(r)); })
      .def("__iter__", [to_dict](const T& r) { return py::iter(to_dict(r).attr("keys")()); });
  if (!with_eq) return;
  c.def("__eq__", [to_dict](const T& r, const py::object& other) -> py::object {
    if (py::isinstance<py::dict>(other)) return py::bool_(to_dict(r).equal(other));
    if (py::isinstance<T>(other))
      return py::bool_(to_dict(r).equal(to_dict(other.cast<const T&>())));
    return py::reinterpret_borrow<py::object>(Py_NotImplemented);
  });
  c.attr("__hash__") = py::none();
}

}  // namespace turbojav::py_bindings
