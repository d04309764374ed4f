// Property tests of the flight model: mirror symmetry, invariance to the output sample rate,
// monotonic effect of the pitch damping k, no NaN anywhere inside the documented release domain
// (Release::validate) and a clear error outside it.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "catch.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;

namespace {

/// The bundled table with the alpha = 0 row made exactly symmetric (Cl(0) = Cm(0) = 0 and no
/// Re slope of Cl, Cm there), so Cd is even and Cl, Cm are odd in alpha.
AeroTable symmetric_table() {
  AeroTableData d = read_aero_csv(test::data_dir() + "/aero_coefficients.csv").data();
  REQUIRE(d.alpha_deg.front() == 0.0);
  d.cl[0] = 0.0;
  d.cm[0] = 0.0;
  if (!d.dcl_dlnre.empty()) d.dcl_dlnre[0] = 0.0;
  if (!d.dcm_dlnre.empty()) d.dcm_dlnre[0] = 0.0;
  return AeroTable(d);
}

FlightModel model_with_k(const AeroTable& table, double k) {
  FlightModel m;
  m.aero = table;
  if (k > 0) m.effects.push_back(make_effect("pitch_damping_quadratic", {k}));
  return m;
}

bool all_finite(const SimResult& r) {
  if (!r.samples.allFinite() || !r.landing_state.allFinite()) return false;
  for (double v : {r.distance_m, r.flight_time_s, r.apex_m, r.alpha_min_rad, r.alpha_max_rad,
                   r.phidot_min_rad_s, r.phidot_max_rad_s, r.time_beyond_table_s})
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

TEST_CASE(
    "mirror symmetry: (alpha0, phidot0) -> (-alpha0, -phidot0) at theta0 = 0, g = 0 "
    "mirrors the flight about the release line",
    "[unit]") {
  // With g = 0 and theta0 = 0 the problem is symmetric under y - y0 -> -(y - y0): Cd even,
  // Cl and Cm odd, the quadratic damping odd in phidot. Both flights are integrated with the
  // same tolerances; rounding of y0 +- dy changes the step sequence, so the two differ by the
  // global integration error (measured 8e-7 rad/s in phidot at rtol 1e-9, hence rtol 1e-12).
  constexpr double kMirrorTol = 1e-7;  // m, rad, rad/s (rtol = atol = 1e-12)
  const AeroTable table = symmetric_table();
  Environment env;
  env.g_mps2 = 0.0;
  SimOptions o;
  o.t_max_s = 1.5;  // no gravity: it would never land; compare 1.5 s of flight
  o.rtol = o.atol = 1e-12;
  o.rate_hz = 200.0;
  o.include_landing_sample = false;
  for (double k : {0.0, 0.9}) {
    const FlightModel m = model_with_k(table, k);
    for (const auto& [alpha0, phidot0] : std::vector<std::pair<double, double>>{
             {13.8, -5.35}, {30.0, 2.0}, {5.0, 0.0}, {60.0, -10.0}}) {
      CAPTURE(k, alpha0, phidot0);
      const Release a = Release::from_degrees(15.0, 0.0, alpha0, phidot0, 50.0);
      const Release b = Release::from_degrees(15.0, 0.0, -alpha0, -phidot0, 50.0);
      const SimResult ra = simulate(m, env, a, o), rb = simulate(m, env, b, o);
      REQUIRE(ra.status == SimStatus::kTimeLimit);
      REQUIRE(rb.status == SimStatus::kTimeLimit);
      REQUIRE(ra.samples.rows() == rb.samples.rows());
      REQUIRE(ra.samples.rows() > 100);
      for (int i = 0; i < ra.samples.rows(); ++i) {
        const auto sa = ra.samples.row(i), sb = rb.samples.row(i);
        REQUIRE_THAT(sa(kColT), WithinAbs(sb(kColT), 1e-12));
        REQUIRE_THAT(sa(kColX), WithinAbs(sb(kColX), kMirrorTol));
        REQUIRE_THAT(sa(kColY) - a.y0_m, WithinAbs(-(sb(kColY) - b.y0_m), kMirrorTol));
        REQUIRE_THAT(sa(kColVx), WithinAbs(sb(kColVx), kMirrorTol));
        REQUIRE_THAT(sa(kColVy), WithinAbs(-sb(kColVy), kMirrorTol));
        REQUIRE_THAT(sa(kColPhi), WithinAbs(-sb(kColPhi), kMirrorTol));
        REQUIRE_THAT(sa(kColPhidot), WithinAbs(-sb(kColPhidot), kMirrorTol));
        REQUIRE_THAT(sa(kColAlpha), WithinAbs(-sb(kColAlpha), kMirrorTol));
      }
      // Extremes and time beyond the table are taken at integrator steps, whose positions differ
      // between the two runs (measured 4e-5 rad and 2e-6 s).
      constexpr double kStepExtremeTol_rad = 1e-4;
      constexpr double kStepTimeTol_s = 1e-4;
      // (A tumbling flight reaches the wrap at +-180 deg, where step-sampled extremes jump.)
      if (ra.alpha_max_rad < deg_to_rad(170.0) && ra.alpha_min_rad > deg_to_rad(-170.0))
        REQUIRE_THAT(ra.alpha_max_rad, WithinAbs(-rb.alpha_min_rad, kStepExtremeTol_rad));
      REQUIRE_THAT(ra.time_beyond_table_s, WithinAbs(rb.time_beyond_table_s, kStepTimeTol_s));
    }
  }
}

TEST_CASE("distance, flight time, apex and extremes do not depend on the output sample rate",
          "[unit]") {
  // Landing and apex are CVODE roots and the extremes come from integrator steps, so output
  // samples must not move them beyond the integration accuracy (default rtol: 1e-5 m).
  constexpr double kRateTol_m = 1e-6;
  constexpr double kRateTol_rad = 1e-6;
  const FlightModel m =
      model_with_k(read_aero_csv(test::data_dir() + "/aero_coefficients.csv"), 0.9);
  const Environment env;
  for (const Release& r : {Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21),
                           Release::from_degrees(20.0, 43.0, -0.4, -0.36, 2.0)}) {
    SimOptions base;
    const SimResult ref = simulate(m, env, r, base);
    for (double rate : {1.0, 30.0, 240.0, 1000.0, 20000.0}) {
      CAPTURE(rate);
      SimOptions o;
      o.rate_hz = rate;
      const SimResult s = simulate(m, env, r, o);
      REQUIRE(s.status == SimStatus::kLanded);
      REQUIRE_THAT(s.distance_m, WithinAbs(ref.distance_m, kRateTol_m));
      REQUIRE_THAT(s.flight_time_s, WithinAbs(ref.flight_time_s, kRateTol_m));
      REQUIRE_THAT(s.apex_m, WithinAbs(ref.apex_m, kRateTol_m));
      REQUIRE_THAT(s.alpha_max_rad, WithinAbs(ref.alpha_max_rad, kRateTol_rad));
      REQUIRE_THAT(s.alpha_min_rad, WithinAbs(ref.alpha_min_rad, kRateTol_rad));
      // Samples on the grid t = i / rate, landing state last.
      const long n_expected = static_cast<long>(std::floor(s.flight_time_s * rate)) + 1;
      REQUIRE(s.samples.rows() >= n_expected);
      REQUIRE(s.samples.rows() <= n_expected + 1);
      REQUIRE_THAT(s.samples(s.samples.rows() - 1, kColX) - r.x0_m,
                   WithinAbs(ref.distance_m, kRateTol_m));
    }
  }
}

TEST_CASE("pitch amplitude decreases monotonically with the damping coefficient k", "[unit]") {
  // Amplitude: the largest |alpha| over the second half of the flight (after the release
  // transient), from samples at 2 kHz. A stronger quadratic damping removes more pitch energy.
  const AeroTable table = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  const Environment env;
  SimOptions o;
  o.rate_hz = 2000.0;
  for (const Release& r : {Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21),
                           Release::from_degrees(16.0, 40.0, -10.0, 4.0, 2.0)}) {
    double prev = HUGE_VAL;
    for (double k : {0.0, 0.3, 0.6, 0.9, 1.5, 3.0, 6.0}) {
      CAPTURE(k);
      const SimResult s = simulate(model_with_k(table, k), env, r, o);
      double amp = 0.0;
      for (int i = 0; i < s.samples.rows(); ++i)
        if (s.samples(i, kColT) >= 0.5 * s.flight_time_s)
          amp = std::max(amp, std::fabs(s.samples(i, kColAlpha)));
      CAPTURE(rad_to_deg(amp), rad_to_deg(prev));
      REQUIRE(amp < prev);
      prev = amp;
    }
  }
}

