// residuals.hpp: noise estimates, outliers, apex, alpha of a track, metrics.
#include <cmath>
#include <random>

#include "catch.hpp"
#include "turbojav/residuals.hpp"

using namespace turbojav;

namespace {
// Ballistic flight at 60 fps with a pitch oscillation, plus white noise.
Track synthetic(double pos_sd, double phi_sd, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Track t;
  const double vx = 12, vy = 9, g = 9.80665;
  for (int k = 0; k < 120; ++k) {
    const double s = k / 60.0;
    t.t_s.push_back(s);
    t.x_m.push_back(vx * s + pos_sd * n01(rng));
    t.y_m.push_back(2 + vy * s - 0.5 * g * s * s + pos_sd * n01(rng));
    t.phi_rad.push_back(std::atan2(vy - g * s, vx) + 0.2 * std::exp(-s) * std::sin(7 * s) +
                        phi_sd * n01(rng));
  }
  return t;
}
}  // namespace

TEST_CASE("track noise from third differences recovers the white-noise sigma", "[unit]") {
  constexpr double kNoiseRelTol = 0.15;  // MAD estimate from ~120 samples: ~10 % scatter
  std::vector<double> pos, phi;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const TrackNoise n = estimate_track_noise(synthetic(0.02, deg_to_rad(1.0), seed));
    pos.push_back(n.pos_m);
    phi.push_back(n.phi_rad);
  }
  std::sort(pos.begin(), pos.end());
  std::sort(phi.begin(), phi.end());
  REQUIRE_THAT(pos[10], WithinRel(0.02, kNoiseRelTol));
  REQUIRE_THAT(phi[10], WithinRel(deg_to_rad(1.0), kNoiseRelTol));
}

TEST_CASE("isolated glitches are found, clean tracks give none", "[unit]") {
  Track t = synthetic(0.02, deg_to_rad(1.0), 7);
  REQUIRE(track_outliers(t).empty());
  t.y_m[40] += 0.5;  // 25 sigma
  t.phi_rad[77] += deg_to_rad(20);
  const auto bad = track_outliers(t);
  REQUIRE(bad == std::vector<size_t>{40, 77});
  const Track c = remove_samples(t, bad);
  REQUIRE(c.size() == t.size() - 2);
  REQUIRE(track_outliers(c).empty());
}

TEST_CASE("apex of a noisy track is within a noise sigma of the truth", "[unit]") {
  const double truth = 2 + 9.0 * 9.0 / (2 * 9.80665);
  for (unsigned seed = 1; seed <= 5; ++seed)
    REQUIRE_THAT(track_apex_m(synthetic(0.02, 0.0, seed)), WithinAbs(truth, 0.02));
  REQUIRE_THAT(track_apex_m(synthetic(0.0, 0.0, 1)), WithinAbs(truth, 1e-9));
}

TEST_CASE("alpha of a noise-free track equals phi - theta", "[unit]") {
  const Track t = synthetic(0.0, 0.0, 1);
  const auto a = track_alpha_rad(t);
  for (size_t k = 0; k < t.size(); ++k)
    REQUIRE_THAT(a[k], WithinAbs(0.2 * std::exp(-t.t_s[k]) * std::sin(7 * t.t_s[k]), 1e-9));
}

TEST_CASE("pooled metrics: medians, maxima, fractions", "[unit]") {
  std::vector<ThrowErrors> e(3);
  e[0].distance_error_pct = -2;
  e[1].distance_error_pct = 6;
  e[2].distance_error_pct = 1;
  e[0].rmse_pos_m = 0.3;
  e[1].rmse_pos_m = 0.4;
  e[2].rmse_pos_m = 0.0;
  const Metrics m = pool_metrics(e);
  REQUIRE(m.median_abs_distance_error_pct == 2.0);
  REQUIRE(m.max_abs_distance_error_pct == 6.0);
  REQUIRE_THAT(m.within_5pct_fraction, WithinAbs(2.0 / 3.0, 1e-15));
  REQUIRE_THAT(m.trajectory_rmse_m, WithinAbs(std::sqrt(0.25 / 3.0), 1e-15));
  REQUIRE(m.median_distance_bias_pct == 1.0);
}
