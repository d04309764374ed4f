// simulate(): one flight with the CLI's defaults, returned as numpy arrays; simulate_batch():
// many releases' distances on all cores, GIL released, one Simulator (CVODE workspace) per thread.
#include <algorithm>
#include <cmath>
#include <exception>

#include "common.hpp"
#include "turbojav/parallel.hpp"

namespace turbojav::py_bindings {

namespace {

/// Integration options shared by simulate() and simulate_batch(); defaults are the CLI's.
SimOptions make_options(double rtol, double atol, const std::string& method,
                        const std::string& ground, double t_max_s, long max_steps) {
  SimOptions o;
  o.rtol = rtol;
  o.atol = atol;
  o.method = parse_method(method);
  o.ground = parse_ground(ground);
  o.t_max_s = t_max_s;
  o.max_steps = max_steps;
  return o;
}

/// Column c of the samples, angles converted to degrees as in the CLI's trajectory CSV.
py::array_t<double> column(const SimResult& r, int c) {
  const auto n = static_cast<py::ssize_t>(r.samples.rows());
  py::array_t<double> a(n);
  double* p = a.mutable_data();
  const bool angle = c == kColPhi || c == kColAlpha;
  for (py::ssize_t i = 0; i < n; ++i) p[i] = angle ? rad_to_deg(r.samples(i, c)) : r.samples(i, c);
  return a;
}

/// The CLI's `simulate --json` object: the library's sim_result_json(), parsed (a distance of a
/// flight that did not land is NaN in C++ and null in JSON, so None here).
py::dict summary(const SimResult& r) { return json_loads(sim_result_json(r)); }

SimResult run_simulate(double V0, double theta0_deg, double alpha0_deg, double phidot0, double y0,
                       double k, const py::object& aero, const py::object& rate_hz,
                       const py::object& sample_times_s, const py::object& javelin,
                       double temperature_C, double pressure_Pa, const py::object& effects,
                       double rtol, double atol, const std::string& method,
                       const std::string& ground, double t_max_s, long max_steps,
                       bool continue_past_ground) {
  // Argument conversion needs the GIL; the integration itself runs without it.
  const FlightModel model = make_model(k, aero, javelin, effects);
  const Environment env = make_env(temperature_C, pressure_Pa);
  const Release rel = Release::from_degrees(V0, theta0_deg, alpha0_deg, phidot0, y0);
  SimOptions o = make_options(rtol, atol, method, ground, t_max_s, max_steps);
  o.rate_hz = rate_hz.is_none() ? 100.0 : rate_hz.cast<double>();
  if (!sample_times_s.is_none()) o.sample_times_s = sample_times_s.cast<std::vector<double>>();
  o.continue_past_ground = continue_past_ground;
  SimResult r;
  {
    py::gil_scoped_release nogil;
    r = simulate(model, env, rel, o);
  }
  if (r.status != SimStatus::kLanded) {
    const std::string msg = "simulate: " + r.message + " (distance_m is NaN, status 'time_limit')";
    if (PyErr_WarnEx(PyExc_RuntimeWarning, msg.c_str(), 1) < 0) throw py::error_already_set();
  }
  return r;
}

py::array_t<double> run_batch(
    py::array_t<double, py::array::c_style | py::array::forcecast> releases, double k,
    const py::object& aero, int threads, const py::object& javelin, double temperature_C,
    double pressure_Pa, const py::object& effects, double rtol, double atol,
    const std::string& method, const std::string& ground, double t_max_s, long max_steps) {
  if (releases.ndim() != 2 || releases.shape(1) != 5)
    throw InvalidInput("releases shape = (" + [&] {
      std::string s;
      for (py::ssize_t d = 0; d < releases.ndim(); ++d)
        s += (d ? ", " : "") + std::to_string(releases.shape(d));
      return s;
    }() + "), need (N, 5) rows (V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m])");
  detail::require(threads >= 0, "threads", threads, ">= 0 (0 = all cores)");
  const FlightModel model = make_model(k, aero, javelin, effects);
  const Environment env = make_env(temperature_C, pressure_Pa);
  SimOptions o = make_options(rtol, atol, method, ground, t_max_s, max_steps);
  o.rate_hz = 0.0;  // distances only: no trajectory samples
  o.validate();
  const size_t n = static_cast<size_t>(releases.shape(0));
  std::vector<Release> rel(n);
  auto rv = releases.unchecked<2>();
  for (size_t i = 0; i < n; ++i)
    rel[i] = Release::from_degrees(rv(i, 0), rv(i, 1), rv(i, 2), rv(i, 3), rv(i, 4));

  std::vector<double> dist(n, 0.0);
  std::vector<std::exception_ptr> err(n);
  std::vector<std::string> not_landed(n);
  const int nw = std::max(1, std::min(resolve_threads(threads), static_cast<int>(n)));
  {
    py::gil_scoped_release nogil;
    std::vector<Simulator> sims(static_cast<size_t>(nw));  // one CVODE workspace per worker
    parallel_for(static_cast<int>(n), nw, [&](int w, int i) {
      try {
        const SimResult r = sims[static_cast<size_t>(w)].run(model, env, rel[i], o);
        if (r.status != SimStatus::kLanded) not_landed[i] = r.message;
        dist[i] = r.distance_m;
      } catch (...) {
        err[i] = std::current_exception();
      }
    });
  }
  // Report the first failing row, keeping the exception type and message.
  for (size_t i = 0; i < n; ++i) {
    const std::string where = "releases[" + std::to_string(i) + "]: ";
    if (err[i]) {
      try {
        std::rethrow_exception(err[i]);
      } catch (const InvalidInput& e) {
        throw InvalidInput(where + e.what());
      } catch (const SolverError& e) {
        throw SolverError(where + e.what(), e.flag(), e.t_s());
      } catch (const DataError& e) {
        throw;
      }
    }
    if (!not_landed[i].empty())
      throw SolverError(where + not_landed[i] + " (no landing distance)", 0, o.t_max_s);
  }
  return to_array(dist);
}

/// All samples as an (N, 8) array, angles in degrees (the columns of sample_column_names()).
py::array_t<double> samples_deg(const SimResult& r) {
  const auto n = static_cast<py::ssize_t>(r.samples.rows());
  py::array_t<double> a({n, static_cast<py::ssize_t>(kNumCols)});
  auto w = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i)
    for (int c = 0; c < kNumCols; ++c)
      w(i, c) = (c == kColPhi || c == kColAlpha) ? rad_to_deg(r.samples(i, c)) : r.samples(i, c);
  return a;
}

void bind_sim_result(py::module_& m) {
  py::class_<SimResult>(
      m, "SimResult",
      "One simulated flight: summary fields and trajectory arrays (float64, 1-D, one\n"
      "value per sample; angles in degrees as in the CLI's trajectory CSV).")
      .def_property_readonly(
          "status", [](const SimResult& r) { return to_string(r.status); },
          "'landed' or 'time_limit' (still airborne at t_max_s).")
      .def_readonly("message", &SimResult::message, "Solver/status message.")
      .def_readonly("distance_m", &SimResult::distance_m,
                    "Horizontal distance from release to ground contact [m] (NaN if not landed).")
      .def_readonly("flight_time_s", &SimResult::flight_time_s, "Time of ground contact [s].")
      .def_readonly("apex_m", &SimResult::apex_m, "Highest height of the centre of mass [m].")
      .def_property_readonly(
          "alpha_min_deg", [](const SimResult& r) { return rad_to_deg(r.alpha_min_rad); },
          "Smallest angle of attack over the integrator steps [deg].")
      .def_property_readonly(
          "alpha_max_deg", [](const SimResult& r) { return rad_to_deg(r.alpha_max_rad); },
          "Largest angle of attack over the integrator steps [deg].")
      .def_readonly("phidot_min_rad_s", &SimResult::phidot_min_rad_s,
                    "Smallest pitch rate [rad/s].")
      .def_readonly("phidot_max_rad_s", &SimResult::phidot_max_rad_s, "Largest pitch rate [rad/s].")
      .def_readonly("time_beyond_table_s", &SimResult::time_beyond_table_s,
                    "Time with |alpha| beyond the measured table range [s].")
      .def_readonly("n_steps", &SimResult::n_steps, "CVODE steps taken.")
      .def_readonly("n_rhs", &SimResult::n_rhs, "Right-hand-side evaluations.")
      .def_property_readonly(
          "t_s", [](const SimResult& r) { return column(r, kColT); }, "Sample times [s].")
      .def_property_readonly(
          "x_m", [](const SimResult& r) { return column(r, kColX); }, "Downrange CoM position [m].")
      .def_property_readonly(
          "y_m", [](const SimResult& r) { return column(r, kColY); },
          "CoM height above ground [m].")
      .def_property_readonly(
          "vx_mps", [](const SimResult& r) { return column(r, kColVx); },
          "Horizontal velocity [m/s].")
      .def_property_readonly(
          "vy_mps", [](const SimResult& r) { return column(r, kColVy); },
          "Vertical velocity [m/s].")
      .def_property_readonly(
          "phi_deg", [](const SimResult& r) { return column(r, kColPhi); },
          "Attitude of the body axis above horizontal [deg].")
      .def_property_readonly(
          "phidot_rad_s", [](const SimResult& r) { return column(r, kColPhidot); },
          "Pitch rate, positive nose-up [rad/s].")
      .def_property_readonly(
          "alpha_deg", [](const SimResult& r) { return column(r, kColAlpha); },
          "Angle of attack phi - theta, wrapped to (-180, 180] [deg].")
      .def_property_readonly(
          "samples", &samples_deg,
          "All samples as an (N, 8) float64 array, columns as in `columns` (angles in degrees).")
      .def_property_readonly_static(
          "columns", [](const py::object&) { return sample_column_names(); },
          "Column names of `samples`: t_s, x_m, y_m, vx_mps, vy_mps, phi_deg, phidot_rad_s, "
          "alpha_deg.")
      .def("to_dict", &summary,
           "Summary dict equal to `jav_sim simulate --json` (SI units, degrees; the distance of a\n"
           "flight that did not land is None, as JSON's null).")
      .def("summary", &summary, "The same as to_dict() (the older name).")
      .def("brief_report", &SimResult::brief_report, "One-paragraph readable summary.")
      .def("__repr__", [](const SimResult& r) { return "SimResult(" + r.brief_report() + ")"; });
}

}  // namespace

