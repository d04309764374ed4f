// Optimal release and distance map (optimize.hpp): OptimizeResult (to_dict() = `jav_sim optimize
// --json`) and DistanceMap (numpy grid, table() = `jav_sim map`); the release scatter
// (dispersion.hpp): DispersionResult, RobustResult and CampaignScatter. Every result is bound
// under its C++ name with typed fields; the computations run without the GIL.
#include <pybind11/eigen.h>

#include "common.hpp"
#include "turbojav/dispersion.hpp"
#include "turbojav/optimize.hpp"
#include "turbojav/study.hpp"

namespace turbojav::py_bindings {

namespace {

/// The model of jav_sim optimize/map (optimize_options.hpp): k = 0.9 by default; model = the
/// JSON of `jav_sim analyze` replaces the effects (an explicit k replaces its pitch damping);
/// effects adds further terms. description: the CLI's "model" text.
FlightModel release_model(const py::object& k, const py::object& model_json, const py::object& aero,
                          const py::object& javelin, const py::object& effects,
                          std::string* description) {
  FlightModel m = make_model(0.0, aero, javelin, effects);
  std::string aero_name = "default table", path;
  if (!aero.is_none()) aero_name = as_path(aero, path) ? path : std::string("<AeroTable>");
  std::string desc = "aero " + aero_name;
  const EffectList extra = m.effects;
  std::string mp;
  if (!model_json.is_none() && !as_path(model_json, mp))
    throw InvalidInput("model = " + py::repr(model_json).cast<std::string>() +
                       ", need a path to the JSON of jav_sim analyze");
  double kk = 0.9;
  if (!k.is_none()) kk = k.cast<double>();
  detail::require(std::isfinite(kk) && kk >= 0.0, "k", kk,
                  mp.empty() ? "k >= 0 (0 = simulation A)" : "k >= 0");
  m.effects = release_model_effects(mp, kk, !k.is_none());
  if (!mp.empty()) desc += ", effects of " + mp;
  for (auto& e : extra) m.effects.push_back(e);
  desc += ", effects:" + effects_description(m.effects);
  if (description) *description = desc;
  return m;
}

/// Release scatter from the keyword arguments (as scatter_options.hpp for the CLI): sd per
/// variable, or cov (5 x 5 array or CSV path), or scatter_from (a campaign folder).
struct ScatterArgs {
  ReleaseScatter scatter;
  std::optional<CampaignScatter> campaign;
  std::string source = "options";
};
ScatterArgs scatter_args(double sd_V0_mps, double sd_theta0_deg, double sd_alpha0_deg,
                         double sd_phidot0_rad_s, double sd_y0_m, const py::object& cov,
                         const py::object& scatter_from, double wind_mps, double wind_sd_mps) {
  ScatterArgs a;
  a.scatter.sd = {sd_V0_mps, sd_theta0_deg, sd_alpha0_deg, sd_phidot0_rad_s, sd_y0_m};
  if (!cov.is_none() && !scatter_from.is_none())
    throw InvalidInput("cov and scatter_from exclude each other");
  std::string path;
  if (!cov.is_none()) {
    if (as_path(cov, path)) {
      a.scatter.covariance = read_covariance_csv(path);
      a.source = path;
    } else {
      a.scatter.covariance = cov.cast<Eigen::Matrix<double, 5, 5>>();
      a.source = "<covariance from Python>";
    }
  } else if (!scatter_from.is_none()) {
    if (!as_path(scatter_from, path))
      throw InvalidInput("scatter_from = " + py::repr(scatter_from).cast<std::string>() +
                         ", need a campaign folder");
    const Study st = load_study(path);
    a.campaign = scatter_from_estimates(st.releases);
    a.scatter = a.campaign->scatter;
    a.source = path + " (" + std::to_string(a.campaign->n_throws) + " throws)";
  }
  a.scatter.wind_mps = wind_mps;
  a.scatter.wind_sd_mps = wind_sd_mps;
  return a;
}

/// A result with the model text its JSON carries.
struct PyOptimize {
  OptimizeResult r;
  std::string model;
};
struct PyDispersion {
  DispersionResult r;
  std::string model;
};
struct PyRobust {
  RobustResult r;
  std::string model;
};
struct PyDistanceMap {
  DistanceMap r;
  std::string model;
};

constexpr const char* kReleaseKey[5] = {"V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s",
                                        "y0_m"};

py::dict campaign_scatter_dict(const CampaignScatter& c) {
  py::dict d;
  const auto a = c.median.as_array();
  py::dict med, sd;
  for (int k = 0; k < 5; ++k) {
    med[kReleaseKey[k]] = a[k];
    sd[kReleaseKey[k]] = c.scatter.sd[k];
  }
  d["median"] = med;
  d["sd"] = sd;
  d["covariance"] = Eigen::Matrix<double, 5, 5>(*c.scatter.covariance);
  d["sample_covariance"] = Eigen::Matrix<double, 5, 5>(c.sample_covariance);
  d["estimation_covariance"] = Eigen::Matrix<double, 5, 5>(c.estimation_covariance);
  d["n_throws"] = c.n_throws;
  d["notes"] = c.notes;
  return d;
}

py::dict optimize_dict(const PyOptimize& o) {
  return json_loads(optimize_result_json(o.r, o.model));
}
py::dict dispersion_dict(const PyDispersion& d) {
  return json_loads(dispersion_result_json(d.r, d.model));
}
py::dict robust_dict(const PyRobust& d) { return json_loads(robust_result_json(d.r, d.model)); }

/// The map as the dict distance_map() has always returned (distance_m an (nT, nA, nP) array).
py::dict distance_map_dict(const PyDistanceMap& w) {
  const DistanceMap& dm = w.r;
  const auto nt = static_cast<py::ssize_t>(dm.theta0_deg.size());
  const auto na = static_cast<py::ssize_t>(dm.alpha0_deg.size());
  const auto np_ = static_cast<py::ssize_t>(dm.phidot0_rad_s.size());
  py::array_t<double> d({nt, na, np_});
  std::copy(dm.distance_m.begin(), dm.distance_m.end(), d.mutable_data());
  py::dict out;
  out["V0_mps"] = dm.V0_mps;
  out["y0_m"] = dm.y0_m;
  out["theta0_deg"] = to_array(dm.theta0_deg);
  out["alpha0_deg"] = to_array(dm.alpha0_deg);
  out["phidot0_rad_s"] = to_array(dm.phidot0_rad_s);
  out["distance_m"] = d;
  out["n_threads"] = dm.n_threads;
  out["model"] = w.model;
  return out;
}

/// The long-form columns of `jav_sim map` (distance_map_csv): theta0 slowest, phidot0 fastest.
py::dict distance_map_table(const DistanceMap& dm) {
  std::vector<double> th, al, ph;
  for (double t : dm.theta0_deg)
    for (double a : dm.alpha0_deg)
      for (double p : dm.phidot0_rad_s) {
        th.push_back(t);
        al.push_back(a);
        ph.push_back(p);
      }
  py::dict d;
  d["theta0_deg"] = to_array(th);
  d["alpha0_deg"] = to_array(al);
  d["phidot0_rad_s"] = to_array(ph);
  d["distance_m"] = to_array(dm.distance_m);
  return d;
}

/// The columns of dispersion_samples_csv (`jav_sim dispersion --out`).
py::dict dispersion_samples(const DispersionResult& r) {
  static const char* kCol[kNumScatterInputs] = {"V0_mps",        "theta0_deg", "alpha0_deg",
                                                "phidot0_rad_s", "y0_m",       "wind_mps"};
  py::dict d;
  for (int k = 0; k < kNumScatterInputs; ++k) {
    std::vector<double> c;
    c.reserve(r.inputs.size());
    for (const auto& row : r.inputs) c.push_back(row[static_cast<size_t>(k)]);
    d[kCol[k]] = to_array(c);
  }
  d["distance_m"] = to_array(r.distance_m);
  d["time_beyond_table_s"] = to_array(r.time_beyond_table_s);
  return d;
}

/// The starts of the search as columns (to_dict()["starts"] as arrays).
py::dict optimize_starts(const OptimizeResult& r) {
  std::vector<std::string> method;
  std::vector<double> th, al, ph, dist, ev;
  for (const auto& st : r.starts) {
    method.push_back(st.method);
    th.push_back(st.x[0]);
    al.push_back(st.x[1]);
    ph.push_back(st.x[2]);
    dist.push_back(st.distance_m);
    ev.push_back(st.n_evals);
  }
  py::dict d;
  d["method"] = method;
  d["theta0_deg"] = to_array(th);
  d["alpha0_deg"] = to_array(al);
  d["phidot0_rad_s"] = to_array(ph);
  d["distance_m"] = to_array(dist);
  d["n_evals"] = py::array_t<double>(to_array(ev)).attr("astype")("int64");
  return d;
}

/// One read-only property per field of the wrapped result W::r (w.r.*member).
template <class W, class R, class T>
void def_field(py::class_<W>& c, const char* name, T R::*member, const char* doc) {
  c.def_property_readonly(
      name, [member](const W& w) { return w.r.*member; }, doc);
}

/// status (its stable name), message, brief_report() and the model text of a wrapped result.
template <class W>
void def_result_basics(py::class_<W>& c, const char* status_doc) {
  c.def_property_readonly(
       "status", [](const W& w) { return std::string(to_string(w.r.status)); }, status_doc)
      .def_property_readonly(
          "message", [](const W& w) { return w.r.message; }, "the result's message")
      .def_readonly("model", &W::model, "the flight model in words (the JSON's 'model')")
      .def(
          "brief_report", [](const W& w) { return w.r.brief_report(); },
          "readable summary of the result");
}

py::object run_optimize(
    double V0, double y0, const py::object& k, const py::object& aero, const py::object& model_json,
    const py::object& effects, const py::object& javelin, double temperature_C, double pressure_Pa,
    double theta0_min_deg, double theta0_max_deg, double alpha0_min_deg, double alpha0_max_deg,
    double phidot0_min_rad_s, double phidot0_max_rad_s, const py::object& theta0_deg,
    const py::object& alpha0_deg, const py::object& phidot0_rad_s, const std::string& global,
    const std::string& local, int global_evals, int local_evals, int starts, long seed,
    double agree_tol_m, const std::string& method, double rtol, const py::object& robust,
    double sd_V0_mps, double sd_theta0_deg, double sd_alpha0_deg, double sd_phidot0_rad_s,
    double sd_y0_m, const py::object& cov, const py::object& scatter_from, double wind_mps,
    double wind_sd_mps, int robust_samples, int check_samples, long robust_seed, int threads) {
  std::string desc;
  const FlightModel model = release_model(k, model_json, aero, javelin, effects, &desc);
  const Environment env = make_env(temperature_C, pressure_Pa);
  ReleaseBounds b;
  b.theta0_min_deg = theta0_min_deg;
  b.theta0_max_deg = theta0_max_deg;
  b.alpha0_min_deg = alpha0_min_deg;
  b.alpha0_max_deg = alpha0_max_deg;
  b.phidot0_min_rad_s = phidot0_min_rad_s;
  b.phidot0_max_rad_s = phidot0_max_rad_s;
  FixedRelease f;
  if (!theta0_deg.is_none()) f.theta0_deg = theta0_deg.cast<double>();
  if (!alpha0_deg.is_none()) f.alpha0_deg = alpha0_deg.cast<double>();
  if (!phidot0_rad_s.is_none()) f.phidot0_rad_s = phidot0_rad_s.cast<double>();
  OptimizeOptions o;
  try {
    o.global = global_algorithm_from_name(global);
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("global_algorithm: ") + e.what());
  }
  try {
    o.local = local_algorithm_from_name(local);
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("local_algorithm: ") + e.what());
  }
  o.global_max_evals = global_evals;
  o.local_max_evals = local_evals;
  o.n_starts = starts;
  detail::require(seed >= 0, "seed", static_cast<double>(seed), ">= 0");
  o.seed = static_cast<unsigned>(seed);
  o.agree_tol_m = agree_tol_m;
  o.sim.method = parse_method(method);
  o.sim.rtol = o.sim.atol = rtol;
  if (!robust.is_none()) {
    RobustOptions ro;
    ro.stat = robust_stat_from_name(robust.cast<std::string>());
    ro.n_samples = robust_samples;
    ro.n_check = check_samples;
    detail::require(robust_seed >= 1, "robust_seed", static_cast<double>(robust_seed), ">= 1");
    ro.seed = static_cast<std::uint64_t>(robust_seed);
    ro.n_threads = threads;
    ro.optimize = o;
    const ScatterArgs sa = scatter_args(sd_V0_mps, sd_theta0_deg, sd_alpha0_deg, sd_phidot0_rad_s,
                                        sd_y0_m, cov, scatter_from, wind_mps, wind_sd_mps);
    PyRobust out;
    out.model = desc + "; scatter from " + sa.source;
    {
      py::gil_scoped_release nogil;
      out.r = optimize_robust_release(model, env, V0, y0, sa.scatter, b, f, ro);
    }
    return py::cast(std::move(out));
  }
  PyOptimize out;
  out.model = desc;
  {
    py::gil_scoped_release nogil;
    out.r = optimize_release(model, env, V0, y0, b, f, o);
  }
  return py::cast(std::move(out));
}