TEST_CASE("no NaN for any release inside the documented domain (seeded random sweep and edges)",
          "[unit]") {
  // Domain (Release::validate): 0 < V0 <= 60 m/s, |theta0| < 89.9 deg, |alpha0| <= 180 deg,
  // |phidot0| <= 100 rad/s, 0 < y0 <= 100 m. Every flight must land with finite numbers.
  const FlightModel m =
      model_with_k(read_aero_csv(test::data_dir() + "/aero_coefficients.csv"), 0.9);
  const Environment env;
  SimOptions o;
  o.rate_hz = 50.0;
  std::vector<Release> releases;
  for (double V0 : {0.01, 60.0})
    for (double th : {-89.8, 0.0, 89.8})
      for (double al : {-180.0, 0.0, 180.0})
        for (double pd : {-100.0, 100.0})
          for (double y0 : {0.001, 100.0})
            releases.push_back(Release::from_degrees(V0, th, al, pd, y0));
  std::mt19937_64 rng(20261212);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 300; ++i)
    releases.push_back(Release::from_degrees(1e-3 + 59.999 * u(rng), -89.8 + 179.6 * u(rng),
                                             -180.0 + 360.0 * u(rng), -100.0 + 200.0 * u(rng),
                                             1e-3 + 99.999 * u(rng)));
  Simulator sim;
  for (const Release& r : releases) {
    CAPTURE(r.V0_mps, rad_to_deg(r.theta0_rad), rad_to_deg(r.alpha0_rad()), r.phidot0_rad_s,
            r.y0_m);
    REQUIRE_NOTHROW(r.validate());
    const SimResult s = sim.run(m, env, r, o);
    REQUIRE(s.status == SimStatus::kLanded);
    REQUIRE(all_finite(s));
    REQUIRE(s.flight_time_s > 0.0);
    REQUIRE(s.apex_m >= r.y0_m);
    REQUIRE(s.time_beyond_table_s >= 0.0);
    REQUIRE(s.time_beyond_table_s <= s.flight_time_s + 1e-12);
  }
}