void bind_simulate(py::module_& m) {
  bind_sim_result(m);
  m.def(
      "simulate", &run_simulate, py::arg("V0"), py::arg("theta0_deg"), py::arg("alpha0_deg"),
      py::arg("phidot0"), py::arg("y0"), py::arg("k") = 0.9, py::arg("aero") = py::none(),
      py::arg("rate_hz") = py::none(), py::kw_only(), py::arg("sample_times_s") = py::none(),
      py::arg("javelin") = py::none(), py::arg("temperature_C") = 20.0,
      py::arg("pressure_Pa") = 101325.0, py::arg("effects") = py::none(), py::arg("rtol") = 1e-9,
      py::arg("atol") = 1e-9, py::arg("method") = "adams", py::arg("ground") = "com",
      py::arg("t_max_s") = 60.0, py::arg("max_steps") = 200000,
      py::arg("continue_past_ground") = false,
      "Simulate one flight; the same model and defaults as `jav_sim simulate`.\n\n"
      "V0 release speed [m/s]; theta0_deg flight-path angle above horizontal [deg];\n"
      "alpha0_deg angle of attack phi0 - theta0 [deg]; phidot0 pitch rate, nose-up positive\n"
      "[rad/s]; y0 release height of the CoM [m]; k quadratic pitch damping of eq. (6) [-]\n"
      "(0 = simulation A, 0.9 = simulation B); aero None (default table), AeroTable or CSV path;\n"
      "rate_hz trajectory sample rate [Hz] (None = 100 Hz as the CLI's --out, 0 = landing\n"
      "sample only); sample_times_s explicit sample times [s] (win over rate_hz); javelin\n"
      "None, Javelin or JSON path; temperature_C [C], pressure_Pa [Pa] air; effects extra\n"
      "terms {name: [params]}; rtol, atol tolerances; method 'adams'|'bdf' (CVODE) or 'dopri5'; "
      "ground\n"
      "'com'|'tip' (what ends the flight at y = 0); t_max_s [s], max_steps limits.\n"
      "Returns SimResult (a RuntimeWarning if not landed). Raises ValueError, DataError,\n"
      "SolverError. Releases the GIL while integrating.");

  m.def("simulate_batch", &run_batch, py::arg("releases"), py::arg("k") = 0.9,
        py::arg("aero") = py::none(), py::arg("threads") = 0, py::kw_only(),
        py::arg("javelin") = py::none(), py::arg("temperature_C") = 20.0,
        py::arg("pressure_Pa") = 101325.0, py::arg("effects") = py::none(), py::arg("rtol") = 1e-9,
        py::arg("atol") = 1e-9, py::arg("method") = "adams", py::arg("ground") = "com",
        py::arg("t_max_s") = 60.0, py::arg("max_steps") = 200000,
        "Landing distances [m] of many releases, in parallel, the GIL released.\n\n"
        "releases: (N, 5) array of rows (V0 [m/s], theta0_deg [deg], alpha0_deg [deg],\n"
        "phidot0 [rad/s], y0 [m]); k, aero, javelin, air, effects and tolerances as simulate();\n"
        "threads: worker threads (0 = all cores), one CVODE workspace each.\n"
        "Returns an (N,) float64 array equal to simulate(...).distance_m row by row. Raises\n"
        "ValueError / SolverError naming the first failing row (releases[i]), also when a\n"
        "flight does not land within t_max_s.");
}

}  // namespace turbojav::py_bindings