PyDispersion run_dispersion(double V0, double theta0_deg, double alpha0_deg, double phidot0_rad_s,
                            double y0, const py::object& k, const py::object& aero,
                            const py::object& model_json, const py::object& effects,
                            const py::object& javelin, double temperature_C, double pressure_Pa,
                            double sd_V0_mps, double sd_theta0_deg, double sd_alpha0_deg,
                            double sd_phidot0_rad_s, double sd_y0_m, const py::object& cov,
                            const py::object& scatter_from, double wind_mps, double wind_sd_mps,
                            int samples, long seed, const std::vector<double>& marks_m,
                            int bootstrap, double conf_level, bool sobol, int threads,
                            const std::string& method, double rtol, bool aim_given) {
  std::string desc;
  const FlightModel model = release_model(k, model_json, aero, javelin, effects, &desc);
  const Environment env = make_env(temperature_C, pressure_Pa);
  const ScatterArgs sa = scatter_args(sd_V0_mps, sd_theta0_deg, sd_alpha0_deg, sd_phidot0_rad_s,
                                      sd_y0_m, cov, scatter_from, wind_mps, wind_sd_mps);
  ReleaseAim aim{V0, theta0_deg, alpha0_deg, phidot0_rad_s, y0};
  if (sa.campaign && !aim_given) aim = sa.campaign->median;
  DispersionOptions o;
  o.n_samples = samples;
  detail::require(seed >= 1, "seed", static_cast<double>(seed), ">= 1");
  o.seed = static_cast<std::uint64_t>(seed);
  o.marks_m = marks_m;
  o.n_bootstrap = bootstrap;
  o.conf_level = conf_level;
  o.sobol = sobol;
  o.n_threads = threads;
  o.sim.method = parse_method(method);
  o.sim.rtol = o.sim.atol = rtol;
  PyDispersion out;
  out.model = desc + "; scatter from " + sa.source;
  {
    py::gil_scoped_release nogil;
    out.r = dispersion(model, env, aim, sa.scatter, o);
  }
  return out;
}

