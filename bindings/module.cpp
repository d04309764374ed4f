// turbojav_core: the Python face of the engine. One bind_*() per area.
#include <cstdlib>
#include <string>

#include "common.hpp"
#include "turbojav/data_dir.hpp"

namespace {

namespace py = pybind11;

// Installed by pip, the bundled data sits in the pure-Python package: <site-packages>/turbojav/
// data (pyproject.toml, bindings/CMakeLists.txt). Unless the user chose a folder
// (TURBOJAV_DATA_DIR, which the search of data_dir.hpp reads itself), the engine is pointed at
// it through set_data_dir(): found by importlib like any package (not imported), and used only
// if it holds the data, so a source checkout (python/turbojav without data/) keeps the source
// tree's data/.
void use_package_data() {
  if (const char* e = std::getenv("TURBOJAV_DATA_DIR"); e && *e) return;
  try {
    const py::object spec = py::module_::import("importlib.util").attr("find_spec")("turbojav");
    if (spec.is_none()) return;
    const py::object where = spec.attr("submodule_search_locations");
    if (where.is_none()) return;
    for (const py::handle loc : where) {
      const std::string data = py::str(loc).cast<std::string>() + "/data";
      const py::object exists =
          py::module_::import("os.path").attr("isfile")(data + "/aero_coefficients.csv");
      if (exists.cast<bool>()) {
        turbojav::set_data_dir(data);
        return;
      }
    }
  } catch (const py::error_already_set&) {
    // No findable package: the search of data_dir.hpp decides.
  }
}

}  // namespace

PYBIND11_MODULE(turbojav_core, m) {
  namespace tb = turbojav::py_bindings;
  use_package_data();
  m.doc() =
      "turbojav_core: flight simulation of the turbo-jav (pitch-plane model, SUNDIALS CVODE).\n\n"
      "SI units throughout, angles in degrees at the interface (suffix _deg), rates in rad/s.\n"
      "Errors: invalid arguments raise ValueError; unusable files raise turbojav_core.DataError;\n"
      "solver failures raise turbojav_core.SolverError -- all with the engine's message.";
  m.attr("__version__") = TURBOJAV_VERSION;
  tb::bind_errors(m);
  tb::bind_model(m);
  m.def("data_dir", &turbojav::data_dir,
        "The engine's data folder (aero_coefficients.csv, javelin.json, campaign/), the first of:\n"
        "the folder given to set_data_dir(); $TURBOJAV_DATA_DIR; an installed tree's\n"
        "share/turbojav/data; the source tree's data/. Installed by pip, the module calls\n"
        "set_data_dir(<site-packages>/turbojav/data) on import unless TURBOJAV_DATA_DIR is set.\n"
        "Raises DataError listing the places searched if none holds the data.");
  m.def("set_data_dir", &turbojav::set_data_dir, py::arg("folder"),
        "Use folder (str) as the data folder from now on; \"\" clears the choice (back to\n"
        "$TURBOJAV_DATA_DIR, the installed tree, the source tree).");
  m.def(
      "data_dir_candidates",
      [] {
        py::list out;
        for (const auto& c : turbojav::data_dir_candidates())
          out.append(py::dict(py::arg("source") = c.source, py::arg("path") = c.path,
                              py::arg("usable") = c.usable));
        return out;
      },
      "Every step of data_dir()'s search in order: [{source, path, usable}].");
  tb::bind_simulate(m);
  tb::bind_aero_reduction(m);
  tb::bind_release(m);
  tb::bind_optimize(m);
  tb::bind_fit(m);
  tb::bind_analyze(m);
#ifdef TURBOJAV_PY_WITH_TRACKER
  tb::bind_track(m);
#endif
}
