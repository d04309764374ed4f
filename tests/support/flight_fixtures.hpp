#pragma once
// Test fixtures shared by the engine tests: the bundled aero table with optional quadratic
// damping, and the paper's Fig. 3 release.
#include <string>

#include "catch.hpp"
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

}  // namespace turbojav::test
