// Optimal release: vacuum closed form, local maximum on a fine stencil, bounds and fixed
// variables, bad bounds, distance map (threads agree), model JSON.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "catch.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/optimize.hpp"

using namespace turbojav;

namespace {

// Vacuum range from height h: R = V cos(t) / g (V sin(t) + sqrt(V^2 sin^2(t) + 2 g h)),
// maximal at tan(t*) = V / sqrt(V^2 + 2 g h).
double vacuum_range(double V, double h, double t, double g) {
  return V * std::cos(t) / g *
         (V * std::sin(t) + std::sqrt(V * V * std::sin(t) * std::sin(t) + 2 * g * h));
}
double vacuum_optimum_rad(double V, double h, double g) {
  return std::atan(V / std::sqrt(V * V + 2 * g * h));
}

// Small budgets keep the tests at about a second each.
OptimizeOptions quick() {
  OptimizeOptions o;
  o.global_max_evals = 300;
  o.local_max_evals = 400;
  o.n_starts = 1;
  return o;
}

FlightModel nominal() {
  FlightModel m;
  m.aero = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  return m;
}

}  // namespace

TEST_CASE("aerodynamics off: optimum is the closed-form vacuum angle of a raised release",
          "[unit]") {
  // The local polish stops at steps of 1e-7 of the 60 deg bound width (6e-6 deg); the distance
  // is smooth in theta0 to far below the 1e-9 m the maximum needs, so 1e-3 deg leaves margin.
  constexpr double kAngleTol_deg = 1e-3;
  constexpr double kRangeTol_m = 1e-5;
  FlightModel m;
  m.aero_off = true;
  const Environment env;
  for (auto [V, h] : {std::pair{16.0, 2.0}, std::pair{10.0, 10.0}}) {
    const OptimizeResult r =
        optimize_release(m, env, V, h, ReleaseBounds{}, FixedRelease{}, quick());
    const double t_star = vacuum_optimum_rad(V, h, env.g_mps2);
    INFO("V0 " << V << " y0 " << h << ": theta0 " << r.theta0_deg << " vs " << rad_to_deg(t_star));
    REQUIRE_THAT(r.theta0_deg, WithinAbs(rad_to_deg(t_star), kAngleTol_deg));
    REQUIRE_THAT(r.distance_m, WithinAbs(vacuum_range(V, h, t_star, env.g_mps2), kRangeTol_m));
    // Nothing depends on alpha0 or phidot0 in vacuum.
    REQUIRE_THAT(r.curvature.loss_m[1], WithinAbs(0.0, 1e-9));
    REQUIRE_THAT(r.curvature.loss_m[2], WithinAbs(0.0, 1e-9));
    REQUIRE(r.starts_agree);
  }
}

TEST_CASE("optimum with aerodynamics is a local maximum on a fine stencil", "[unit]") {
  // Stencil steps well below the curvature scales (loss ~1e-3..1e-2 m per deg or 0.1 rad/s);
  // no neighbour may beat the optimum by more than the integration noise.
  constexpr double kNoise_m = 1e-6;
  const std::array<double, 3> h = {0.05, 0.05, 0.005};
  const FlightModel m = nominal();
  const Environment env;
  const OptimizeResult r =
      optimize_release(m, env, 16.0, 2.0, ReleaseBounds{}, FixedRelease{}, quick());
  REQUIRE(r.starts_agree);
  for (int k = 0; k < 3; ++k) {
    REQUIRE_FALSE(r.at_lower[k]);
    REQUIRE_FALSE(r.at_upper[k]);
  }
  Simulator sim;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double d =
            release_distance(sim, m, env, 16.0, 2.0, r.theta0_deg + a * h[0],
                             r.alpha0_deg + b * h[1], r.phidot0_rad_s + c * h[2], quick().sim);
        INFO("neighbour " << a << "," << b << "," << c << ": " << d << " vs " << r.distance_m);
        REQUIRE(d <= r.distance_m + kNoise_m);
      }
  // The reported optimum is the flight it describes.
  REQUIRE_THAT(r.flight.distance_m, WithinAbs(r.distance_m, 1e-9));
  // Curvature report: losses positive at a maximum; consistent with the second derivative.
  for (int k = 0; k < 3; ++k) {
    REQUIRE(r.curvature.loss_m[k] > 0.0);
    REQUIRE_THAT(r.curvature.loss_m[k], WithinRel(-0.5 * r.curvature.d2_distance[k] *
                                                      r.curvature.step[k] * r.curvature.step[k],
                                                  1e-9));
  }
}

