// The paper's Fig. 3 throw, simulation B (k = 0.9), through the installed library: the distance
// must equal the README's 20.960 m (printed to 1 mm, so within 0.5 mm).
#include <cmath>
#include <cstdio>

#include "turbojav/data_dir.hpp"
#include "turbojav/effects.hpp"
#include "turbojav/io.hpp"
#include "turbojav/simulate.hpp"

int main() {
  using namespace turbojav;
  set_data_dir(CONSUMER_DATA_DIR);
  FlightModel model;
  model.aero = default_aero_table();
  model.javelin = default_javelin();
  model.effects.push_back(make_effect("pitch_damping_quadratic", {0.9}));
  const Release fig3 = Release::from_degrees(14.4, 37.2, 13.8, -5.35, 2.21);
  const SimResult r = simulate(model, Environment{}, fig3);
  std::printf("data %s\n%s\n", data_dir().c_str(), r.brief_report().c_str());
  constexpr double kReadmeDistance_m = 20.960;
  constexpr double kReadmeRounding_m = 0.0005;  // README prints 3 decimals
  const bool near = std::fabs(r.distance_m - kReadmeDistance_m) <= kReadmeRounding_m;
  if (r.status != Status::kLanded || !near) {
    std::fprintf(stderr, "error: distance %.6f m, status %s; README: 20.960 m, landed\n",
                 r.distance_m, to_string(r.status));
    return 1;
  }
  return 0;
}
