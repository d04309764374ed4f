// Wind-tunnel reduction (wind_tunnel.hpp): the dict of `jav_sim aero --json`, the reduced
// AeroTable, and the data of Fig. 2 as numpy columns.
#include <cstdlib>
#include <sstream>

#include "common.hpp"
#include "turbojav/wind_tunnel.hpp"

namespace turbojav::py_bindings {

namespace {

struct Reduced {
  WindTunnelData data;
  JavelinModel jav;
  AeroReduction r;
};

Reduced reduce(const py::object& path, const py::object& javelin, double confidence,
               bool run_offsets, bool keep_insignificant_slopes) {
  std::string p;
  if (!as_path(path, p))
    throw InvalidInput("wind_tunnel_csv = " + py::repr(path).cast<std::string>() +
                       ", need a path to run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,moment_Nm");
  Reduced out;
  out.jav = javelin_from_arg(javelin);
  ReductionOptions o;
  o.confidence = confidence;
  o.run_offsets = run_offsets;
  o.zero_insignificant_slopes = !keep_insignificant_slopes;
  o.validate();
  py::gil_scoped_release nogil;
  out.data = read_wind_tunnel_csv(p);
  out.r = reduce_wind_tunnel(out.data, out.jav, o);
  return out;
}

}  // namespace

py::dict csv_columns(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) out.push_back(c);
    return out;
  };
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (header.empty()) {
      header = split(line);
      cells.resize(header.size());
      continue;
    }
    const auto row = split(line);
    for (size_t c = 0; c < header.size(); ++c) cells[c].push_back(c < row.size() ? row[c] : "");
  }
  py::dict d;
  for (size_t c = 0; c < header.size(); ++c) {
    std::vector<double> v;
    bool numeric = true;
    for (const auto& s : cells[c]) {
      char* end = nullptr;
      const double x = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size()) {
        numeric = false;
        break;
      }
      v.push_back(x);
    }
    if (numeric)
      d[py::str(header[c])] = to_array(v);
    else
      d[py::str(header[c])] = cells[c];
  }
  return d;
}

void bind_aero_reduction(py::module_& m) {
  const char* common_args =
      "wind_tunnel_csv: path to run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,\n"
      "moment_Nm; javelin: None (default), Javelin or JSON path (S [m^2], l [m]); confidence:\n"
      "two-sided level of the Re-slope intervals (0..1); run_offsets: estimate a balance offset\n"
      "per run; keep_insignificant_slopes: write every slope as estimated (default: 0 if the\n"
      "interval contains 0).";
  m.def(
      "reduce_wind_tunnel",
      [](const py::object& path, const py::object& javelin, double confidence, bool run_offsets,
         bool keep) { return json_loads(reduction_json(reduce(path, javelin, confidence, run_offsets, keep).r)); },
      py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(), py::arg("confidence") = 0.95,
      py::arg("run_offsets") = true, py::arg("keep_insignificant_slopes") = false,
      (std::string("Wind-tunnel reduction (eq. 1): per-alpha mean/std of Cd, Cl, Cm [-], Reynolds\n"
                   "slopes dC/dlnRe with intervals, run offsets [N, N m], checks and warnings -- the\n"
                   "dict of `jav_sim aero --json` (alpha in deg, Re dimensionless).\n") +
       common_args + "\nRaises DataError (file, line) or ValueError.")
          .c_str());
  m.def(
      "aero_table_from_wind_tunnel",
      [](const py::object& path, const py::object& javelin, double confidence, bool run_offsets,
         bool keep) { return AeroTable(reduce(path, javelin, confidence, run_offsets, keep).r.table); },
      py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(), py::arg("confidence") = 0.95,
      py::arg("run_offsets") = true, py::arg("keep_insignificant_slopes") = false,
      (std::string("The reduced AeroTable (plain means per alpha [deg], with Re slopes when they\n"
                   "are kept) -- what `jav_sim aero -o FILE` writes.\n") +
       common_args)
          .c_str());
  m.def(
      "fig2_data",
      [](const py::object& path, const py::object& javelin, const py::object& re_alphas_deg,
         double spline_step_deg, double confidence, bool run_offsets, bool keep) {
        const Reduced red = reduce(path, javelin, confidence, run_offsets, keep);
        detail::require(std::isfinite(spline_step_deg) && spline_step_deg > 0.0, "spline_step_deg",
                        spline_step_deg, "> 0");
        const std::vector<double> alphas = re_alphas_deg.is_none()
                                               ? default_re_alphas(red.r)
                                               : re_alphas_deg.cast<std::vector<double>>();
        py::dict d;
        d["coefficients_vs_re"] = csv_columns(coefficients_vs_re_csv(red.data, red.jav, alphas));
        d["coefficients_vs_alpha_points"] = csv_columns(coefficients_vs_alpha_points_csv(red.r));
        d["coefficients_vs_alpha_spline"] =
            csv_columns(coefficients_vs_alpha_spline_csv(red.r, spline_step_deg));
        d["re_slopes"] = csv_columns(re_slopes_csv(red.r));
        return d;
      },
      py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(),
      py::arg("re_alphas_deg") = py::none(), py::arg("spline_step_deg") = 0.5,
      py::arg("confidence") = 0.95, py::arg("run_offsets") = true,
      py::arg("keep_insignificant_slopes") = false,
      (std::string("The data of Fig. 2 as the CSVs of `jav_sim aero --reduced DIR`, each a dict\n"
                   "{column: float64 array}: coefficients_vs_re (alpha_deg, U_mps [m/s], Re, Cd, Cd_std,\n"
                   "...), coefficients_vs_alpha_points (mirrored means +- std), coefficients_vs_alpha_spline\n"
                   "(every spline_step_deg [deg]), re_slopes. re_alphas_deg: angles of the Re panel [deg]\n"
                   "(default those of 0, 10, 20, 30, 40 that were measured).\n") +
       common_args)
          .c_str());
}

}  // namespace turbojav::py_bindings
