// Optimal release and distance map (optimize.hpp): the dict of `jav_sim optimize --json` and the
// grid of `jav_sim map` as numpy arrays; the release scatter (dispersion.hpp): typed
// DispersionResult / RobustOptimizeResult whose to_dict() is the CLI's JSON. All run without the GIL.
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
  m.effects.clear();
  if (!model_json.is_none()) {
    std::string mp;
    if (!as_path(model_json, mp))
      throw InvalidInput("model = " + py::repr(model_json).cast<std::string>() +
                         ", need a path to the JSON of jav_sim analyze");
    m.effects = read_model_effects_json(mp);
    desc += ", effects of " + mp;
    if (!k.is_none()) {
      const double kk = k.cast<double>();
      detail::require(std::isfinite(kk) && kk >= 0.0, "k", kk, "k >= 0");
      EffectList kept;
      for (auto& e : m.effects)
        if (e->name() != PitchDampingQuadratic::kName) kept.push_back(e);
      m.effects = kept;
      if (kk != 0.0) m.effects.push_back(make_effect(PitchDampingQuadratic::kName, {kk}));
    }
  } else {
    const double kk = k.is_none() ? 0.9 : k.cast<double>();
    detail::require(std::isfinite(kk) && kk >= 0.0, "k", kk, "k >= 0 (0 = simulation A)");
    if (kk != 0.0) m.effects.push_back(make_effect(PitchDampingQuadratic::kName, {kk}));
  }
  for (auto& e : extra) m.effects.push_back(e);
  desc += ", effects:";
  if (m.effects.empty()) desc += " none (simulation A)";
  for (auto& e : m.effects) {
    desc += " " + e->name() + "(";
    auto names = e->param_names();
    auto vals = e->params();
    for (size_t i = 0; i < names.size(); ++i)
      desc += (i ? ", " : "") + names[i] + " = " + format_double(vals[i]);
    desc += ")";
  }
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
struct PyDispersion {
  DispersionResult r;
  std::string model;
};
struct PyRobust {
  RobustResult r;
  std::string model;
};