PyDistanceMap run_map(double V0, double y0, const std::vector<double>& theta0_deg,
                      const py::object& k, const py::object& aero, const py::object& model_json,
                      const py::object& effects, const py::object& javelin, double temperature_C,
                      double pressure_Pa, int grid, double alpha0_min_deg, double alpha0_max_deg,
                      double phidot0_min_rad_s, double phidot0_max_rad_s, int threads,
                      const std::string& method, double rtol) {
  PyDistanceMap out;
  const FlightModel model = release_model(k, model_json, aero, javelin, effects, &out.model);
  const Environment env = make_env(temperature_C, pressure_Pa);
  MapOptions o;
  o.grid = grid;
  o.alpha0_min_deg = alpha0_min_deg;
  o.alpha0_max_deg = alpha0_max_deg;
  o.phidot0_min_rad_s = phidot0_min_rad_s;
  o.phidot0_max_rad_s = phidot0_max_rad_s;
  o.n_threads = threads;
  o.sim.method = parse_method(method);
  o.sim.rtol = o.sim.atol = rtol;
  {
    py::gil_scoped_release nogil;
    out.r = distance_map(model, env, V0, y0, theta0_deg, o);
  }
  return out;
}

void bind_optimize_result(py::module_& m) {
  using W = PyOptimize;
  using R = OptimizeResult;
  py::class_<W> c(m, "OptimizeResult",
                  "The optimal release (optimize.hpp): typed fields, starts() as columns, and\n"
                  "to_dict() equal to `jav_sim optimize --json` (also readable as that dict).");
  def_result_basics(c, "'ok', or 'starts_disagree' when the extra starts found other optima");
  def_field(c, "V0_mps", &R::V0_mps, "release speed [m/s] (given)");
  def_field(c, "y0_m", &R::y0_m, "release height [m] (given)");
  def_field(c, "theta0_deg", &R::theta0_deg, "optimal flight-path angle [deg]");
  def_field(c, "alpha0_deg", &R::alpha0_deg, "optimal angle of attack [deg]");
  def_field(c, "phidot0_rad_s", &R::phidot0_rad_s, "optimal pitch rate [rad/s]");
  def_field(c, "distance_m", &R::distance_m, "distance of the optimal release [m]");
  def_field(c, "starts_agree", &R::starts_agree, "the extra starts found the same optimum");
  def_field(c, "spread_distance_m", &R::spread_distance_m,
            "max - min distance over the starts [m]");
  def_field(c, "n_evals", &R::n_evals, "flights simulated in total");
  c.def_property_readonly(
       "flight_time_s", [](const W& w) { return w.r.flight.flight_time_s; },
       "flight time of the optimal release [s]")
      .def_property_readonly(
          "apex_m", [](const W& w) { return w.r.flight.apex_m; }, "apex of that flight [m]")
      .def_property_readonly(
          "fixed", [](const W& w) { return dict_item(optimize_dict(w), "fixed"); },
          "{theta0, alpha0, phidot0: bool}: the variables held fixed")
      .def_property_readonly(
          "at_bound", [](const W& w) { return dict_item(optimize_dict(w), "at_bound"); },
          "{theta0, alpha0, phidot0: 'lower'|'upper'|'none'}")
      .def_property_readonly(
          "curvature", [](const W& w) { return dict_item(optimize_dict(w), "curvature"); },
          "distance lost around the optimum per variable (dict, as in to_dict())")
      .def(
          "starts", [](const W& w) { return optimize_starts(w.r); },
          "The searches as columns {method: list, theta0_deg, alpha0_deg [deg], phidot0_rad_s "
          "[rad/s], distance_m [m], n_evals: arrays}; the first is the main search.")
      .def(
          "to_dataframe",
          [](const W& w) {
            return to_dataframe(optimize_starts(w.r), "OptimizeResult.to_dataframe()", "starts()");
          },
          "starts() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).")
      .def("__repr__", [](const W& w) {
        return "<OptimizeResult " + std::string(to_string(w.r.status)) + " theta0 " +
               format_double(w.r.theta0_deg) + " deg, distance " + format_double(w.r.distance_m) +
               " m>";
      });
  def_dict_view(c, &optimize_dict, "The dict of `jav_sim optimize --json`.");
}

