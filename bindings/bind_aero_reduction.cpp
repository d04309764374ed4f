// Wind-tunnel reduction (wind_tunnel.hpp): an AeroReduction (typed fields, to_dict() = `jav_sim
// aero --json`), the reduced AeroTable, and the data of Fig. 2 as numpy columns.
#include <cstdlib>
#include <limits>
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
    throw InvalidInput(
        "wind_tunnel_csv = " + py::repr(path).cast<std::string>() +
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

namespace {

// Per-alpha statistics as numpy columns (one row per measured alpha).
py::dict alpha_columns(const AeroReduction& r) {
  const char* names[3] = {"Cd", "Cl", "Cm"};
  std::vector<double> alpha, n, re_min, re_max;
  std::vector<std::vector<double>> mean(3), sd(3), icpt(3), slope(3), lo(3), hi(3);
  for (const auto& a : r.alphas) {
    alpha.push_back(a.alpha_deg);
    n.push_back(a.n);
    re_min.push_back(a.re_min);
    re_max.push_back(a.re_max);
    for (int k = 0; k < 3; ++k) {
      mean[k].push_back(a.mean[k]);
      sd[k].push_back(a.std[k]);
      icpt[k].push_back(a.intercept[k]);
      const double nan = std::numeric_limits<double>::quiet_NaN();
      slope[k].push_back(a.slope_testable ? a.slope[k] : nan);
      lo[k].push_back(a.slope_testable ? a.slope_lo[k] : nan);
      hi[k].push_back(a.slope_testable ? a.slope_hi[k] : nan);
    }
  }
  py::dict d;
  d["alpha_deg"] = to_array(alpha);
  d["n"] = to_array(n);
  d["Re_min"] = to_array(re_min);
  d["Re_max"] = to_array(re_max);
  for (int k = 0; k < 3; ++k) {
    const std::string c = names[k];
    d[py::str(c)] = to_array(mean[k]);
    d[py::str(c + "_std")] = to_array(sd[k]);
    d[py::str(c + "_intercept")] = to_array(icpt[k]);
    d[py::str("d" + c + "_dlnRe")] = to_array(slope[k]);
    d[py::str("d" + c + "_dlnRe_lo")] = to_array(lo[k]);
    d[py::str("d" + c + "_dlnRe_hi")] = to_array(hi[k]);
  }
  return d;
}

py::dict reduction_dict(const AeroReduction& r) { return json_loads(reduction_json(r)); }

/// fig2_data(): the four CSV tables of `jav_sim aero --reduced DIR`, each {column: array}.
py::dict run_fig2_data(const py::object& path, const py::object& javelin,
                       const py::object& re_alphas_deg, double spline_step_deg, double confidence,
                       bool run_offsets, bool keep) {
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
}

void bind_reduction_result(py::module_& m) {
  using R = AeroReduction;
  py::class_<R> c(m, "AeroReduction",
                  "Result of the wind-tunnel reduction (wind_tunnel.hpp): typed fields, per-alpha\n"
                  "columns (table()), status/message/brief_report(), and to_dict() equal to\n"
                  "`jav_sim aero --json` (also readable as that dict: r['alphas']).");
  c.def_property_readonly(
       "status", [](const R& r) { return to_string(r.status); },
       "'ok', or 'warnings' when a data-quality check failed (see message).")
      .def_readonly("message", &R::message, "'' or 'N check(s) failed: ...'.")
      .def("brief_report", &R::brief_report, "Readable summary: Re range, table, Re test, checks.")
      .def_readonly("re_min", &R::re_min, "Smallest Reynolds number of the samples [-].")
      .def_readonly("re_max", &R::re_max, "Largest Reynolds number of the samples [-].")
      .def_readonly("re_ref", &R::re_ref, "Reference Re of the slopes, exp(mean ln Re) [-].")
      .def_readonly("dof", &R::dof, "Residual degrees of freedom of each channel's fit.")
      .def_readonly("noise_scale", &R::noise_scale,
                    "sqrt(chi^2/dof) averaged over channels (1 = nominal).")
      .def_readonly("slopes_in_table", &R::slopes_in_table, "The table carries Re slopes.")
      .def_readonly("slope_rule", &R::slope_rule, "The slope rule applied, in words.")
      .def_readonly("warnings", &R::warnings,
                    "Failed checks, untestable slopes, folded samples, ...")
      .def_property_readonly(
          "checks",
          [](const R& r) -> py::object {
            const py::dict d = reduction_dict(r);  // keep it alive
            return d["checks"];
          },
          "The data-quality checks (dict, as in to_dict()).")
      .def("table", &alpha_columns,
           "Per-alpha columns {name: float64 array}: alpha_deg [deg], n, Re_min, Re_max, Cd, "
           "Cd_std,\n"
           "Cd_intercept, dCd_dlnRe, dCd_dlnRe_lo, dCd_dlnRe_hi, the same for Cl and Cm [-] "
           "(slopes\n"
           "NaN where not testable).")
      .def(
          "to_dataframe",
          [](const R& r) {
            return to_dataframe(alpha_columns(r), "AeroReduction.to_dataframe()", "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).")
      .def_property_readonly(
          "aero_table", [](const R& r) { return AeroTable(r.table); },
          "The reduced AeroTable (what aero_table_from_wind_tunnel returns).")
      .def("__repr__", [](const R& r) {
        return "AeroReduction(status=" + std::string(to_string(r.status)) + ", " +
               std::to_string(r.alphas.size()) + " alphas, Re " + format_double(r.re_min) + " .. " +
               format_double(r.re_max) + ")";
      });
  def_dict_view(c, &reduction_dict, "The dict of `jav_sim aero --json`.");
}

}  // namespace

void bind_aero_reduction(py::module_& m) {
  bind_reduction_result(m);
  const char* common_args =
      "wind_tunnel_csv: path to run,temperature_C,pressure_Pa,U_mps,alpha_deg,drag_N,lift_N,\n"
      "moment_Nm; javelin: None (default), Javelin or JSON path (S [m^2], l [m]); confidence:\n"
      "two-sided level of the Re-slope intervals (0..1); run_offsets: estimate a balance offset\n"
      "per run; keep_insignificant_slopes: write every slope as estimated (default: 0 if the\n"
      "interval contains 0).";
  m.def(
      "reduce_wind_tunnel",
      [](const py::object& path, const py::object& javelin, double confidence, bool run_offsets,
         bool keep) { return reduce(path, javelin, confidence, run_offsets, keep).r; },
      py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(), py::arg("confidence") = 0.95,
      py::arg("run_offsets") = true, py::arg("keep_insignificant_slopes") = false,
      (std::string(
           "Wind-tunnel reduction (eq. 1): per-alpha mean/std of Cd, Cl, Cm [-], Reynolds\n"
           "slopes dC/dlnRe with intervals, run offsets [N, N m], checks and warnings -- an\n"
           "AeroReduction whose to_dict() is `jav_sim aero --json` (alpha in deg, Re\n"
           "dimensionless).\n") +
       common_args + "\nRaises DataError (file, line) or ValueError.")
          .c_str());
  m.def(
      "aero_table_from_wind_tunnel",
      [](const py::object& path, const py::object& javelin, double confidence, bool run_offsets,
         bool keep) {
        return AeroTable(reduce(path, javelin, confidence, run_offsets, keep).r.table);
      },
      py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(), py::arg("confidence") = 0.95,
      py::arg("run_offsets") = true, py::arg("keep_insignificant_slopes") = false,
      (std::string("The reduced AeroTable (plain means per alpha [deg], with Re slopes when they\n"
                   "are kept) -- what `jav_sim aero -o FILE` writes.\n") +
       common_args)
          .c_str());
  m.def(
      "fig2_data", &run_fig2_data, py::arg("wind_tunnel_csv"), py::arg("javelin") = py::none(),
      py::arg("re_alphas_deg") = py::none(), py::arg("spline_step_deg") = 0.5,
      py::arg("confidence") = 0.95, py::arg("run_offsets") = true,
      py::arg("keep_insignificant_slopes") = false,
      (std::string(
           "The data of Fig. 2 as the CSVs of `jav_sim aero --reduced DIR`, each a dict\n"
           "{column: float64 array}: coefficients_vs_re (alpha_deg, U_mps [m/s], Re, Cd, Cd_std,\n"
           "...), coefficients_vs_alpha_points (mirrored means +- std), "
           "coefficients_vs_alpha_spline\n"
           "(every spline_step_deg [deg]), re_slopes. re_alphas_deg: angles of the Re panel [deg]\n"
           "(default those of 0, 10, 20, 30, 40 that were measured).\n") +
       common_args)
          .c_str());
}

}  // namespace turbojav::py_bindings