py::dict campaign_scatter_dict(const CampaignScatter& c) {
  py::dict d;
  const auto a = c.median.as_array();
  const char* key[5] = {"V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m"};
  py::dict med, sd;
  for (int k = 0; k < 5; ++k) {
    med[key[k]] = a[k];
    sd[key[k]] = c.scatter.sd[k];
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
  OptimizeResult r;
  {
    py::gil_scoped_release nogil;
    r = optimize_release(model, env, V0, y0, b, f, o);
  }
  return json_loads(optimize_result_json(r, desc));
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

py::dict run_map(double V0, double y0, const std::vector<double>& theta0_deg, const py::object& k,
                 const py::object& aero, const py::object& model_json, const py::object& effects,
                 const py::object& javelin, double temperature_C, double pressure_Pa, int grid,
                 double alpha0_min_deg, double alpha0_max_deg, double phidot0_min_rad_s,
                 double phidot0_max_rad_s, int threads, const std::string& method, double rtol) {
  std::string desc;
  const FlightModel model = release_model(k, model_json, aero, javelin, effects, &desc);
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
  DistanceMap dm;
  {
    py::gil_scoped_release nogil;
    dm = distance_map(model, env, V0, y0, theta0_deg, o);
  }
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
  out["model"] = desc;
  return out;
}

}  // namespace

void bind_optimize(py::module_& m) {
  py::class_<PyDispersion>(m, "DispersionResult",
                           "Distance distribution and Sobol indices of a release scatter "
                           "(jav_sim dispersion). to_dict() is the CLI's JSON.")
      .def(
          "to_dict",
          [](const PyDispersion& d) { return json_loads(dispersion_result_json(d.r, d.model)); },
          "The dict of `jav_sim dispersion --json`.")
      .def_property_readonly(
          "distance_m", [](const PyDispersion& d) { return to_array(d.r.distance_m); },
          "(N,) distance of each draw [m] (f(A) of the Saltelli design)")
      .def_property_readonly(
          "time_beyond_table_s",
          [](const PyDispersion& d) { return to_array(d.r.time_beyond_table_s); },
          "(N,) time with |alpha| beyond the measured table [s]")
      .def_property_readonly(
          "inputs",
          [](const PyDispersion& d) {
            py::array_t<double> a({static_cast<py::ssize_t>(d.r.inputs.size()),
                                   static_cast<py::ssize_t>(kNumScatterInputs)});
            auto v = a.mutable_unchecked<2>();
            for (size_t i = 0; i < d.r.inputs.size(); ++i)
              for (int k = 0; k < kNumScatterInputs; ++k)
                v(static_cast<py::ssize_t>(i), k) = d.r.inputs[i][k];
            return a;
          },
          "(N, 6) draws: V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m], wind [m/s]")
      .def_property_readonly(
          "input_names",
          [](const PyDispersion&) {
            std::vector<std::string> n(scatter_input_names().begin(), scatter_input_names().end());
            return n;
          },
          "names of the six inputs (the keys of the Sobol dicts)")
      .def_property_readonly(
          "active_inputs",
          [](const PyDispersion& d) {
            std::vector<std::string> n;
            for (int k = 0; k < kNumScatterInputs; ++k)
              if (d.r.sobol && d.r.sobol->active[k]) n.push_back(scatter_input_names()[k]);
            return n;
          },
          "inputs with scatter, the columns of f_AB")
      .def_property_readonly(
          "f_B", [](const PyDispersion& d) { return to_array(d.r.f_B); },
          "(N,) distances of the B block [m] (empty without Sobol)")
      .def_property_readonly(
          "f_AB",
          [](const PyDispersion& d) {
            const auto n = static_cast<py::ssize_t>(d.r.f_B.size());
            const auto c = static_cast<py::ssize_t>(d.r.f_AB.size());
            py::array_t<double> a({n, c});
            auto v = a.mutable_unchecked<2>();
            for (py::ssize_t j = 0; j < c; ++j)
              for (py::ssize_t i = 0; i < n; ++i)
                v(i, j) = d.r.f_AB[static_cast<size_t>(j)][static_cast<size_t>(i)];
            return a;
          },
          "(N, d) distances of the AB_i blocks [m], one column per active input")
      .def_property_readonly(
          "n_flights", [](const PyDispersion& d) { return d.r.n_flights; },
          "number of flights simulated")
      .def("brief_report", [](const PyDispersion& d) { return d.r.brief_report(); })
      .def("__repr__", [](const PyDispersion& d) {
        return "<DispersionResult p50 " + format_double(d.r.distance.p50_m) + " m, " +
               std::to_string(d.r.n_samples) + " draws>";
      });
  py::class_<PyRobust>(
      m, "RobustOptimizeResult",
      "Robust aim of `jav_sim optimize --robust STAT`. to_dict() is the CLI's JSON.")
      .def(
          "to_dict", [](const PyRobust& d) { return json_loads(robust_result_json(d.r, d.model)); },
          "The dict of `jav_sim optimize --robust STAT --json`.")
      .def("brief_report", [](const PyRobust& d) { return d.r.brief_report(); })
      .def("__repr__", [](const PyRobust& d) {
        return std::string("<RobustOptimizeResult ") + robust_stat_name(d.r.stat) + " " +
               format_double(d.r.stat_distance_m) + " m, gain " + format_double(d.r.gain_m) + " m>";
      });
  m.def(
      "campaign_scatter",
      [](const std::string& campaign) {
        CampaignScatter c;
        {
          py::gil_scoped_release nogil;
          c = scatter_from_estimates(load_study(campaign).releases);
        }
        return campaign_scatter_dict(c);
      },
      py::arg("campaign"),
      "Release scatter of a campaign (its estimated releases' covariance less the mean estimation\n"
      "covariance, as --scatter-from): dict with median {V0_mps, theta0_deg, alpha0_deg,\n"
      "phidot0_rad_s, y0_m}, sd (same keys), covariance / sample_covariance /\n"
      "estimation_covariance (5, 5) in those units, n_throws, notes.");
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
      "release speed V0 [m/s] and height y0 [m] -- the dict of `jav_sim optimize --json`.\n\n"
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
      "to_dict() is `jav_sim optimize --robust STAT --json`; without robust, the dict as before.");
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
        "(Fig. 4), as `jav_sim map`: dict with V0_mps, y0_m, theta0_deg (nT,), alpha0_deg (nA,),\n"
        "phidot0_rad_s (nP,), distance_m (nT, nA, nP) [m], n_threads, model. grid: points per\n"
        "axis; threads: worker threads; method, rtol: the integrator, defaults as jav_sim map;\n"
        "other arguments as optimize().");
}

}  // namespace turbojav::py_bindings
