// Effects: registry, parameters, and the physics each term adds.
#include <cmath>

#include "catch.hpp"
#include "turbojav/dynamics.hpp"
#include "turbojav/io.hpp"

using namespace turbojav;

namespace {
FlightModel base() {
  FlightModel m;
  m.aero = read_aero_csv(test::data_dir() + "/aero_coefficients.csv");
  return m;
}
State st(double vx, double vy, double phi, double w) {
  State s;
  s << 1.0, 2.0, vx, vy, phi, w;
  return s;
}
}  // namespace

TEST_CASE("every registered effect builds, is neutral at its neutral parameters", "[unit]") {
  const Environment env;
  const State s = st(14.0, 5.0, 0.6, -3.0);
  const State d0 = state_derivative(base(), env, 0.0, s);
  for (const auto& name : effect_names()) {
    FlightModel m = base();
    m.effects.push_back(make_effect(name));
    REQUIRE(m.effects[0]->name() == name);
    REQUIRE(m.effects[0]->params().size() == m.effects[0]->param_names().size());
    const State d = state_derivative(m, env, 0.0, s);
    for (int i = 0; i < 6; ++i) REQUIRE_THAT(d[i], WithinAbs(d0[i], 1e-12));
  }
  REQUIRE_THROWS_AS(make_effect("no_such_effect"), InvalidInput);
  REQUIRE_THROWS_AS(make_effect("wind", {1.0, 2.0}), InvalidInput);
}

TEST_CASE("quadratic pitch damping is eq. (6)", "[unit]") {
  const Environment env;
  FlightModel m = base();
  const State s = st(14.0, 5.0, 0.6, -3.0);
  const double a0 = state_derivative(m, env, 0.0, s)[kPhidot];
  m.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  const double a1 = state_derivative(m, env, 0.0, s)[kPhidot];
  const auto& j = m.javelin;
  const double M = -0.5 * 0.9 * (-1.0) * env.air.rho_kgm3 * std::pow(j.length_m, 3) * j.diameter_m *
                   j.length_m * 9.0;
  REQUIRE_THAT((a1 - a0) * j.inertia_kgm2, WithinRel(M, 1e-12));
}

TEST_CASE("wind enters through the air-relative velocity", "[unit]") {
  const Environment env;
  FlightModel still = base(), windy = base();
  windy.effects.push_back(make_effect("wind", {-3.0}));  // head wind
  const State s = st(14.0, 5.0, 0.6, -1.0);
  const State moved = st(17.0, 5.0, 0.6, -1.0);  // same air-relative velocity in still air
  const State dw = state_derivative(windy, env, 0.0, s),
              ds = state_derivative(still, env, 0.0, moved);
  for (int i = 2; i < 6; ++i) REQUIRE_THAT(dw[i], WithinAbs(ds[i], 1e-12));
}

TEST_CASE("coefficient scales multiply the loads", "[unit]") {
  const Environment env;
  FlightModel m = base();
  const State s = st(14.0, 5.0, 0.2, 0.0);
  const Loads l0 = aero_loads(m, env, 0.0, s);
  m.effects.push_back(make_effect("moment_scale", {1.5}));
  const Loads l1 = aero_loads(m, env, 0.0, s);
  REQUIRE_THAT(l1.m_Nm, WithinRel(1.5 * l0.m_Nm, 1e-12));
  REQUIRE_THAT(l1.fx_N, WithinRel(l0.fx_N, 1e-12));
}

TEST_CASE("aero_scale multiplies drag, lift and moment alike", "[unit]") {
  const Environment env;
  FlightModel m = base();
  const State s = st(14.0, 5.0, 0.5, 0.0);  // alpha ~ 0.16 rad: all three loads non-zero
  const Loads l0 = aero_loads(m, env, 0.0, s);
  m.effects.push_back(make_effect("aero_scale", {0.8}));
  const Loads l1 = aero_loads(m, env, 0.0, s);
  REQUIRE(std::fabs(l0.m_Nm) > 1e-3);
  REQUIRE_THAT(l1.m_Nm, WithinRel(0.8 * l0.m_Nm, 1e-12));
  REQUIRE_THAT(l1.fx_N, WithinRel(0.8 * l0.fx_N, 1e-12));
  REQUIRE_THAT(l1.fy_N, WithinRel(0.8 * l0.fy_N, 1e-12));
}

TEST_CASE("drag_incidence adds dCd2 sin^2(alpha): nothing at zero incidence", "[unit]") {
  const Environment env;
  FlightModel m = base();
  m.effects.push_back(make_effect("drag_incidence", {2.0}));
  const FlightModel plain = base();
  // Along the velocity (alpha = 0): unchanged.
  const double th = std::atan2(5.0, 14.0);
  const State s0 = st(14.0, 5.0, th, 0.0);
  REQUIRE_THAT(aero_loads(m, env, 0.0, s0).coeffs.cd,
               WithinAbs(aero_loads(plain, env, 0.0, s0).coeffs.cd, 1e-12));
  // At alpha = 0.3 rad: Cd + 2 sin^2(0.3); lift and moment untouched.
  const State s1 = st(14.0, 5.0, th + 0.3, 0.0);
  const Loads a = aero_loads(m, env, 0.0, s1), b = aero_loads(plain, env, 0.0, s1);
  REQUIRE_THAT(a.coeffs.cd - b.coeffs.cd, WithinRel(2.0 * std::sin(0.3) * std::sin(0.3), 1e-9));
  REQUIRE(a.coeffs.cl == b.coeffs.cl);
  REQUIRE(a.coeffs.cm == b.coeffs.cm);
}