TEST_CASE("a release outside the domain is a clear InvalidInput naming the field", "[unit]") {
  const FlightModel m =
      model_with_k(read_aero_csv(test::data_dir() + "/aero_coefficients.csv"), 0.0);
  const Environment env;
  struct Bad {
    double V0, th, al, pd, y0;
    const char* field;
  };
  const double nan = std::nan("");
  for (const Bad& b : std::vector<Bad>{{0.0, 37, 0, 0, 2, "Release::V0_mps"},
                                       {-3.0, 37, 0, 0, 2, "Release::V0_mps"},
                                       {60.5, 37, 0, 0, 2, "Release::V0_mps"},
                                       {nan, 37, 0, 0, 2, "Release::V0_mps"},
                                       {14, 90.0, 0, 0, 2, "Release::theta0_deg"},
                                       {14, -95.0, 0, 0, 2, "Release::theta0_deg"},
                                       {14, 37, 181.0, 0, 2, "Release::alpha0_deg"},
                                       {14, 37, nan, 0, 2, "Release::alpha0_deg"},
                                       {14, 37, 0, 100.5, 2, "Release::phidot0_rad_s"},
                                       {14, 37, 0, -1e9, 2, "Release::phidot0_rad_s"},
                                       {14, 37, 0, 0, 0.0, "Release::y0_m"},
                                       {14, 37, 0, 0, 100.5, "Release::y0_m"},
                                       {14, 37, 0, 0, nan, "Release::y0_m"}}) {
    CAPTURE(b.field, b.V0, b.th, b.al, b.pd, b.y0);
    const Release r = Release::from_degrees(b.V0, b.th, b.al, b.pd, b.y0);
    REQUIRE_THROWS_AS(simulate(m, env, r), InvalidInput);
    REQUIRE_THROWS_WITH(simulate(m, env, r), Catch::Contains(b.field) && Catch::Contains("need"));
  }
  Release r = Release::from_degrees(14, 37, 0, 0, 2);
  r.x0_m = std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_WITH(simulate(m, env, r), Catch::Contains("Release::x0_m"));
}
