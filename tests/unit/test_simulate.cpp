// simulate(): closed-form limits, convergence, root finding, damping, energy, bad input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "catch.hpp"
#include "flight_fixtures.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

using namespace turbojav;

namespace {
using test::campaign_model;
using test::fig3;
}  // namespace

TEST_CASE("aerodynamics off: distance and flight time equal the vacuum solution", "[unit]") {
  constexpr double kVacuumTol = 1e-6;  // m and s, from the issue
  FlightModel m;
  m.aero_off = true;
  Environment env;
  for (double th : {10.0, 37.2, 45.0, 70.0}) {
    const Release r = Release::from_degrees(15.0, th, 5.0, -1.0, 1.8);
    const SimResult s = simulate(m, env, r);
    const double vx = r.V0_mps * std::cos(r.theta0_rad), vy = r.V0_mps * std::sin(r.theta0_rad);
    const double g = env.g_mps2;
    const double T = (vy + std::sqrt(vy * vy + 2 * g * r.y0_m)) / g;
    REQUIRE_THAT(s.flight_time_s, WithinAbs(T, kVacuumTol));
    REQUIRE_THAT(s.distance_m, WithinAbs(vx * T, kVacuumTol));
    REQUIRE_THAT(s.apex_m, WithinAbs(r.y0_m + vy * vy / (2 * g), kVacuumTol));
  }
}

TEST_CASE("default tolerances: distance within 1e-5 m of a 1e-12 reference; rtol sweep", "[unit]") {
  constexpr double kDefaultTol_m = 1e-5;  // promised in SimOptions::rtol's comment
  constexpr double kSweepTol_m = 1e-3;    // rtol 1e-6 vs 1e-10
  constexpr double kRootTol_m = 1e-9;     // landing root accuracy
  const Environment env;
  for (double k : {0.0, 0.9}) {
    const FlightModel m = campaign_model(k);
    SimOptions ref;
    ref.rtol = 1e-12;
    ref.atol = 1e-12;
    const double d_ref = simulate(m, env, fig3(), ref).distance_m;
    const SimResult def = simulate(m, env, fig3());
    REQUIRE_THAT(def.distance_m, WithinAbs(d_ref, kDefaultTol_m));
    REQUIRE_THAT(def.landing_state[kY], WithinAbs(0.0, kRootTol_m));
    SimOptions lo, hi;
    lo.rtol = 1e-6;
    lo.atol = 1e-6;
    hi.rtol = 1e-10;
    hi.atol = 1e-10;
    REQUIRE_THAT(simulate(m, env, fig3(), lo).distance_m,
                 WithinAbs(simulate(m, env, fig3(), hi).distance_m, kSweepTol_m));
  }
}

TEST_CASE("small pitch oscillation at fixed speed has the linearised frequency", "[unit]") {
  constexpr double kFreqTol = 0.01;  // 1 %, from the issue
  FlightModel m = campaign_model(0.0);
  m.javelin.mass_kg = 1e12;  // translational motion frozen: V and theta constant
  Environment env;
  env.g_mps2 = 0.0;
  const double V = 15.0, a0 = deg_to_rad(0.5);
  Release r;
  r.V0_mps = V;
  r.theta0_rad = 0.0;
  r.phi0_rad = a0;
  r.phidot0_rad_s = 0.0;
  r.y0_m = 10.0;
  SimOptions o;
  o.rate_hz = 20000.0;
  o.t_max_s = 5.0;  // about five periods (omega ~ 6 rad/s)
  o.rtol = 1e-10;
  o.atol = 1e-12;
  const SimResult s = simulate(m, env, r, o);
  // Upward zero crossings of phi give the period.
  std::vector<double> up;
  for (int i = 1; i < s.samples.rows(); ++i) {
    const double p0 = s.samples(i - 1, kColPhi), p1 = s.samples(i, kColPhi);
    if (p0 < 0 && p1 >= 0) {
      const double t0 = s.samples(i - 1, kColT), t1 = s.samples(i, kColT);
      up.push_back(t0 + (t1 - t0) * (-p0) / (p1 - p0));
    }
  }
  REQUIRE(up.size() >= 3);
  const double period = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  // dCm/dalpha at 0 from the spline (central difference, h small against the 5 deg knots).
  const double h = 1e-6;
  const double dcm = (m.aero.eval(h).cm - m.aero.eval(-h).cm) / (2 * h);
  const double omega2 = -dcm * 0.5 * env.air.rho_kgm3 * V * V * m.javelin.area_m2 *
                        m.javelin.length_m / m.javelin.inertia_kgm2;
  REQUIRE(omega2 > 0);
  REQUIRE_THAT(2 * kPi / period, WithinRel(std::sqrt(omega2), kFreqTol));
}

TEST_CASE("pitch damping k > 0 makes the alpha oscillation decay faster", "[unit]") {
  const Environment env;
  auto late_amplitude = [&](double k) {
    SimOptions o;
    o.rate_hz = 500;
    const SimResult s = simulate(campaign_model(k), env, fig3(), o);
    double amp = 0.0;
    for (int i = 0; i < s.samples.rows(); ++i)
      if (s.samples(i, kColT) > 0.5 * s.flight_time_s)
        amp = std::max(amp, std::fabs(s.samples(i, kColAlpha)));
    return amp;
  };
  const double a0 = late_amplitude(0.0), a9 = late_amplitude(0.9), a2 = late_amplitude(2.0);
  REQUIRE(a9 < a0);
  REQUIRE(a2 < a9);
}

