#pragma once
// Test fixtures shared by the engine tests: the bundled aero table with optional quadratic
// damping, the paper's Fig. 3 release, a fit throw of a known release.
#include <string>

#include "catch.hpp"
#include "turbojav/fit.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

namespace turbojav::test {

/// The bundled aero table; k > 0 adds pitch_damping_quadratic (simulation B).
inline FlightModel campaign_model(double k) {
  FlightModel m;
  m.aero = read_aero_csv(data_dir() + "/aero_coefficients.csv");
  if (k > 0) m.effects.push_back(make_effect("pitch_damping_quadratic", {k}));
  return m;
}

/// The release of the paper's Fig. 3.
inline Release fig3() { return Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21); }

/// A fit throw of a known release: that release as the prior (tight release-camera sigmas),
/// the given field track and tape.
inline FitThrow fit_throw(int id, const Release& r, const Track& flight, double tape_m) {
  FitThrow t;
  t.id = id;
  t.prior = r;
  t.prior_std = {0.05, 0.005, 0.005, 0.05, 0.005};
  t.flight = flight;
  t.tape_m = tape_m;
  return t;
}

}  // namespace turbojav::test
