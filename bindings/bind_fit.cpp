// The closed loop on a campaign, fit half: fit() (fit_campaign.hpp, the paper's section 3.1)
// returns the typed FitCampaignResult, whose to_dict() is json.loads of the very JSON text
// `jav_sim fit --json` prints (fit_campaign_json), and whose series and per-throw columns are
// numpy arrays. Also the types fit and analyze share: Metrics, ThrowErrors, TrackNoise, and the
// per-throw before/after table (throws_table) both results give as table().
#include "common.hpp"
#include "turbojav/fit_campaign.hpp"

namespace turbojav::py_bindings {

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

std::string path_arg(const py::object& o, const char* what) {
  std::string p;
  if (!as_path(o, p))
    throw InvalidInput(std::string(what) + " = " + py::repr(o).cast<std::string>() +
                       ", need a path");
  return p;
}

namespace {

/// One column of the "throws" rows of the JSON: the row key, which side of the before/after
/// pair it reads (baseline = simulation A, final = the fitted or selected model) and the field;
/// angles are stored in rad and written in deg.
struct ThrowColumn {
  const char* name;
  bool final;
  double ThrowErrors::*field;
  bool deg;
};
// The keys of throw_before_after_json (src/loop/metrics_json.hpp), in its order: the rows of
// both `fit` and `analyze` (and throws_before_after.csv).
const ThrowColumn kCommonColumns[] = {
    {"tape_m", false, &ThrowErrors::distance_tape_m, false},
    {"baseline_distance_m", false, &ThrowErrors::distance_sim_m, false},
    {"final_distance_m", true, &ThrowErrors::distance_sim_m, false},
    {"baseline_error_pct", false, &ThrowErrors::distance_error_pct, false},
    {"final_error_pct", true, &ThrowErrors::distance_error_pct, false},
    {"baseline_rmse_m", false, &ThrowErrors::rmse_pos_m, false},
    {"final_rmse_m", true, &ThrowErrors::rmse_pos_m, false},
    {"baseline_phi_rmse_deg", false, &ThrowErrors::rmse_phi_rad, true},
    {"final_phi_rmse_deg", true, &ThrowErrors::rmse_phi_rad, true}};
// The keys fit_campaign_json adds to each row, in its order.
const ThrowColumn kFitColumns[] = {
    {"baseline_alpha_amp_ratio", false, &ThrowErrors::alpha_amp_ratio, false},
    {"final_alpha_amp_ratio", true, &ThrowErrors::alpha_amp_ratio, false},
    {"distance_track_m", false, &ThrowErrors::distance_track_m, false},
    {"apex_meas_m", false, &ThrowErrors::apex_meas_m, false},
    {"baseline_apex_m", false, &ThrowErrors::apex_sim_m, false},
    {"final_apex_m", true, &ThrowErrors::apex_sim_m, false},
    {"baseline_alpha_rmse_deg", false, &ThrowErrors::rmse_alpha_rad, true},
    {"final_alpha_rmse_deg", true, &ThrowErrors::rmse_alpha_rad, true}};

void add_columns(py::dict& d, const std::vector<ThrowErrors>& a, const std::vector<ThrowErrors>& b,
                 const ThrowColumn* begin, const ThrowColumn* end) {
  for (const ThrowColumn* c = begin; c != end; ++c) {
    std::vector<double> v;
    for (const ThrowErrors& e : c->final ? b : a)
      v.push_back(c->deg ? rad_to_deg(e.*(c->field)) : e.*(c->field));
    d[c->name] = to_array(v);
  }
}

// Fig. 3 as {series: {column: array}} (what --fig3-out writes, from the typed data).
py::dict fig3_series(const FitCampaignResult& r) {
  py::dict out;
  const Fig3Data& g = r.fig3;
  if (g.throw_id <= 0) return out;
  out["measured"] = track_series(g.measured, g.alpha_meas_rad);
  out["simulation_A"] = sim_series(g.simulation_A);
  out["simulation_B"] = sim_series(g.simulation_B);
  return out;
}

py::dict fit_dict(const FitCampaignResult& r) { return json_loads(fit_campaign_json(r)); }

py::dict fit_throw_table(const FitCampaignResult& r) {
  py::dict d = throws_table(r.baseline_throws, r.final_throws);
  add_columns(d, r.baseline_throws, r.final_throws, std::begin(kFitColumns), std::end(kFitColumns));
  return d;
}

FitCampaignResult run_fit(const py::object& campaign_dir, const std::string& effect,
                          const py::object& throw_id, const py::object& fig3_k,
                          const py::object& javelin, double tape_sigma_m, int threads,
                          bool verbose) {
  FitCampaignOptions o;
  o.effect = effect;
  o.threads = threads;
  o.verbose = verbose;
  o.tape_sigma_m = tape_sigma_m;
  if (!javelin.is_none()) o.javelin_path = path_arg(javelin, "javelin");
  if (!throw_id.is_none()) {
    o.fig3_throw = throw_id.cast<int>();
    detail::require(o.fig3_throw > 0, "throw_id", o.fig3_throw, "> 0 (a throw id of throws.csv)");
  }
  if (!fig3_k.is_none()) {
    o.fig3_k = fig3_k.cast<double>();
    detail::require(std::isfinite(o.fig3_k) && o.fig3_k >= 0.0, "fig3_k", o.fig3_k, ">= 0");
  }
  const std::string dir = path_arg(campaign_dir, "campaign_dir");
  FitCampaignResult r;
  {
    py::gil_scoped_release nogil;
    r = fit_campaign(dir, o);
  }
  return r;
}

void bind_shared_types(py::module_& m) {
  py::class_<TrackNoise>(m, "TrackNoise", "White-noise level of the flight tracks (residuals.hpp).")
      .def_readonly("pos_m", &TrackNoise::pos_m, "position sigma [m]")
      .def_readonly("phi_rad", &TrackNoise::phi_rad, "attitude sigma [rad]")
      .def_property_readonly(
          "phi_deg", [](const TrackNoise& n) { return rad_to_deg(n.phi_rad); },
          "attitude sigma [deg] (the JSON's sigma_phi_deg / flight_phi_deg)")
      .def("__repr__", [](const TrackNoise& n) {
        return "TrackNoise(pos_m=" + py::repr(py::float_(n.pos_m)).cast<std::string>() +
               ", phi_rad=" + py::repr(py::float_(n.phi_rad)).cast<std::string>() + ")";
      });
  py::class_<Metrics> mc(m, "Metrics",
                         "Pooled errors over the throws (residuals.hpp); to_dict() is the JSON's "
                         "'baseline' / 'final' object of `jav_sim fit` and `jav_sim analyze`.");
  mc.def_readonly("median_abs_distance_error_pct", &Metrics::median_abs_distance_error_pct,
                  "median |distance error| against the tape [%]")
      .def_readonly("max_abs_distance_error_pct", &Metrics::max_abs_distance_error_pct,
                    "largest |distance error| [%]")
      .def_readonly("within_5pct_fraction", &Metrics::within_5pct_fraction,
                    "fraction of throws within 5 % of the tape [-]")
      .def_readonly("median_distance_bias_pct", &Metrics::median_distance_bias_pct,
                    "median signed distance error [%]")
      .def_readonly("trajectory_rmse_m", &Metrics::trajectory_rmse_m,
                    "RMS position error over the flight tracks [m]")
      .def_readonly("phi_rmse_deg", &Metrics::phi_rmse_deg, "RMS attitude error [deg]")
      .def_readonly("apex_error_m", &Metrics::apex_error_m, "median |apex_sim - apex_meas| [m]")
      .def("to_dict", &metrics_dict, "The JSON's metrics object (same keys and numbers).")
      .def("__repr__", [](const Metrics& x) {
        return "Metrics(median_abs_distance_error_pct=" +
               py::repr(py::float_(x.median_abs_distance_error_pct)).cast<std::string>() + ")";
      });
  py::class_<ThrowErrors>(m, "ThrowErrors",
                          "Errors of one simulated throw against its measurements.")
      .def_readonly("id", &ThrowErrors::id, "throw id (throws.csv)")
      .def_readonly("distance_sim_m", &ThrowErrors::distance_sim_m, "simulated distance [m]")
      .def_readonly("distance_tape_m", &ThrowErrors::distance_tape_m, "tape distance [m]")
      .def_readonly("distance_track_m", &ThrowErrors::distance_track_m,
                    "distance extrapolated from the field track [m]")
      .def_readonly("distance_error_pct", &ThrowErrors::distance_error_pct,
                    "100 (sim - tape) / tape, signed [%]")
      .def_readonly("apex_sim_m", &ThrowErrors::apex_sim_m, "simulated apex height [m]")
      .def_readonly("apex_meas_m", &ThrowErrors::apex_meas_m, "measured apex height [m]")
      .def_readonly("rmse_pos_m", &ThrowErrors::rmse_pos_m,
                    "sqrt(mean(dx^2 + dy^2)) over the flight track [m]")
      .def_readonly("rmse_phi_rad", &ThrowErrors::rmse_phi_rad, "RMS attitude error [rad]")
      .def_readonly("rmse_alpha_rad", &ThrowErrors::rmse_alpha_rad,
                    "RMS angle-of-attack error [rad] (track alpha from its smoothed velocity)")
      .def_readonly("alpha_amp_ratio", &ThrowErrors::alpha_amp_ratio,
                    "simulated / measured RMS alpha oscillation amplitude [-]")
      .def("__repr__", [](const ThrowErrors& e) {
        return "ThrowErrors(id=" + std::to_string(e.id) + ", distance_error_pct=" +
               py::repr(py::float_(e.distance_error_pct)).cast<std::string>() + ")";
      });
}

void bind_fit_campaign_result(py::module_& m) {
  using R = FitCampaignResult;
  py::class_<R> c(m, "FitCampaignResult",
                  "The finding of fit() as data; to_dict() == `jav_sim fit --json`.");
  c.def_property_readonly(
       "status", [](const R& r) { return std::string(to_string(r.status)); },
       "'converged' or 'not_converged' (the least-squares fit)")
      .def_readonly("message", &R::message, "the fit's message (the JSON's fit_message)")
      .def_readonly("effect", &R::effect, "the fitted term, e.g. 'pitch_damping_quadratic'")
      .def_readonly("param_name", &R::param_name, "its parameter, e.g. 'k' (JSON keys k, k_std)")
      .def_readonly("full_param_name", &R::full_param_name,
                    "'<effect>.<param>', e.g. 'pitch_damping_quadratic.k'")
      .def_readonly("param", &R::param, "fitted parameter value (unit of the term's parameter)")
      .def_readonly("param_std", &R::param_std,
                    "Gauss-Newton sigma of param, scaled by the reduced chi^2")
      .def_readonly("noise", &R::noise,
                    "TrackNoise of the flight-track samples in the objective (the JSON's "
                    "sigma_pos_m, sigma_phi_deg)")
      .def_readonly("rms_normalised", &R::rms_normalised,
                    "normalised RMS residual of the fit (1 = camera noise)")
      .def_readonly("baseline", &R::baseline, "Metrics of simulation A (the JSON's 'baseline')")
      .def_readonly("final_metrics", &R::final_metrics,
                    "Metrics of the fitted simulation B (the JSON's 'final')")
      .def_readonly("baseline_throws", &R::baseline_throws,
                    "list of ThrowErrors of simulation A, campaign order")
      .def_readonly("final_throws", &R::final_throws,
                    "list of ThrowErrors of simulation B, campaign order")
      .def_property_readonly(
          "throw_id", [](const R& r) { return throw_ids(r.baseline_throws); },
          "throw ids, campaign order (int array)")
      .def_property_readonly(
          "fig3_throw_id", [](const R& r) { return r.fig3.throw_id; },
          "throw of the Fig. 3 data (0: none asked for)")
      .def_property_readonly(
          "fig3_k_simulation_B", [](const R& r) { return r.fig3.k_simulation_B; },
          "the parameter of simulation B in Fig. 3")
      .def_property_readonly("fig3_series", &fig3_series,
                             "Fig. 3 as {'measured', 'simulation_A', 'simulation_B'} -> {t_s [s], "
                             "x_m, y_m [m], phi_deg, alpha_deg [deg]} arrays, what --fig3-out "
                             "writes (empty without throw_id)")
      .def("brief_report", &R::brief_report,
           "one line: status, parameter with sigma, median |distance error| A -> B")
      .def("__repr__", [](const R& r) { return "FitCampaignResult(" + r.brief_report() + ")"; });
  for (const char* name : {"tape_m", "baseline_distance_m", "final_distance_m",
                           "baseline_error_pct", "final_error_pct"})
    c.def_property_readonly(
        name, [name](const R& r) { return dict_item(fit_throw_table(r), name); },
        (std::string("the column ") + name + " of table() (float array, campaign order)").c_str());
  c.def("table", &fit_throw_table,
        "The JSON's throws rows as columns {throw_id (int), tape_m, baseline_distance_m,\n"
        "final_distance_m, baseline_error_pct, final_error_pct, baseline_rmse_m, final_rmse_m,\n"
        "baseline_phi_rmse_deg, final_phi_rmse_deg, baseline_alpha_amp_ratio,\n"
        "final_alpha_amp_ratio, distance_track_m, apex_meas_m, baseline_apex_m, final_apex_m,\n"
        "baseline_alpha_rmse_deg, final_alpha_rmse_deg: arrays} [m, %, deg], campaign order.")
      .def(
          "to_dataframe",
          [](const R& r) {
            return to_dataframe(fit_throw_table(r), "FitCampaignResult.to_dataframe()", "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).");
  def_dict_view(c, &fit_dict, "The dict of `jav_sim fit --json` (the same JSON text).");
}

}  // namespace

py::dict metrics_dict(const Metrics& x) {
  py::dict e;
  e["median"] = x.median_abs_distance_error_pct;
  e["max"] = x.max_abs_distance_error_pct;
  e["within_5pct_fraction"] = x.within_5pct_fraction;
  e["median_signed"] = x.median_distance_bias_pct;
  py::dict d;
  d["distance_error_pct"] = e;
  d["trajectory_rmse_m"] = x.trajectory_rmse_m;
  d["phi_rmse_deg"] = x.phi_rmse_deg;
  d["apex_error_m"] = x.apex_error_m;
  return d;
}

py::array_t<int> throw_ids(const std::vector<ThrowErrors>& throws) {
  std::vector<int> v;
  for (auto& e : throws) v.push_back(e.id);
  return py::array_t<int>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::dict throws_table(const std::vector<ThrowErrors>& baseline,
                      const std::vector<ThrowErrors>& final_throws) {
  py::dict d;
  d["throw_id"] = throw_ids(baseline);
  add_columns(d, baseline, final_throws, std::begin(kCommonColumns), std::end(kCommonColumns));
  return d;
}

py::dict track_series(const Track& t, const std::vector<double>& alpha_rad) {
  std::vector<double> phi_deg, alpha_deg;
  for (size_t k = 0; k < t.size(); ++k) {
    phi_deg.push_back(rad_to_deg(t.phi_rad[k]));
    alpha_deg.push_back(rad_to_deg(alpha_rad[k]));
  }
  py::dict s;
  s["t_s"] = to_array(t.t_s);
  s["x_m"] = to_array(t.x_m);
  s["y_m"] = to_array(t.y_m);
  s["phi_deg"] = to_array(phi_deg);
  s["alpha_deg"] = to_array(alpha_deg);
  return s;
}

py::dict sim_series(const SimResult& r) {
  std::vector<double> c[5];
  for (int k = 0; k < r.samples.rows(); ++k) {
    c[0].push_back(r.samples(k, kColT));
    c[1].push_back(r.samples(k, kColX));
    c[2].push_back(r.samples(k, kColY));
    c[3].push_back(rad_to_deg(r.samples(k, kColPhi)));
    c[4].push_back(rad_to_deg(r.samples(k, kColAlpha)));
  }
  py::dict s;
  s["t_s"] = to_array(c[0]);
  s["x_m"] = to_array(c[1]);
  s["y_m"] = to_array(c[2]);
  s["phi_deg"] = to_array(c[3]);
  s["alpha_deg"] = to_array(c[4]);
  return s;
}

py::object dict_item(const py::dict& d, const char* key) { return d[key]; }

void bind_fit(py::module_& m) {
  bind_shared_types(m);
  bind_fit_campaign_result(m);
  const FitCampaignOptions d;
  m.def("fit", &run_fit, py::arg("campaign_dir"), py::arg("effect") = d.effect,
        py::arg("throw_id") = py::none(), py::arg("fig3_k") = py::none(), py::kw_only(),
        py::arg("javelin") = py::none(), py::arg("tape_sigma_m") = d.tape_sigma_m,
        py::arg("threads") = d.threads, py::arg("verbose") = false,
        "Least-squares fit of one term's parameter (default the pitch damping k of eq. 6 [-])\n"
        "over all throws of a campaign folder, releases refined jointly; simulation A (k = 0)\n"
        "against the fitted simulation B per throw. Returns a FitCampaignResult: param,\n"
        "param_std, baseline / final_metrics (Metrics), per-throw ThrowErrors and table()\n"
        "columns [m, %, deg], brief_report(); to_dict() is the dict of `jav_sim fit --json`.\n\n"
        "throw_id: also compute Fig. 3 data of that throw (fig3_series: {'measured',\n"
        "'simulation_A', 'simulation_B'} -> {t_s [s], x_m, y_m [m], phi_deg, alpha_deg [deg]}\n"
        "arrays, what --fig3-out writes); fig3_k: k of simulation B there (None = fitted);\n"
        "javelin: JSON path (None = the campaign's, else Table 1); tape_sigma_m: tape sigma [m];\n"
        "threads: 0 = all cores; verbose: progress on stderr. Releases the GIL.");
  // The name of the typed function before fit() returned the same type (kept: one line).
  m.attr("fit_campaign") = m.attr("fit");
}

}  // namespace turbojav::py_bindings