void bind_distance_map_result(py::module_& m) {
  using W = PyDistanceMap;
  py::class_<W> c(m, "DistanceMap",
                  "Landing distance on theta0 x alpha0 x phidot0 (optimize.hpp, Fig. 4): numpy\n"
                  "axes and an (nT, nA, nP) distance array; table() is `jav_sim map`'s CSV.");
  def_result_basics(c, "'ok' (a flight that fails to land raises)");
  c.def_property_readonly(
       "V0_mps", [](const W& w) { return w.r.V0_mps; }, "release speed [m/s]")
      .def_property_readonly(
          "y0_m", [](const W& w) { return w.r.y0_m; }, "release height [m]")
      .def_property_readonly(
          "theta0_deg", [](const W& w) { return to_array(w.r.theta0_deg); },
          "(nT,) flight-path angles [deg]")
      .def_property_readonly(
          "alpha0_deg", [](const W& w) { return to_array(w.r.alpha0_deg); },
          "(nA,) angles of attack [deg]")
      .def_property_readonly(
          "phidot0_rad_s", [](const W& w) { return to_array(w.r.phidot0_rad_s); },
          "(nP,) pitch rates [rad/s]")
      .def_property_readonly(
          "distance_m", [](const W& w) { return dict_item(distance_map_dict(w), "distance_m"); },
          "(nT, nA, nP) landing distances [m]")
      .def_property_readonly(
          "n_threads", [](const W& w) { return w.r.n_threads; }, "worker threads used")
      .def(
          "table", [](const W& w) { return distance_map_table(w.r); },
          "Long-form columns {theta0_deg, alpha0_deg, phidot0_rad_s, distance_m: arrays}, the\n"
          "rows of `jav_sim map --out` (theta0 slowest, phidot0 fastest).")
      .def(
          "to_dataframe",
          [](const W& w) {
            return to_dataframe(distance_map_table(w.r), "DistanceMap.to_dataframe()", "table()");
          },
          "table() as a pandas.DataFrame (pandas is optional; ImportError naming it if missing).")
      .def("__repr__", [](const W& w) {
        return "<DistanceMap " + std::to_string(w.r.theta0_deg.size()) + " x " +
               std::to_string(w.r.alpha0_deg.size()) + " x " +
               std::to_string(w.r.phidot0_rad_s.size()) + ">";
      });
  // The dict holds numpy arrays: no == on it (elementwise); compare table() or the arrays.
  def_dict_view(c, &distance_map_dict,
                "The dict distance_map() returned before: V0_mps, y0_m, the axes, distance_m "
                "(nT, nA, nP), n_threads, model.",
                /*with_eq=*/false);
}

