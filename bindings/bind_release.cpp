// Release estimation (release.hpp): a ReleaseEstimate (typed fields, to_dict() = `jav_sim
// release --json`) for one track (a CSV path or arrays), or for every throw of a campaign folder
// a CampaignReleases (to_dict() = `jav_sim release DIR --json`).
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
      py::object v = py::isinstance<py::dict>(track)
                         ? py::object(track.cast<py::dict>().attr("get")(k))
                         : py::object(py::getattr(track, k, py::none()));
      if (v.is_none())
        throw InvalidInput(std::string("track has no '") + k +
                           "', need t_s [s], x_m [m], y_m [m], phi_deg [deg]");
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
  struct stat st {};
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

py::object run_estimate(const py::object& track, const std::string& method,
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
    return py::cast(std::move(e));
  }
  // A campaign: its field air and its reduced tunnel table unless overridden (as the CLI).
  CampaignReleaseOptions co;
  co.release = o;
  co.model.javelin = javelin_from_arg(javelin);
  if (!aero.is_none()) {
    co.model.aero = aero_from_arg(aero);
    co.aero_given = true;
    std::string ap;
    co.aero_source = as_path(aero, ap) ? ap : std::string("<AeroTable>");
  }
  if (air_given) co.env = make_env(T, P);
  CampaignReleases r;
  {
    py::gil_scoped_release nogil;
    r = estimate_campaign_releases(read_campaign(path, skip_bad), co);
  }
  return py::cast(std::move(r));
}

py::dict campaign_releases_dict(const CampaignReleases& r) {
  return json_loads(campaign_releases_json(r, -1));
}

/// The estimates as columns: throw_id and the release with its one-sigmas (the JSON's units).
py::dict campaign_release_table(const CampaignReleases& r) {
  static const char* kKeys[] = {
      "V0_mps",       "V0_mps_std", "theta0_deg",     "theta0_deg_std", "phi0_deg",
      "phi0_deg_std", "alpha0_deg", "alpha0_deg_std", "phidot0_rad_s",  "phidot0_rad_s_std",
      "y0_m",         "y0_m_std",   "chi2_reduced",   "rms_pos_m",      "rms_phi_deg"};
  py::dict d;
  d["throw_id"] = py::array_t<int>(static_cast<py::ssize_t>(r.throw_id.size()), r.throw_id.data());
  std::vector<py::dict> rows;
  for (const auto& e : r.estimates) rows.push_back(release_dict(e));
  for (const char* k : kKeys) {
    std::vector<double> c;
    for (const auto& row : rows) c.push_back(row[k].cast<double>());
    d[k] = to_array(c);
  }
  std::vector<std::string> terms;
  for (const auto& e : r.estimates) terms.push_back(e.terms);
  d["terms"] = terms;
  return d;
}

