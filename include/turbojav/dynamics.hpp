#pragma once
/// @file dynamics.hpp
/// @brief Equations of motion (2)-(4) of the paper with forces (5) and composable effects.
///
///   m x'' = -L sin(theta) - D cos(theta) + Fx_extra
///   m y'' =  L cos(theta) - D sin(theta) - m g + Fy_extra
///   I phi'' = M + M_extra,   D = q S Cd, L = q S Cl, M = q S l Cm,  q = 1/2 rho V^2
/// with V, theta and alpha taken from the air-relative velocity (wind effects).
#include <cmath>

#include "turbojav/aero_table.hpp"
#include "turbojav/atmosphere.hpp"
#include "turbojav/effects.hpp"
#include "turbojav/javelin.hpp"
#include "turbojav/state.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

/// Everything about the implement: mass properties, aerodynamic table, extra terms.
struct FlightModel {
  JavelinModel javelin;
  AeroTable aero;
  EffectList effects;     ///< empty: simulation A
  bool aero_off = false;  ///< true: vacuum flight (tests, closed-form checks)
};

/// The surroundings of the flight.
struct Environment {
  Air air = make_air(20.0, 101325.0);
  double g_mps2 = kStandardGravity_mps2;
};

/// Flow quantities at a state: air-relative velocity, angles, q, Re.
inline FlowState flow_state(const FlightModel& model, const Environment& env, double t_s,
                            const State& s) {
  double wx = 0.0, wy = 0.0;
  for (const auto& e : model.effects) e->add_wind(t_s, s, wx, wy);
  FlowState f;
  f.t_s = t_s;
  f.vax_mps = s[kVx] - wx;
  f.vay_mps = s[kVy] - wy;
  f.V_mps = std::hypot(f.vax_mps, f.vay_mps);
  f.theta_rad = std::atan2(f.vay_mps, f.vax_mps);
  const double a = s[kPhi] - f.theta_rad;
  f.alpha_rad =
      (a > -kPi && a <= kPi) ? a : wrap_pi(a);  // wrap_pi(a) == a there; skips remainder()
  f.phidot_rad_s = s[kPhidot];
  f.rho_kgm3 = env.air.rho_kgm3;
  f.q_Pa = 0.5 * env.air.rho_kgm3 * f.V_mps * f.V_mps;
  f.re = reynolds(env.air, f.V_mps, model.javelin.length_m);
  return f;
}

/// Aerodynamic force (W frame) and moment at a state, including effects.
struct Loads {
  double fx_N = 0.0, fy_N = 0.0, m_Nm = 0.0;
  AeroCoefficients coeffs;
  FlowState flow;
};

inline Loads aero_loads(const FlightModel& model, const Environment& env, double t_s,
                        const State& s) {
  Loads out;
  if (model.aero_off) return out;
  const FlowState f = flow_state(model, env, t_s, s);
  out.flow = f;
  AeroCoefficients c = model.aero.eval(f.alpha_rad, f.re);
  for (const auto& e : model.effects) e->modify_coefficients(f, c);
  out.coeffs = c;
  const JavelinModel& j = model.javelin;
  const double D = f.q_Pa * j.area_m2 * c.cd;
  const double L = f.q_Pa * j.area_m2 * c.cl;
  const double st = std::sin(f.theta_rad), ct = std::cos(f.theta_rad);
  ExtraLoads x;
  for (const auto& e : model.effects) e->add_loads(f, j, x);
  out.fx_N = -L * st - D * ct + x.fx_N;
  out.fy_N = L * ct - D * st + x.fy_N;
  out.m_Nm = f.q_Pa * j.area_m2 * j.length_m * c.cm + x.m_Nm;
  return out;
}

/// @brief d(state)/dt at time t [s].
/// @return (Vx, Vy, ax, ay, phidot, phiddot) in SI units
inline State state_derivative(const FlightModel& model, const Environment& env, double t_s,
                              const State& s) {
  const Loads l = aero_loads(model, env, t_s, s);
  const JavelinModel& j = model.javelin;
  State d;
  d[kX] = s[kVx];
  d[kY] = s[kVy];
  d[kVx] = l.fx_N / j.mass_kg;
  d[kVy] = l.fy_N / j.mass_kg - env.g_mps2;
  d[kPhi] = s[kPhidot];
  d[kPhidot] = l.m_Nm / j.inertia_kgm2;
  return d;
}

/// Mechanical energy 1/2 m V^2 + 1/2 I phidot^2 + m g y [J].
inline double mechanical_energy(const FlightModel& model, const Environment& env, const State& s) {
  const JavelinModel& j = model.javelin;
  return 0.5 * j.mass_kg * (s[kVx] * s[kVx] + s[kVy] * s[kVy]) +
         0.5 * j.inertia_kgm2 * s[kPhidot] * s[kPhidot] + j.mass_kg * env.g_mps2 * s[kY];
}

}  // namespace turbojav
