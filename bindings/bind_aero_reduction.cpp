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

/// The object `jav_sim aero --json` prints (apps/jav_sim/cmd_aero.cpp), key for key.
py::dict to_dict(const AeroReduction& r) {
  py::dict j;
  j["re_min"] = r.re_min;
  j["re_max"] = r.re_max;
  j["re_ref"] = r.re_ref;
  j["dof"] = r.dof;
  j["noise_scale_drag"] = r.channel_noise_scale[0];
  j["noise_scale_lift"] = r.channel_noise_scale[1];
  j["noise_scale_moment"] = r.channel_noise_scale[2];
  j["slopes_in_table"] = r.slopes_in_table;
  j["slope_rule"] = r.slope_rule;
  const char* names[3] = {"Cd", "Cl", "Cm"};
  py::list rows;
  for (const auto& s : r.alphas) {
    py::dict a;
    a["alpha_deg"] = s.alpha_deg;
    a["n"] = s.n;
    a["n_runs"] = s.n_runs;
    a["n_speeds"] = s.n_speeds;
    a["slope_testable"] = s.slope_testable;
    for (int k = 0; k < 3; ++k) {
      const std::string c = names[k];
      a[py::str(c)] = s.mean[k];
      a[py::str(c + "_std")] = s.std[k];
      a[py::str(c + "_intercept")] = s.intercept[k];
      if (s.slope_testable) {
        a[py::str("d" + c + "_dlnRe")] = s.slope[k];
        a[py::str("d" + c + "_dlnRe_se")] = s.slope_se[k];
        a[py::str("d" + c + "_dlnRe_lo")] = s.slope_lo[k];
        a[py::str("d" + c + "_dlnRe_hi")] = s.slope_hi[k];
        a[py::str("d" + c + "_dlnRe_significant")] = s.significant[k];
        a[py::str("d" + c + "_dlnRe_relevant")] = s.relevant[k];
      }
    }
    rows.append(a);
  }
  j["alphas"] = rows;
  py::list runs;
  for (const auto& ro : r.runs) {
    py::dict d;
    d["run"] = ro.run;
    d["temperature_C"] = ro.temperature_C;
    d["pressure_Pa"] = ro.pressure_Pa;
    d["drag_offset_N"] = ro.offset[0];
    d["lift_offset_N"] = ro.offset[1];
    d["moment_offset_Nm"] = ro.offset[2];
    runs.append(d);
  }
  j["runs"] = runs;
  py::dict checks;
  checks["cd_monotone"] = r.checks.cd_monotone;
  checks["cl_peak_alpha_deg"] = r.checks.cl_peak_alpha_deg;
  checks["cm_peak_alpha_deg"] = r.checks.cm_peak_alpha_deg;
  checks["cl_peak_near_40"] = r.checks.cl_peak_near_40;
  checks["cm_peak_near_40"] = r.checks.cm_peak_near_40;
  checks["cm_negative"] = r.checks.cm_negative;
  j["checks"] = checks;
  j["warnings"] = r.warnings;
  return j;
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
         bool keep) { return to_dict(reduce(path, javelin, confidence, run_offsets, keep).r); },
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
        std::vector<double> alphas;
        if (!re_alphas_deg.is_none()) {
          alphas = re_alphas_deg.cast<std::vector<double>>();
        } else {
          for (double a : {0.0, 10.0, 20.0, 30.0, 40.0})
            for (const auto& s : red.r.alphas)
              if (s.alpha_deg == a) alphas.push_back(a);
        }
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
