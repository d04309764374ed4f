// Release estimation (release.hpp): the dict of `jav_sim release --json` for one track (a CSV
// path or arrays) or for every throw of a campaign folder.
#include <sys/stat.h>

#include "common.hpp"
#include "turbojav/campaign.hpp"
#include "turbojav/release.hpp"
#include "turbojav/wind_tunnel.hpp"

namespace turbojav::py_bindings {

Track track_from_arg(const py::object& track, size_t min_samples) {
  std::string path;
  if (as_path(track, path)) return read_track_csv(path, min_samples);
  if (py::isinstance<py::dict>(track) || py::hasattr(track, "t_s")) {
    auto get = [&](const char* k) -> std::vector<double> {
      py::object v = py::isinstance<py::dict>(track) ? py::object(track.cast<py::dict>().attr("get")(k))
                                                     : py::object(py::getattr(track, k, py::none()));
      if (v.is_none())
        throw InvalidInput(std::string("track has no '") + k + "', need t_s [s], x_m [m], y_m [m], phi_deg [deg]");
      return v.cast<std::vector<double>>();
    };
    Track t;
    t.source = "<track from Python>";
    t.t_s = get("t_s");
    t.x_m = get("x_m");
    t.y_m = get("y_m");
    for (double p : get("phi_deg")) t.phi_rad.push_back(deg_to_rad(p));
    validate_track(t, min_samples);
    return t;
  }
  throw InvalidInput("track = " + py::repr(track).cast<std::string>() +
                     ", need a CSV path or a dict of arrays t_s, x_m, y_m, phi_deg");
}

/// The CLI's object for one estimate: the library's release_estimate_json(), parsed.
py::dict release_dict(const ReleaseEstimate& e) { return json_loads(release_estimate_json(e)); }

namespace {

bool is_dir(const std::string& p) {
  struct stat st{};
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

py::dict run_estimate(const py::object& track, const std::string& method,
                      const py::object& sigma_pos_m, const py::object& sigma_phi_deg,
                      bool corrections, bool x_offset, const py::object& aero,
                      const py::object& javelin, const py::object& temperature_C,
                      const py::object& pressure_Pa, bool skip_bad) {
  ReleaseOptions o;
  if (method != "engine" && method != "poly")
    throw InvalidInput("method = '" + method + "', need 'engine' or 'poly'");
  o.method = method == "poly" ? ReleaseMethod::kPolynomial : ReleaseMethod::kEngine;
  if (!sigma_pos_m.is_none()) {
    o.sigma_pos_m = sigma_pos_m.cast<double>();
    detail::require(o.sigma_pos_m > 0.0, "sigma_pos_m", o.sigma_pos_m, "> 0 (None = estimated)");
  }
  if (!sigma_phi_deg.is_none()) {
    o.sigma_phi_rad = deg_to_rad(sigma_phi_deg.cast<double>());
    detail::require(o.sigma_phi_rad > 0.0, "sigma_phi_deg", sigma_phi_deg.cast<double>(),
                    "> 0 (None = estimated)");
  }
  o.select_corrections = corrections;
  o.fit_x_offset = x_offset;
  o.validate();
  std::string path;
  const bool campaign = as_path(track, path) && is_dir(path);
  const bool air_given = !temperature_C.is_none() || !pressure_Pa.is_none();
  const double T = temperature_C.is_none() ? 20.0 : temperature_C.cast<double>();
  const double P = pressure_Pa.is_none() ? 101325.0 : pressure_Pa.cast<double>();
  if (!campaign) {
    FlightModel model;
    model.javelin = javelin_from_arg(javelin);
    model.aero = aero_from_arg(aero);
    const Environment env = make_env(T, P);
    const Track t = track_from_arg(track, 2);
    ReleaseEstimate e;
    {
      py::gil_scoped_release nogil;
      e = estimate_release(t, model, env, o);
    }
    return release_dict(e);
  }
  // A campaign: its field air and its reduced tunnel table unless overridden (as the CLI).
  FlightModel model;
  model.javelin = javelin_from_arg(javelin);
  const bool aero_given = !aero.is_none();
  if (aero_given) model.aero = aero_from_arg(aero);
  std::string aero_source;
  if (aero_given) {
    std::string ap;
    aero_source = as_path(aero, ap) ? ap : std::string("<AeroTable>");
  }
  py::list throws;
  py::dict all;
  std::vector<std::pair<int, ReleaseEstimate>> out;
  Campaign c;
  {
    py::gil_scoped_release nogil;
    c = read_campaign(path, skip_bad);
    if (!aero_given) {
      const AeroReduction red = reduce_wind_tunnel(read_wind_tunnel_csv(c.wind_tunnel_csv), model.javelin);
      model.aero = AeroTable(red.table);
      aero_source = c.wind_tunnel_csv + " (reduced)";
    }
    Environment env;
    env.air = c.field_air;
    if (air_given) env = make_env(T, P);
    for (const Throw& t : c.throws) out.emplace_back(t.id, estimate_release(t.release_track, model, env, o));
  }
  all["campaign"] = path;
  all["aero"] = aero_source;
  all["warnings"] = c.warnings;
  for (auto& [id, e] : out) {
    py::dict j = release_dict(e);
    j["throw_id"] = id;
    throws.append(j);
  }
  all["throws"] = throws;
  return all;
}

}  // namespace

void bind_release(py::module_& m) {
  m.def("estimate_release", &run_estimate, py::arg("track"), py::arg("method") = "engine",
        py::arg("sigma_pos_m") = py::none(), py::arg("sigma_phi_deg") = py::none(),
        py::arg("corrections") = true, py::arg("x_offset") = true, py::arg("aero") = py::none(),
        py::arg("javelin") = py::none(), py::arg("temperature_C") = py::none(),
        py::arg("pressure_Pa") = py::none(), py::arg("skip_bad") = false,
        "Release conditions at t = 0 with one-sigma uncertainties -- the dict of\n"
        "`jav_sim release --json`: V0_mps [m/s], theta0_deg, phi0_deg, alpha0_deg [deg],\n"
        "phidot0_rad_s [rad/s], y0_m [m], each with a _std twin, plus fit details.\n\n"
        "track: a release-camera CSV t_s,x_m,y_m,phi_deg, a dict of those arrays [s, m, m, deg],\n"
        "or a campaign folder (then {'campaign', 'aero', 'warnings', 'throws': [... 'throw_id']},\n"
        "with the campaign's field air and reduced tunnel table unless aero/air are given);\n"
        "method 'engine' (fit of the engine's flight) or 'poly' (model-free polynomials);\n"
        "sigma_pos_m [m], sigma_phi_deg [deg] camera noise (None = estimated from residuals);\n"
        "corrections: allow the BIC-selected correction accelerations; x_offset: fit an x-origin\n"
        "offset; aero/javelin: None, object or path; temperature_C [C], pressure_Pa [Pa]: air\n"
        "(None = 20 C, 101325 Pa for a track, the field air for a campaign); skip_bad: skip\n"
        "unusable throws of a campaign with a warning. Raises DataError, ValueError, SolverError.");
}

}  // namespace turbojav::py_bindings