void bind_dispersion_result(py::module_& m) {
  using W = PyDispersion;
  using R = DispersionResult;
  py::class_<W> c(m, "DispersionResult",
                  "Distance distribution and Sobol indices of a release scatter (jav_sim\n"
                  "dispersion): typed fields, numpy samples, to_dict() equal to its JSON.");
  def_result_basics(c, "'ok' (a flight that fails to land raises)");
  def_field(c, "n_samples", &R::n_samples, "draws N of the distribution");
  def_field(c, "seed", &R::seed, "seed of the Sobol shift and the bootstrap");
  def_field(c, "n_flights", &R::n_flights, "number of flights simulated");
  def_field(c, "fraction_beyond_alpha_range", &R::fraction_beyond_alpha_range,
            "share of the N flights that leave the table's alpha range");
  c.def_property_readonly(
       "aim", [](const W& w) { return dict_item(dispersion_dict(w), "aim"); },
       "the aimed release {V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m}")
      .def_property_readonly(
          "scatter", [](const W& w) { return dict_item(dispersion_dict(w), "scatter"); },
          "the scatter {sd, covariance, wind_mps, wind_sd_mps} (dict, as in to_dict())")
      .def_property_readonly(
          "distance", [](const W& w) { return dict_item(dispersion_dict(w), "distance_m"); },
          "statistics of the distance [m]: {mean, std, p05, p10, p50, p90, p95}")
      .def_property_readonly(
          "marks_m", [](const W& w) { return to_array(w.r.marks_m); }, "(M,) marks [m]")
      .def_property_readonly(
          "mark_probability", [](const W& w) { return to_array(w.r.mark_probability); },
          "(M,) P(distance > mark)")
      .def_property_readonly(
          "sobol", [](const W& w) { return dict_item(dispersion_dict(w), "sobol"); },
          "Sobol indices {first, total, first_conf, total_conf, active} keyed by input, or None")
      .def_property_readonly(
          "distance_m", [](const W& w) { return to_array(w.r.distance_m); },
          "(N,) distance of each draw [m] (f(A) of the Saltelli design)")
      .def_property_readonly(
          "time_beyond_table_s", [](const W& w) { return to_array(w.r.time_beyond_table_s); },
          "(N,) time with |alpha| beyond the measured table [s]")
      .def_property_readonly(
          "inputs",
          [](const W& w) {
            py::array_t<double> a({static_cast<py::ssize_t>(w.r.inputs.size()),
                                   static_cast<py::ssize_t>(kNumScatterInputs)});
            auto v = a.mutable_unchecked<2>();
            for (size_t i = 0; i < w.r.inputs.size(); ++i)
              for (int k = 0; k < kNumScatterInputs; ++k)
                v(static_cast<py::ssize_t>(i), k) = w.r.inputs[i][k];
            return a;
          },
          "(N, 6) draws: V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m], wind [m/s]")
      .def_property_readonly(
          "input_names",
          [](const W&) {
            std::vector<std::string> n(scatter_input_names().begin(), scatter_input_names().end());
            return n;
          },
          "names of the six inputs (the keys of the Sobol dicts)")
      .def_property_readonly(
          "active_inputs",
          [](const W& w) {
            std::vector<std::string> n;
            for (int k = 0; k < kNumScatterInputs; ++k)
              if (w.r.sobol && w.r.sobol->active[k]) n.push_back(scatter_input_names()[k]);
            return n;
          },
          "inputs with scatter, the columns of f_AB")
      .def_property_readonly(
          "f_B", [](const W& w) { return to_array(w.r.f_B); },
          "(N,) distances of the B block [m] (empty without Sobol)")
      .def_property_readonly(
          "f_AB",
          [](const W& w) {
            const auto n = static_cast<py::ssize_t>(w.r.f_B.size());
            const auto cols = static_cast<py::ssize_t>(w.r.f_AB.size());
            py::array_t<double> a({n, cols});
            auto v = a.mutable_unchecked<2>();
            for (py::ssize_t j = 0; j < cols; ++j)
              for (py::ssize_t i = 0; i < n; ++i)
                v(i, j) = w.r.f_AB[static_cast<size_t>(j)][static_cast<size_t>(i)];
            return a;
          },
          "(N, d) distances of the AB_i blocks [m], one column per active input")
      .def(
          "samples", [](const W& w) { return dispersion_samples(w.r); },
          "The N draws and their flights as columns {V0_mps, theta0_deg, alpha0_deg,\n"
          "phidot0_rad_s, y0_m, wind_mps, distance_m, time_beyond_table_s: arrays}, the CSV of\n"
          "`jav_sim dispersion --out`.")
      .def(
          "to_dataframe",
          [](const W& w) {
            return to_dataframe(dispersion_samples(w.r), "DispersionResult.to_dataframe()",
                                "samples()");
          },
          "samples() as a pandas.DataFrame (pandas is optional; ImportError naming it if "
          "missing).")
      .def("__repr__", [](const W& w) {
        return "<DispersionResult p50 " + format_double(w.r.distance.p50_m) + " m, " +
               std::to_string(w.r.n_samples) + " draws>";
      });
  def_dict_view(c, &dispersion_dict, "The dict of `jav_sim dispersion --json`.");
}