TEST_CASE("bounds and fixed variables are honoured", "[unit]") {
  const FlightModel m = nominal();
  const Environment env;
  ReleaseBounds b;
  b.theta0_min_deg = 20.0;
  b.theta0_max_deg = 30.0;  // the free optimum (~42 deg) lies above: the result sits on the bound
  b.alpha0_min_deg = 2.0;
  b.alpha0_max_deg = 8.0;  // above the free optimum (~-0.5 deg)
  const OptimizeResult r = optimize_release(m, env, 16.0, 2.0, b, FixedRelease{}, quick());
  REQUIRE(r.theta0_deg >= b.theta0_min_deg);
  REQUIRE(r.theta0_deg <= b.theta0_max_deg);
  REQUIRE(r.alpha0_deg >= b.alpha0_min_deg);
  REQUIRE(r.alpha0_deg <= b.alpha0_max_deg);
  REQUIRE(r.phidot0_rad_s >= b.phidot0_min_rad_s);
  REQUIRE(r.phidot0_rad_s <= b.phidot0_max_rad_s);
  REQUIRE(r.at_upper[0]);
  REQUIRE(r.at_lower[1]);

  FixedRelease f;
  f.theta0_deg = 35.0;
  f.phidot0_rad_s = -1.0;
  const OptimizeResult rf = optimize_release(m, env, 16.0, 2.0, ReleaseBounds{}, f, quick());
  REQUIRE(rf.theta0_deg == 35.0);
  REQUIRE(rf.phidot0_rad_s == -1.0);
  REQUIRE(rf.fixed[0]);
  REQUIRE_FALSE(rf.fixed[1]);
  REQUIRE(rf.fixed[2]);
  // One free variable: the best alpha0 beats its neighbours (flights integrated as the search does).
  Simulator sim;
  const SimOptions so = quick().sim;
  for (double da : {-0.05, 0.05})
    REQUIRE(release_distance(sim, m, env, 16.0, 2.0, 35.0, rf.alpha0_deg + da, -1.0, so) <=
            rf.distance_m + 1e-6);
  // All fixed: just the flight.
  f.alpha0_deg = 0.0;
  const OptimizeResult ra = optimize_release(m, env, 16.0, 2.0, ReleaseBounds{}, f, quick());
  REQUIRE_THAT(ra.distance_m,
               WithinAbs(release_distance(sim, m, env, 16.0, 2.0, 35.0, 0.0, -1.0, so), 1e-12));
}

TEST_CASE("inverted or infeasible bounds and fixed values give a clear error", "[unit]") {
  const FlightModel m = nominal();
  const Environment env;
  ReleaseBounds b;
  b.alpha0_min_deg = 10.0;
  b.alpha0_max_deg = -10.0;
  REQUIRE_THROWS_AS(optimize_release(m, env, 16.0, 2.0, b), InvalidInput);
  REQUIRE_THROWS_WITH(optimize_release(m, env, 16.0, 2.0, b),
                      Catch::Contains("alpha0_deg lower bound") && Catch::Contains("inverted"));
  ReleaseBounds e;
  e.theta0_min_deg = e.theta0_max_deg = 40.0;
  REQUIRE_THROWS_WITH(optimize_release(m, env, 16.0, 2.0, e),
                      Catch::Contains("theta0_deg lower bound"));
  ReleaseBounds far;
  far.theta0_max_deg = 95.0;
  REQUIRE_THROWS_WITH(optimize_release(m, env, 16.0, 2.0, far), Catch::Contains("89.9"));
  ReleaseBounds nan;
  nan.phidot0_max_rad_s = std::nan("");
  REQUIRE_THROWS_AS(optimize_release(m, env, 16.0, 2.0, nan), InvalidInput);
  FixedRelease f;
  f.theta0_deg = 90.0;
  REQUIRE_THROWS_WITH(optimize_release(m, env, 16.0, 2.0, ReleaseBounds{}, f),
                      Catch::Contains("FixedRelease::theta0_deg"));
  // Bounds of a fixed variable do not apply (it is held, not searched).
  FixedRelease g;
  g.alpha0_deg = 0.0;
  OptimizeOptions o = quick();
  o.n_starts = 0;
  REQUIRE_NOTHROW(optimize_release(m, env, 16.0, 2.0, b, g, o));
  REQUIRE_THROWS_AS(optimize_release(m, env, -1.0, 2.0), InvalidInput);
  REQUIRE_THROWS_AS(optimize_release(m, env, 16.0, 0.0), InvalidInput);
}

