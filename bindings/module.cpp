// turbojav_core: the Python face of the engine. One bind_*() per area.
#include <dlfcn.h>
#include <sys/stat.h>

#include <cstdlib>
#include <string>

#include "common.hpp"

namespace {

// When the module is installed by pip, the bundled data sits in the package folder
// <site-packages>/turbojav/data next to this shared object. Point the engine at it unless the
// user already chose a data folder (TURBOJAV_DATA_DIR) -- the build-time source path compiled
// into the library may not exist on the machine that imports the module.
void point_at_bundled_data() {
  if (const char* e = std::getenv("TURBOJAV_DATA_DIR"); e && *e) return;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&point_at_bundled_data), &info) == 0 || !info.dli_fname) return;
  std::string so = info.dli_fname;
  const auto slash = so.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : so.substr(0, slash);
  const std::string data = dir + "/turbojav/data";
  struct stat st{};
  if (stat((data + "/aero_coefficients.csv").c_str(), &st) == 0) setenv("TURBOJAV_DATA_DIR", data.c_str(), 0);
}

}  // namespace

PYBIND11_MODULE(turbojav_core, m) {
  namespace tb = turbojav::py_bindings;
  point_at_bundled_data();
  m.doc() =
      "turbojav_core: flight simulation of the turbo-jav (pitch-plane model, SUNDIALS CVODE).\n\n"
      "SI units throughout, angles in degrees at the interface (suffix _deg), rates in rad/s.\n"
      "Errors: invalid arguments raise ValueError; unusable files raise turbojav_core.DataError;\n"
      "solver failures raise turbojav_core.SolverError -- all with the engine's message.";
  m.attr("__version__") = TURBOJAV_VERSION;
  tb::bind_errors(m);
  tb::bind_model(m);
  tb::bind_simulate(m);
  tb::bind_aero_reduction(m);
  tb::bind_release(m);
  tb::bind_optimize(m);
  tb::bind_fit(m);
#ifdef TURBOJAV_PY_WITH_TRACKER
  tb::bind_track(m);
#endif
}