void bind_robust_result(py::module_& m) {
  using W = PyRobust;
  using R = RobustResult;
  py::class_<W> c(m, "RobustResult",
                  "Robust aim of `jav_sim optimize --robust STAT` (dispersion.hpp): typed fields\n"
                  "and to_dict() equal to its JSON. RobustOptimizeResult is the same class.");
  def_result_basics(c,
                    "'ok', or 'check_failed' when the independent check puts the nominal "
                    "aim ahead");
  c.def_property_readonly(
      "stat", [](const W& w) { return std::string(robust_stat_name(w.r.stat)); },
      "the statistic maximised: 'mean', 'p10' or 'p50'");
  def_field(c, "V0_mps", &R::V0_mps, "release speed [m/s] (given, scattered about)");
  def_field(c, "y0_m", &R::y0_m, "release height [m] (given, scattered about)");
  def_field(c, "theta0_deg", &R::theta0_deg, "robust flight-path angle [deg]");
  def_field(c, "alpha0_deg", &R::alpha0_deg, "robust angle of attack [deg]");
  def_field(c, "phidot0_rad_s", &R::phidot0_rad_s, "robust pitch rate [rad/s]");
  def_field(c, "stat_distance_m", &R::stat_distance_m, "its statistic on the common draws [m]");
  def_field(c, "nominal_stat_distance_m", &R::nominal_stat_distance_m,
            "the nominal optimum's statistic on the same draws [m]");
  def_field(c, "gain_m", &R::gain_m, "stat_distance_m - nominal_stat_distance_m [m]");
  def_field(c, "searched", &R::searched,
            "the search's best aim [theta0 deg, alpha0 deg, phidot0 rad/s]");
  def_field(c, "searched_stat_distance_m", &R::searched_stat_distance_m,
            "its statistic on the common draws [m]");
  def_field(c, "searched_gain_m", &R::searched_gain_m, "its gain over the nominal [m]");
  def_field(c, "searched_gain_se_m", &R::searched_gain_se_m,
            "standard error of that gain (paired bootstrap) [m]");
  def_field(c, "significant", &R::significant, "the searched aim was kept (gain > gain_sigmas SE)");
  def_field(c, "move", &R::move, "robust - nominal [theta0 deg, alpha0 deg, phidot0 rad/s]");
  def_field(c, "why", &R::why, "each move in words [theta0, alpha0, phidot0]");
  def_field(c, "n_samples", &R::n_samples, "common draws per candidate aim");
  def_field(c, "n_check", &R::n_check, "independent draws of the check");
  def_field(c, "seed", &R::seed, "Sobol shift of the common draws");
  def_field(c, "check_seed", &R::check_seed, "seed of the check's draws");
  def_field(c, "check_stat_distance_m", &R::check_stat_distance_m,
            "the robust aim's statistic on the check [m]");
  def_field(c, "check_nominal_stat_distance_m", &R::check_nominal_stat_distance_m,
            "the nominal aim's statistic on the check [m]");
  def_field(c, "check_searched_stat_distance_m", &R::check_searched_stat_distance_m,
            "the searched aim's statistic on the check [m]");
  def_field(c, "check_holds", &R::check_holds, "robust >= nominal on the independent sample");
  def_field(c, "n_evals", &R::n_evals, "candidate aims of the robust search");
  def_field(c, "n_flights", &R::n_flights, "flights in total (nominal search included)");
  c.def_property_readonly(
       "nominal",
       [](const W& w) {
         return PyOptimize{w.r.nominal, w.model};
       },
       "the nominal optimum (an OptimizeResult)")
      .def("__repr__", [](const W& w) {
        return std::string("<RobustResult ") + robust_stat_name(w.r.stat) + " " +
               format_double(w.r.stat_distance_m) + " m, gain " + format_double(w.r.gain_m) + " m>";
      });
  def_dict_view(c, &robust_dict, "The dict of `jav_sim optimize --robust STAT --json`.");
  m.attr("RobustOptimizeResult") = c;  // the name before the class was bound under its C++ name
}

void bind_campaign_scatter(py::module_& m) {
  using R = CampaignScatter;
  py::class_<R> c(m, "CampaignScatter",
                  "An athlete's release scatter from their campaign (dispersion.hpp): median\n"
                  "release, covariances (5, 5) in V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s,\n"
                  "y0_m units; to_dict() the dict campaign_scatter() returned before.");
  c.def_property_readonly(
       "median", [](const R& r) { return dict_item(campaign_scatter_dict(r), "median"); },
       "{V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m}: per-variable median release")
      .def_property_readonly(
          "sd", [](const R& r) { return dict_item(campaign_scatter_dict(r), "sd"); },
          "one-sigma per variable (same keys and units)")
      .def_property_readonly(
          "covariance",
          [](const R& r) { return Eigen::Matrix<double, 5, 5>(*r.scatter.covariance); },
          "(5, 5) scatter = sample - estimation covariance, made positive semidefinite")
      .def_readonly("sample_covariance", &R::sample_covariance,
                    "(5, 5) sample covariance of the estimated releases")
      .def_readonly("estimation_covariance", &R::estimation_covariance,
                    "(5, 5) mean estimation covariance of one release")
      .def_readonly("n_throws", &R::n_throws, "throws behind the estimate")
      .def_readonly("notes", &R::notes, "e.g. directions the estimation noise fully explains")
      .def("__repr__", [](const R& r) {
        return "<CampaignScatter " + std::to_string(r.n_throws) + " throws>";
      });
  def_dict_view(c, &campaign_scatter_dict,
                "{median, sd, covariance, sample_covariance, estimation_covariance, n_throws, "
                "notes}",
                /*with_eq=*/false);
}

