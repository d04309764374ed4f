// Catch2 micro-benchmarks of the engine (run: turbojav_bench "[!benchmark]"). The README
// table comes from turbojav_bench_table (benchmarks/run.sh); these are for quick looks.
#define CATCH_CONFIG_MAIN
#include <sstream>

#include "catch.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;

namespace {
FlightModel fig3_model() {
  FlightModel m;
  m.aero = read_aero_csv(std::string(TURBOJAV_TEST_DATA_DIR) + "/aero_coefficients.csv");
  m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  return m;
}
}  // namespace

TEST_CASE("one Fig. 3 trajectory with landing root", "[!benchmark]") {
  const FlightModel m = fig3_model();
  const Environment env;
  const Release rel = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  Simulator sim;
  for (Method meth : {Method::kAdams, Method::kDopri5})
    for (double tol : {1e-6, 1e-8, 1e-10}) {
      SimOptions o;
      o.rtol = o.atol = tol;
      o.method = meth;
      std::ostringstream name_os;
      name_os << (meth == Method::kDopri5 ? "dopri5" : "cvode adams") << " rtol " << tol;
      const std::string name = name_os.str();
      BENCHMARK(name.c_str()) { return sim.run(m, env, rel, o).distance_m; };
    }
}

TEST_CASE("one RHS evaluation", "[!benchmark]") {
  const FlightModel m = fig3_model();
  const Environment env;
  const State s = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21).initial_state();
  BENCHMARK("state_derivative") { return state_derivative(m, env, 0.0, s); };
}