TEST_CASE("distance map: threads agree with one thread and with single flights", "[unit]") {
  const FlightModel m = nominal();
  const Environment env;
  MapOptions o;
  o.grid = 7;
  o.n_threads = 2;
  const DistanceMap two = distance_map(m, env, 16.0, 2.0, {35.0, 45.0}, o);
  o.n_threads = 1;
  const DistanceMap one = distance_map(m, env, 16.0, 2.0, {35.0, 45.0}, o);
  REQUIRE(two.n_threads == 2);
  REQUIRE(two.distance_m.size() == 2u * 7u * 7u);
  for (size_t i = 0; i < two.distance_m.size(); ++i)
    REQUIRE(two.distance_m[i] == one.distance_m[i]);
  REQUIRE(two.alpha0_deg.front() == -20.0);
  REQUIRE(two.alpha0_deg.back() == 20.0);
  REQUIRE(two.phidot0_rad_s.back() == 10.0);
  Simulator sim;
  REQUIRE(two.at(1, 2, 5) == release_distance(sim, m, env, 16.0, 2.0, 45.0, two.alpha0_deg[2],
                                              two.phidot0_rad_s[5], o.sim));
  const std::string csv = distance_map_csv(two);
  REQUIRE(std::count(csv.begin(), csv.end(), '\n') == 1 + 2 * 49);
  MapOptions bad;
  bad.grid = 1;
  REQUIRE_THROWS_AS(distance_map(m, env, 16.0, 2.0, {40.0}, bad), InvalidInput);
  REQUIRE_THROWS_AS(distance_map(m, env, 16.0, 2.0, {}, MapOptions{}), InvalidInput);
}

TEST_CASE("sweep integrator default: map distances within 5e-5 m of a 1e-12 CVODE reference",
          "[unit]") {
  // The default (Dopri5, 1e-9) was chosen by its measured worst case over the full Fig. 4 maps
  // at V0 12/16/20 m/s: 2.2e-5 m (turbojav_bench_table --map-accuracy). Here a coarse grid over
  // the same range, at the slowest and fastest speed, against CVODE Adams at 1e-12.
  const FlightModel m = nominal();
  const Environment env;
  MapOptions o;
  o.grid = 9;
  REQUIRE(o.sim.method == Method::kDopri5);
  SimOptions ref;
  ref.rtol = ref.atol = 1e-12;
  Simulator sim;
  double worst = 0.0;
  for (double V0 : {12.0, 20.0}) {
    const DistanceMap dm = distance_map(m, env, V0, 2.0, {30.0, 50.0}, o);
    for (size_t t = 0; t < 2; ++t)
      for (size_t i = 0; i < dm.alpha0_deg.size(); ++i)
        for (size_t j = 0; j < dm.phidot0_rad_s.size(); ++j) {
          const double d = release_distance(sim, m, env, V0, 2.0, dm.theta0_deg[t],
                                            dm.alpha0_deg[i], dm.phidot0_rad_s[j], ref);
          worst = std::max(worst, std::fabs(dm.at(t, i, j) - d));
        }
  }
  INFO("worst map distance error " << worst << " m");
  REQUIRE(worst < 5e-5);
  REQUIRE(method_from_name(method_name(Method::kBDF)) == Method::kBDF);
  REQUIRE_THROWS_AS(method_from_name("rk4"), InvalidInput);
}

TEST_CASE("analyze JSON: selected effects are built by name; bad entries name the file", "[unit]") {
  const std::string p = "test_model_effects.json";
  auto write = [&](const std::string& s) { std::ofstream(p) << s; };
  write(
      R"({"selected": [{"effect": "pitch_damping_quadratic", "params": {"k": 0.91}, "params_std": {"k": 0.02}},
                         {"effect": "wind", "params": {"wind_x_mps": -1.5}}]})");
  const EffectList e = read_model_effects_json(p);
  REQUIRE(e.size() == 2);
  REQUIRE(e[0]->name() == "pitch_damping_quadratic");
  REQUIRE(e[0]->params()[0] == 0.91);
  REQUIRE(e[1]->params()[0] == -1.5);
  write(R"({"selected": []})");
  REQUIRE(read_model_effects_json(p).empty());
  write(R"({"selected": [{"effect": "no_such_term", "params": {}}]})");
  REQUIRE_THROWS_WITH(read_model_effects_json(p),
                      Catch::Contains(p) && Catch::Contains("unknown effect"));
  write(R"({"selected": [{"effect": "wind", "params": {"speed": 1}}]})");
  REQUIRE_THROWS_WITH(read_model_effects_json(p), Catch::Contains("wind_x_mps"));
  write(R"({"candidates": []})");
  REQUIRE_THROWS_AS(read_model_effects_json(p), DataError);
  std::remove(p.c_str());
}