TEST_CASE("drag only: mechanical energy never increases", "[unit]") {
  constexpr double kEnergyTol_J = 1e-7;  // integration error per sample
  AeroTableData d;
  d.alpha_deg = {0, 25, 50};
  d.cd = {0.8, 3.0, 7.8};
  d.cl = {0, 0, 0};
  d.cm = {0, 0, 0};
  FlightModel m;
  m.aero = AeroTable(d);
  const Environment env;
  SimOptions o;
  o.rate_hz = 1000;
  const SimResult s = simulate(m, env, fig3(), o);
  double prev = 1e300;
  for (int i = 0; i < s.samples.rows(); ++i) {
    State st;
    for (int c = 0; c < 6; ++c) st[c] = s.samples(i, c + 1);
    const double E = mechanical_energy(m, env, st);
    REQUIRE(E <= prev + kEnergyTol_J);
    prev = E;
  }
}

TEST_CASE("samples land on the requested times and the landing sample closes the run", "[unit]") {
  const Environment env;
  SimOptions o;
  o.sample_times_s = {0.0, 0.0166, 0.5, 1.0};
  const SimResult s = simulate(campaign_model(0.9), env, fig3(), o);
  REQUIRE(s.samples.rows() == 5);
  for (int i = 0; i < 4; ++i) REQUIRE(s.samples(i, kColT) == o.sample_times_s[i]);
  REQUIRE_THAT(s.samples(4, kColY), WithinAbs(0.0, 1e-9));
  REQUIRE_THAT(s.samples(0, kColX), WithinAbs(0.0, 1e-15));
  // Continue below ground to reach a late sample time.
  o.sample_times_s = {0.1, 5.0};
  o.continue_past_ground = true;
  const SimResult c = simulate(campaign_model(0.9), env, fig3(), o);
  REQUIRE(c.samples.rows() == 2);
  REQUIRE(c.samples(1, kColY) < 0.0);
  REQUIRE_THAT(c.distance_m, WithinAbs(s.distance_m, 1e-9));
}

TEST_CASE("bad release and model values are rejected", "[unit]") {
  const Environment env;
  const FlightModel m = campaign_model(0.9);
  Release r = fig3();
  r.V0_mps = NAN;
  REQUIRE_THROWS_AS(simulate(m, env, r), InvalidInput);
  r = fig3();
  r.y0_m = -1.0;
  REQUIRE_THROWS_AS(simulate(m, env, r), InvalidInput);
  FlightModel bad = m;
  bad.javelin.mass_kg = -0.3;
  REQUIRE_THROWS_AS(simulate(bad, env, fig3()), InvalidInput);
  SimOptions o;
  o.rtol = -1e-6;
  REQUIRE_THROWS_WITH(simulate(m, env, fig3(), o), Catch::Contains("SimOptions::rtol"));
}

TEST_CASE("aero CSV errors name file and line", "[unit]") {
  const std::string p = "test_bad_aero.csv";
  auto write = [&](const char* s) { std::ofstream(p) << s; };
  write("alpha_deg,Cd,Cl\n0,1,0\n");
  REQUIRE_THROWS_WITH(read_aero_csv(p), Catch::Contains("missing column 'Cm'"));
  write("alpha_deg,Cd,Cl,Cm\n0,1,0,0\n10,1,x,0\n");
  REQUIRE_THROWS_WITH(read_aero_csv(p), Catch::Contains(p + ":3"));
  write("alpha_deg,Cd,Cl,Cm\n0,1,0,0\n10,1,1,0\n10,1,1,0\n");
  REQUIRE_THROWS_WITH(read_aero_csv(p), Catch::Contains(p + ":4"));
  write("alpha_deg,Cd,Cl,Cm\n0,1,0,0\n20,1,1,0\n10,1,1,0\n");
  REQUIRE_THROWS_AS(read_aero_csv(p), DataError);
  std::remove(p.c_str());
}

TEST_CASE("jav_sim simulate: bad input exits non-zero and writes nothing", "[unit]") {
  const std::string out = "test_should_not_exist.csv";
  std::remove(out.c_str());
  const std::string cmd =
      std::string(TURBOJAV_JAV_SIM) + " simulate --V0 nan --out " + out + " 2>/dev/null";
  REQUIRE(std::system(cmd.c_str()) != 0);
  REQUIRE_FALSE(std::ifstream(out).good());
  const std::string cmd2 =
      std::string(TURBOJAV_JAV_SIM) + " simulate --y0 -2 --out " + out + " 2>/dev/null";
  REQUIRE(std::system(cmd2.c_str()) != 0);
  REQUIRE_FALSE(std::ifstream(out).good());
  const std::string cmd3 = std::string(TURBOJAV_JAV_SIM) + " simulate --bogus 1 2>/dev/null";
  REQUIRE(WEXITSTATUS(std::system(cmd3.c_str())) == 2);
}
