// Optimal release and distance map (optimize.hpp): the dict of `jav_sim optimize --json` and the
// grid of `jav_sim map` as numpy arrays. Both run without the GIL.
#include "common.hpp"
#include "turbojav/optimize.hpp"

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
    for (size_t i = 0; i < names.size(); ++i) desc += (i ? ", " : "") + names[i] + " = " + format_double(vals[i]);
    desc += ")";
  }
  if (description) *description = desc;
  return m;
}

py::object run_optimize(double V0, double y0, const py::object& k, const py::object& aero,
                      const py::object& model_json, const py::object& effects,
                      const py::object& javelin, double temperature_C, double pressure_Pa,
                      double theta0_min_deg, double theta0_max_deg, double alpha0_min_deg,
                      double alpha0_max_deg, double phidot0_min_rad_s, double phidot0_max_rad_s,
                      const py::object& theta0_deg, const py::object& alpha0_deg,
                      const py::object& phidot0_rad_s, const std::string& global,
                      const std::string& local, int global_evals, int local_evals, int starts,
                      long seed, double agree_tol_m, const std::string& method, double rtol) {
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
  OptimizeResult r;
  {
    py::gil_scoped_release nogil;
    r = optimize_release(model, env, V0, y0, b, f, o);
  }
  return json_loads(optimize_result_json(r, desc));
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
  m.def("optimize", &run_optimize, py::arg("V0") = 16.0, py::arg("y0") = 2.0,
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
        py::arg("rtol") = sweep_sim_defaults().rtol,
        "Optimal release theta0 [deg], alpha0 [deg], phidot0 [rad/s] maximising the distance [m] at\n"
        "release speed V0 [m/s] and height y0 [m] -- the dict of `jav_sim optimize --json`.\n\n"
        "k: quadratic pitch damping [-] (None = 0.9, or the model's own with model=); aero: None,\n"
        "AeroTable or CSV path; model: path to the JSON of `jav_sim analyze` (its selected effects);\n"
        "effects: further terms {name: [params]}; javelin; temperature_C [C], pressure_Pa [Pa];\n"
        "*_min/_max: the search box; theta0_deg / alpha0_deg / phidot0_rad_s: hold that variable\n"
        "fixed; global_algorithm 'direct-l'|'crs2'|'mlsl', local_algorithm 'bobyqa'|'sbplx',\n"
        "global_evals, local_evals: flights per stage; starts: extra CRS2 searches for the\n"
        "agreement check (seed, agree_tol_m [m]); method 'dopri5'|'adams'|'bdf' and rtol (also\n"
        "atol): the integrator of every flight, defaults as jav_sim optimize.\n"
        "Result 'status' is 'starts_disagree' when the searches found different optima.");
  m.def("distance_map", &run_map, py::arg("V0") = 16.0, py::arg("y0") = 2.0,
        py::arg("theta0_deg") = std::vector<double>{30.0, 40.0, 50.0}, py::arg("k") = py::none(),
        py::arg("aero") = py::none(), py::kw_only(), py::arg("model") = py::none(),
        py::arg("effects") = py::none(), py::arg("javelin") = py::none(),
        py::arg("temperature_C") = 20.0, py::arg("pressure_Pa") = 101325.0, py::arg("grid") = 81,
        py::arg("alpha0_min_deg") = -20.0, py::arg("alpha0_max_deg") = 20.0,
        py::arg("phidot0_min_rad_s") = -10.0, py::arg("phidot0_max_rad_s") = 10.0,
        py::arg("threads") = 2,
        py::arg("method") = method_name(sweep_sim_defaults().method),
        py::arg("rtol") = sweep_sim_defaults().rtol,
        "Landing distance over a grid of alpha0 [deg] x phidot0 [rad/s] at each theta0_deg [deg]\n"
        "(Fig. 4), as `jav_sim map`: dict with V0_mps, y0_m, theta0_deg (nT,), alpha0_deg (nA,),\n"
        "phidot0_rad_s (nP,), distance_m (nT, nA, nP) [m], n_threads, model. grid: points per\n"
        "axis; threads: worker threads; method, rtol: the integrator, defaults as jav_sim map;\n"
        "other arguments as optimize().");
}

}  // namespace turbojav::py_bindings
