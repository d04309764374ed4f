// Synthetic release-camera frames in the world for the unit cases of the placement passes (no
// video): the sample release calibration and a track through its image centre.
#pragma once
#include <random>
#include <string>

#include "catch.hpp"
#include "turbojav/tracker.hpp"
#include "turbojav/units.hpp"

namespace turbojav::test {

/// The bundled sample release calibration (640 x 512 px, 500 frames/s).
inline Calibration sample_release_calibration() {
  return read_calibration_json(data_dir() + "/footage/sample_release.calib.json");
}

/// 60 frames at 500 frames/s of a 0.696 m javelin flying through the image centre at (12, 7)
/// m/s, pitching at -3 rad/s from 35 deg, with 0.05 mm of noise in x and y and 0.01 deg in phi
/// (drawn per frame in that order from seed); quality 1, the length exact.
inline TrackResult synthetic_release_track(const Calibration& cal, unsigned seed) {
  const auto c0 = cal.to_world(320.0, 256.0);  // the image centre (640 x 512)
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  TrackResult res;
  for (long i = 0; i < 60; ++i) {
    TrackedFrame f;
    f.frame = i;
    f.t_s = i / 500.0;
    const double t = f.t_s;
    f.phi_rad = deg_to_rad(35.0) - 3.0 * t + deg_to_rad(0.01) * N(rng);
    f.x_m = c0[0] - 0.2 + 12.0 * t + 5e-5 * N(rng);
    f.y_m = c0[1] + 7.0 * t - 4.905 * t * t + 5e-5 * N(rng);
    f.length_m = 0.696;
    f.quality = 1.0;
    res.frames.push_back(f);
  }
  return res;
}

}  // namespace turbojav::test