void def_dispersion(py::module_& m) {
  m.def(
      "dispersion",
      [](double V0, double theta0_deg, double alpha0_deg, double phidot0_rad_s, double y0,
         const py::object& k, const py::object& aero, const py::object& model,
         const py::object& effects, const py::object& javelin, double temperature_C,
         double pressure_Pa, double sd_V0_mps, double sd_theta0_deg, double sd_alpha0_deg,
         double sd_phidot0_rad_s, double sd_y0_m, const py::object& cov,
         const py::object& scatter_from, double wind_mps, double wind_sd_mps, int samples,
         long seed, const std::vector<double>& marks_m, int bootstrap, double conf_level,
         bool sobol, int threads, const std::string& method, double rtol, bool aim_from_campaign) {
        const bool aim_given = !aim_from_campaign;
        return run_dispersion(V0, theta0_deg, alpha0_deg, phidot0_rad_s, y0, k, aero, model,
                              effects, javelin, temperature_C, pressure_Pa, sd_V0_mps,
                              sd_theta0_deg, sd_alpha0_deg, sd_phidot0_rad_s, sd_y0_m, cov,
                              scatter_from, wind_mps, wind_sd_mps, samples, seed, marks_m,
                              bootstrap, conf_level, sobol, threads, method, rtol, aim_given);
      },
      py::arg("V0") = 16.0, py::arg("theta0_deg") = ReleaseAim{}.theta0_deg,
      py::arg("alpha0_deg") = ReleaseAim{}.alpha0_deg,
      py::arg("phidot0_rad_s") = ReleaseAim{}.phidot0_rad_s, py::arg("y0") = 2.0, py::kw_only(),
      py::arg("k") = py::none(), py::arg("aero") = py::none(), py::arg("model") = py::none(),
      py::arg("effects") = py::none(), py::arg("javelin") = py::none(),
      py::arg("temperature_C") = 20.0, py::arg("pressure_Pa") = 101325.0,
      py::arg("sd_V0_mps") = 0.5, py::arg("sd_theta0_deg") = 2.0, py::arg("sd_alpha0_deg") = 3.0,
      py::arg("sd_phidot0_rad_s") = 1.0, py::arg("sd_y0_m") = 0.05, py::arg("cov") = py::none(),
      py::arg("scatter_from") = py::none(), py::arg("wind_mps") = 0.0, py::arg("wind_sd_mps") = 0.0,
      py::arg("samples") = 4096, py::arg("seed") = 1, py::arg("marks_m") = std::vector<double>{},
      py::arg("bootstrap") = 100, py::arg("conf_level") = 0.95, py::arg("sobol") = true,
      py::arg("threads") = 2, py::arg("method") = method_name(sweep_sim_defaults().method),
      py::arg("rtol") = sweep_sim_defaults().rtol, py::arg("aim_from_campaign") = true,
      "Distance distribution of a scattered release, as `jav_sim dispersion`: aim V0 [m/s],\n"
      "theta0_deg, alpha0_deg [deg], phidot0_rad_s [rad/s], y0 [m]; Gaussian scatter sd_* (one "
      "sigma\n"
      "in those units) or cov (5 x 5 array or CSV path, same order and units) or scatter_from (a\n"
      "campaign folder: its release spread less the estimation uncertainty; its median release is\n"
      "the aim unless aim_from_campaign=False); wind_mps, wind_sd_mps [m/s] an unknown steady "
      "wind;\n"
      "samples N draws, seed, marks_m [m], bootstrap resamples and conf_level of the Sobol\n"
      "intervals; sobol=False: the distribution only; threads (results do not depend on it);\n"
      "model options as optimize(). Returns a DispersionResult (to_dict() = the CLI JSON, numpy\n"
      "samples distance_m, inputs, f_B, f_AB).");
}