void bind_campaign_releases(py::module_& m) {
  using C = CampaignReleases;
  py::class_<C> cr(m, "CampaignReleases",
                   "The release estimate of every throw of a campaign (release.hpp): typed\n"
                   "estimates, table() columns, and to_dict() equal to `jav_sim release DIR "
                   "--json`\n(also readable as that dict: r['throws']).");
  cr.def_property_readonly(
        "status", [](const C& r) { return std::string(to_string(r.status)); },
        "'ok', or 'partial' when skip_bad skipped throws (see warnings)")
      .def_readonly("message", &C::message, "'' or 'N throw(s) skipped'")
      .def("brief_report", &C::brief_report, "One line per throw.")
      .def_readonly("campaign", &C::campaign, "The campaign folder.")
      .def_readonly("aero_source", &C::aero_source,
                    "The aero table used (the JSON's 'aero'): a path, or the reduced tunnel CSV.")
      .def_readonly("warnings", &C::warnings, "Skipped throws, small track gaps, ...")
      .def_property_readonly(
          "throw_id",
          [](const C& r) {
            return py::array_t<int>(static_cast<py::ssize_t>(r.throw_id.size()), r.throw_id.data());
          },
          "(N,) throw ids, campaign order")
      .def_readonly("estimates", &C::estimates, "The N ReleaseEstimate objects, campaign order.")
      .def(
          "table", [](const C& r) { return campaign_release_table(r); },
          "Columns {throw_id, V0_mps, V0_mps_std, theta0_deg, ..., y0_m_std, chi2_reduced,\n"
          "rms_pos_m, rms_phi_deg: arrays; terms: list}, units as the JSON keys.")
      .def(
          "to_dataframe",
          [](const C& r) {
            return to_dataframe(campaign_release_table(r), "CampaignReleases.to_dataframe()",
                                "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).")
      .def("__repr__", [](const C& r) {
        return "<CampaignReleases " + std::to_string(r.estimates.size()) + " throws of " +
               r.campaign + ">";
      });
  def_dict_view(cr, &campaign_releases_dict,
                "The dict of `jav_sim release DIR --json` (full precision).");
}

}  // namespace

void bind_release(py::module_& m) {
  using E = ReleaseEstimate;
  py::class_<E> c(
      m, "ReleaseEstimate",
      "Release conditions at t = 0 with one-sigma uncertainties (release.hpp): typed\n"
      "fields in SI with angles in degrees, status/message/brief_report(), and to_dict()\n"
      "equal to `jav_sim release --json` (also readable as that dict: e['V0_mps']).");
  auto deg = [](double rad) { return rad_to_deg(rad); };
  c.def_property_readonly(
       "status", [](const E& e) { return to_string(e.status); },
       "'ok' (an estimate that cannot be made raises instead).")
      .def_readonly("message", &E::message, "Notes of the fit (glitches ignored, ...), or ''.")
      .def("brief_report", &E::brief_report, "One-line readable summary.")
      .def_readonly("method", &E::method, "'engine' or 'polynomial'.")
      .def_readonly("terms", &E::terms, "Model terms chosen by BIC, e.g. 'dx + c2'.")
      .def_property_readonly(
          "V0_mps", [](const E& e) { return e.release.V0_mps; }, "Speed [m/s].")
      .def_property_readonly(
          "theta0_deg", [deg](const E& e) { return deg(e.release.theta0_rad); },
          "Flight-path angle [deg].")
      .def_property_readonly(
          "phi0_deg", [deg](const E& e) { return deg(e.release.phi0_rad); }, "Attitude [deg].")
      .def_property_readonly(
          "alpha0_deg", [deg](const E& e) { return deg(e.release.alpha0_rad()); },
          "Angle of attack phi0 - theta0 [deg].")
      .def_property_readonly(
          "phidot0_rad_s", [](const E& e) { return e.release.phidot0_rad_s; },
          "Pitch rate [rad/s].")
      .def_property_readonly(
          "y0_m", [](const E& e) { return e.release.y0_m; }, "CoM height [m].")
      .def_readonly("V0_mps_std", &E::V0_mps_std, "One sigma of V0 [m/s].")
      .def_property_readonly(
          "theta0_deg_std", [deg](const E& e) { return deg(e.theta0_rad_std); },
          "One sigma of theta0 [deg].")
      .def_property_readonly(
          "phi0_deg_std", [deg](const E& e) { return deg(e.phi0_rad_std); },
          "One sigma of phi0 [deg].")
      .def_property_readonly(
          "alpha0_deg_std", [deg](const E& e) { return deg(e.alpha0_rad_std); },
          "One sigma of alpha0 [deg].")
      .def_readonly("phidot0_rad_s_std", &E::phidot0_rad_s_std, "One sigma of phidot0 [rad/s].")
      .def_readonly("y0_m_std", &E::y0_m_std, "One sigma of y0 [m].")
      .def_property_readonly(
          "covariance",
          [](const E& e) {
            py::array_t<double> a({5, 5});
            auto w = a.mutable_unchecked<2>();
            for (int i = 0; i < 5; ++i)
              for (int j = 0; j < 5; ++j) w(i, j) = e.covariance(i, j);
            return a;
          },
          "Covariance of (V0 [m/s], theta0 [rad], phi0 [rad], phidot0 [rad/s], y0 [m]), 5 x 5.")
      .def_readonly("n_samples", &E::n_samples, "Samples used (t >= 0, glitches removed).")
      .def_readonly("n_outliers", &E::n_outliers, "Glitches ignored.")
      .def_readonly("rms_pos_m", &E::rms_pos_m, "Position residual rms [m].")
      .def_property_readonly(
          "rms_phi_deg", [deg](const E& e) { return deg(e.rms_phi_rad); },
          "Attitude residual rms [deg].")
      .def_readonly("sigma_pos_m", &E::sigma_pos_m, "Position noise of the weights [m].")
      .def_property_readonly(
          "sigma_phi_deg", [deg](const E& e) { return deg(e.sigma_phi_rad); },
          "Attitude noise of the weights [deg].")
      .def_readonly("noise_estimated", &E::noise_estimated,
                    "True if the noise came from the residuals.")
      .def_readonly("chi2_reduced", &E::chi2_reduced, "chi^2 / dof of the chosen fit.")
      .def_readonly("iterations", &E::iterations,
                    "Levenberg-Marquardt iterations of the chosen fit.")
      .def("__repr__", [](const E& e) { return "ReleaseEstimate(" + e.brief_report() + ")"; });
  def_dict_view(c, &release_dict, "The dict of `jav_sim release --json` (full precision).");

  bind_campaign_releases(m);

  m.def("estimate_release", &run_estimate, py::arg("track"), py::arg("method") = "engine",
        py::arg("sigma_pos_m") = py::none(), py::arg("sigma_phi_deg") = py::none(),
        py::arg("corrections") = true, py::arg("x_offset") = true, py::arg("aero") = py::none(),
        py::arg("javelin") = py::none(), py::arg("temperature_C") = py::none(),
        py::arg("pressure_Pa") = py::none(), py::arg("skip_bad") = false,
        "Release conditions at t = 0 with one-sigma uncertainties -- a ReleaseEstimate whose\n"
        "to_dict() is `jav_sim release --json`: V0_mps [m/s], theta0_deg, phi0_deg, alpha0_deg\n"
        "[deg], phidot0_rad_s [rad/s], y0_m [m], each with a _std twin, plus fit details.\n\n"
        "track: a release-camera CSV t_s,x_m,y_m,phi_deg, a dict of those arrays [s, m, m, deg],\n"
        "or a campaign folder (then a CampaignReleases, to_dict() = `jav_sim release DIR --json`,\n"
        "with the campaign's field air and reduced tunnel table unless aero/air are given);\n"
        "method 'engine' (fit of the engine's flight) or 'poly' (model-free polynomials);\n"
        "sigma_pos_m [m], sigma_phi_deg [deg] camera noise (None = estimated from residuals);\n"
        "corrections: allow the BIC-selected correction accelerations; x_offset: fit an x-origin\n"
        "offset; aero/javelin: None, object or path; temperature_C [C], pressure_Pa [Pa]: air\n"
        "(None = 20 C, 101325 Pa for a track, the field air for a campaign); skip_bad: skip\n"
        "unusable throws of a campaign with a warning. Raises DataError, ValueError, SolverError.");
}

}  // namespace turbojav::py_bindings
