// Method::kDopri5 (the explicit Dormand-Prince 5(4) alternative to CVODE): closed-form limit,
// agreement with CVODE, sample times, ground-contact variants, time limit.
#include <cmath>

#include "catch.hpp"
#include "flight_fixtures.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;

namespace {
using test::campaign_model;
using test::fig3;
SimOptions dopri(double tol) {
  SimOptions o;
  o.method = Method::kDopri5;
  o.rtol = o.atol = tol;
  return o;
}
SimOptions cvode(double tol) {
  SimOptions o;
  o.rtol = o.atol = tol;
  return o;
}
}  // namespace

TEST_CASE("dopri5, aerodynamics off: distance, flight time and apex equal the vacuum solution",
          "[unit]") {
  constexpr double kVacuumTol = 1e-6;  // m and s, as for CVODE
  FlightModel m;
  m.aero_off = true;
  const Environment env;
  for (double th : {10.0, 37.2, 45.0, 70.0}) {
    const Release r = Release::from_degrees(15.0, th, 5.0, -1.0, 1.8);
    const SimResult s = simulate(m, env, r, dopri(1e-9));
    const double vx = r.V0_mps * std::cos(r.theta0_rad), vy = r.V0_mps * std::sin(r.theta0_rad);
    const double g = env.g_mps2;
    const double T = (vy + std::sqrt(vy * vy + 2 * g * r.y0_m)) / g;
    REQUIRE(s.status == SimStatus::kLanded);
    REQUIRE_THAT(s.flight_time_s, WithinAbs(T, kVacuumTol));
    REQUIRE_THAT(s.distance_m, WithinAbs(vx * T, kVacuumTol));
    REQUIRE_THAT(s.apex_m, WithinAbs(r.y0_m + vy * vy / (2 * g), kVacuumTol));
  }
}

TEST_CASE("dopri5 agrees with CVODE: 1e-9 within 1e-5 m and 1e-12 within 1e-8 m of CVODE 1e-12",
          "[unit]") {
  constexpr double kDefaultTol_m = 1e-5;    // the accuracy SimOptions' default promises
  constexpr double kTwoRoutesTol_m = 1e-8;  // both at 1e-12: the integrators' own errors ~1e-10 m
  constexpr double kRootTol_m = 1e-9;
  const Environment env;
  for (double k : {0.0, 0.9}) {
    const FlightModel m = campaign_model(k);
    const SimResult ref = simulate(m, env, fig3(), cvode(1e-12));
    const SimResult d9 = simulate(m, env, fig3(), dopri(1e-9));
    const SimResult d12 = simulate(m, env, fig3(), dopri(1e-12));
    REQUIRE_THAT(d9.distance_m, WithinAbs(ref.distance_m, kDefaultTol_m));
    REQUIRE_THAT(d12.distance_m, WithinAbs(ref.distance_m, kTwoRoutesTol_m));
    REQUIRE_THAT(d12.flight_time_s, WithinAbs(ref.flight_time_s, kTwoRoutesTol_m));
    REQUIRE_THAT(d12.apex_m, WithinAbs(ref.apex_m, kTwoRoutesTol_m));
    REQUIRE_THAT(d9.landing_state[kY], WithinAbs(0.0, kRootTol_m));
    REQUIRE(d9.n_rhs > 0);
    REQUIRE(d9.n_steps > 0);
  }
}

TEST_CASE("dopri5 samples: on the requested times, equal to CVODE's, landing sample last",
          "[unit]") {
  constexpr double kSampleTol = 1e-7;  // dense output at 1e-11 vs CVODE at 1e-12 [m, rad, m/s]
  const FlightModel m = campaign_model(0.9);
  const Environment env;
  SimOptions o = dopri(1e-11), c = cvode(1e-12);
  o.rate_hz = c.rate_hz = 100.0;
  const SimResult a = simulate(m, env, fig3(), o), b = simulate(m, env, fig3(), c);
  REQUIRE(a.samples.rows() == b.samples.rows());
  for (Eigen::Index i = 0; i < a.samples.rows(); ++i)
    for (int k = 0; k < kNumCols; ++k)
      REQUIRE_THAT(a.samples(i, k), WithinAbs(b.samples(i, k), kSampleTol));
  REQUIRE_THAT(a.samples(a.samples.rows() - 1, kColT), WithinAbs(a.flight_time_s, 1e-15));
  for (Eigen::Index i = 0; i + 1 < a.samples.rows() - 1; ++i)
    REQUIRE_THAT(a.samples(i, kColT), WithinAbs(static_cast<double>(i) / 100.0, 1e-12));
}

TEST_CASE("dopri5 continue_past_ground reaches every sample time; distance unchanged", "[unit]") {
  constexpr double kSame_m = 1e-12;  // the landing root does not depend on continuing
  const FlightModel m = campaign_model(0.9);
  const Environment env;
  SimOptions o = dopri(1e-9);
  const SimResult plain = simulate(m, env, fig3(), o);
  for (double t = 0.0; t < 2.5; t += 0.05) o.sample_times_s.push_back(t);
  o.continue_past_ground = true;
  o.include_landing_sample = false;
  const SimResult cont = simulate(m, env, fig3(), o);
  REQUIRE(cont.samples.rows() == static_cast<Eigen::Index>(o.sample_times_s.size()));
  REQUIRE(cont.samples(cont.samples.rows() - 1, kColY) < 0.0);  // past the ground
  REQUIRE_THAT(cont.distance_m, WithinAbs(plain.distance_m, kSame_m));
}

TEST_CASE("dopri5 tip contact and time limit", "[unit]") {
  constexpr double kRootTol_m = 1e-9;
  const FlightModel m = campaign_model(0.9);
  const Environment env;
  SimOptions tip = dopri(1e-9);
  tip.ground = GroundContact::kTip;
  const SimResult t = simulate(m, env, fig3(), tip);
  const double tip_y =
      t.landing_state[kY] + m.javelin.com_from_tip_m * std::sin(t.landing_state[kPhi]);
  REQUIRE_THAT(tip_y, WithinAbs(0.0, kRootTol_m));
  const SimResult com = simulate(m, env, fig3(), dopri(1e-9));
  REQUIRE_THAT(t.distance_m, WithinAbs(simulate(m, env, fig3(),
                                                [] {
                                                  SimOptions c = cvode(1e-12);
                                                  c.ground = GroundContact::kTip;
                                                  return c;
                                                }())
                                           .distance_m,
                                       1e-5));
  REQUIRE(t.flight_time_s < com.flight_time_s);  // the tip (pointing down) lands first
  SimOptions short_run = dopri(1e-9);
  short_run.t_max_s = 0.5;
  const SimResult s = simulate(m, env, fig3(), short_run);
  REQUIRE(s.status == SimStatus::kTimeLimit);
  REQUIRE(std::isnan(s.distance_m));
  REQUIRE_THAT(s.flight_time_s, WithinAbs(0.5, 1e-12));
}