void def_optimize(py::module_& m) {
  m.def(
      "optimize", &run_optimize, py::arg("V0") = 16.0, py::arg("y0") = 2.0,
      py::arg("k") = py::none(), py::arg("aero") = py::none(), py::kw_only(),
      py::arg("model") = py::none(), py::arg("effects") = py::none(),
      py::arg("javelin") = py::none(), py::arg("temperature_C") = 20.0,
      py::arg("pressure_Pa") = 101325.0, py::arg("theta0_min_deg") = 10.0,
      py::arg("theta0_max_deg") = 70.0, py::arg("alpha0_min_deg") = -20.0,
      py::arg("alpha0_max_deg") = 20.0, py::arg("phidot0_min_rad_s") = -10.0,
      py::arg("phidot0_max_rad_s") = 10.0, py::arg("theta0_deg") = py::none(),
      py::arg("alpha0_deg") = py::none(), py::arg("phidot0_rad_s") = py::none(),
      py::arg("global_algorithm") = "direct-l", py::arg("local_algorithm") = "bobyqa",
      py::arg("global_evals") = 600, py::arg("local_evals") = 400, py::arg("starts") = 3,
      py::arg("seed") = 1, py::arg("agree_tol_m") = 0.01,
      py::arg("method") = method_name(sweep_sim_defaults().method),
      py::arg("rtol") = sweep_sim_defaults().rtol, py::arg("robust") = py::none(),
      py::arg("sd_V0_mps") = 0.5, py::arg("sd_theta0_deg") = 2.0, py::arg("sd_alpha0_deg") = 3.0,
      py::arg("sd_phidot0_rad_s") = 1.0, py::arg("sd_y0_m") = 0.05, py::arg("cov") = py::none(),
      py::arg("scatter_from") = py::none(), py::arg("wind_mps") = 0.0, py::arg("wind_sd_mps") = 0.0,
      py::arg("robust_samples") = 256, py::arg("check_samples") = 4096, py::arg("robust_seed") = 1,
      py::arg("threads") = 2,
      "Optimal release theta0 [deg], alpha0 [deg], phidot0 [rad/s] maximising the distance [m] at\n"
      "release speed V0 [m/s] and height y0 [m]: an OptimizeResult whose to_dict() is\n"
      "`jav_sim optimize --json` (typed fields, starts() columns, readable as that dict).\n\n"
      "k: quadratic pitch damping [-] (None = 0.9, or the model's own with model=); aero: None,\n"
      "AeroTable or CSV path; model: path to the JSON of `jav_sim analyze` (its selected "
      "effects);\n"
      "effects: further terms {name: [params]}; javelin; temperature_C [C], pressure_Pa [Pa];\n"
      "*_min/_max: the search box; theta0_deg / alpha0_deg / phidot0_rad_s: hold that variable\n"
      "fixed; global_algorithm 'direct-l'|'crs2'|'mlsl', local_algorithm 'bobyqa'|'sbplx',\n"
      "global_evals, local_evals: flights per stage; starts: extra CRS2 searches for the\n"
      "agreement check (seed, agree_tol_m [m]); method 'dopri5'|'adams'|'bdf' and rtol (also\n"
      "atol): the integrator of every flight, defaults as jav_sim optimize.\n"
      "Result 'status' is 'starts_disagree' when the searches found different optima.\n"
      "robust='mean'|'p10'|'p50': the aim maximising that statistic under the scatter (sd_*, cov,\n"
      "scatter_from, wind_* as dispersion()) with robust_samples common draws, checked on\n"
      "check_samples independent ones (robust_seed, threads): returns a RobustOptimizeResult "
      "whose\n"
      "to_dict() is `jav_sim optimize --robust STAT --json` (RobustResult).");
}

void def_distance_map(py::module_& m) {
  m.def("distance_map", &run_map, py::arg("V0") = 16.0, py::arg("y0") = 2.0,
        py::arg("theta0_deg") = std::vector<double>{30.0, 40.0, 50.0}, py::arg("k") = py::none(),
        py::arg("aero") = py::none(), py::kw_only(), py::arg("model") = py::none(),
        py::arg("effects") = py::none(), py::arg("javelin") = py::none(),
        py::arg("temperature_C") = 20.0, py::arg("pressure_Pa") = 101325.0, py::arg("grid") = 81,
        py::arg("alpha0_min_deg") = -20.0, py::arg("alpha0_max_deg") = 20.0,
        py::arg("phidot0_min_rad_s") = -10.0, py::arg("phidot0_max_rad_s") = 10.0,
        py::arg("threads") = 2, py::arg("method") = method_name(sweep_sim_defaults().method),
        py::arg("rtol") = sweep_sim_defaults().rtol,
        "Landing distance over a grid of alpha0 [deg] x phidot0 [rad/s] at each theta0_deg [deg]\n"
        "(Fig. 4), as `jav_sim map`: a DistanceMap with V0_mps, y0_m, theta0_deg (nT,),\n"
        "alpha0_deg (nA,), phidot0_rad_s (nP,), distance_m (nT, nA, nP) [m], n_threads, model,\n"
        "table() = the rows of `jav_sim map` (also readable as the dict it was). grid: points per\n"
        "axis; threads: worker threads; method, rtol: the integrator, defaults as jav_sim map;\n"
        "other arguments as optimize().");
}

}  // namespace

void bind_optimize(py::module_& m) {
  bind_optimize_result(m);
  bind_distance_map_result(m);
  bind_dispersion_result(m);
  bind_robust_result(m);
  bind_campaign_scatter(m);
  m.def(
      "campaign_scatter",
      [](const std::string& campaign) {
        CampaignScatter c;
        {
          py::gil_scoped_release nogil;
          c = scatter_from_estimates(load_study(campaign).releases);
        }
        return c;
      },
      py::arg("campaign"),
      "Release scatter of a campaign (its estimated releases' covariance less the mean estimation\n"
      "covariance, as --scatter-from): a CampaignScatter with median {V0_mps, theta0_deg,\n"
      "alpha0_deg, phidot0_rad_s, y0_m}, sd (same keys), covariance / sample_covariance /\n"
      "estimation_covariance (5, 5) in those units, n_throws, notes (to_dict(): the same).");
  def_dispersion(m);
  def_optimize(m);
  def_distance_map(m);
}

}  // namespace turbojav::py_bindings
