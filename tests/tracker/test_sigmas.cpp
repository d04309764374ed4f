// Unit cases of the per-frame sigmas: assign_sigmas() and combine_ends() (placement.cpp) check a
// frame whose neighbours are all flagged against the consistent frames further away, and the
// timebase check fit_gravity() (track_video.cpp) weights by them. Synthetic frames in the world
// (no video), the sample release calibration for the image scale.
#include <cmath>
#include <random>
#include <vector>

#include "catch.hpp"
#include "run_check.hpp"
#include "synthetic_release.hpp"
#include "track_passes.hpp"
#include "turbojav/tracker.hpp"
#include "turbojav/units.hpp"

using namespace turbojav;

TEST_CASE("sigmas: a frame among flagged neighbours is checked against the frames beyond them",
          "[tracker][unit]") {
  // 60 release frames at 500 frames/s with 0.05 mm of noise; frames 20-24 and 26-30 flagged
  // inconsistent, so frame 25 has 2 consistent frames within +-6 (the window of its scatter
  // check, which needs 5). Frame 25 moved 0.2 m along the axis (alt release evening seed 97,
  // frame 6: 214 mm off between flagged frames, sigma 6.4 mm): its along sigma must cover
  // the shift (>= 0.8 x 0.2 m; without the wider check it is the clip's few-mm scatter).
  // The same frame unmoved keeps the sigma of the frames with consistent neighbours (within a
  // factor 1.5 of frame 45's): the wider check interpolates, it does not inflate.
  constexpr double L = 0.696, kShift_m = 0.2;
  const Calibration cal = test::sample_release_calibration();
  TrackResult clean = test::synthetic_release_track(cal, 5);
  for (long i = 20; i <= 30; ++i) clean.frames[static_cast<size_t>(i)].inconsistent = (i != 25);
  TrackResult shifted = clean;
  TrackedFrame& g = shifted.frames[25];
  g.x_m += kShift_m * std::cos(g.phi_rad);
  g.y_m += kShift_m * std::sin(g.phi_rad);
  const track_detail::RunCheck none;
  track_detail::assign_sigmas(clean, cal, L, 0.0, none);
  track_detail::assign_sigmas(shifted, cal, L, 0.0, none);
  const double s_moved = shifted.frames[25].sigma_along_m, s_kept = clean.frames[25].sigma_along_m,
               s_ref = clean.frames[45].sigma_along_m;
  CAPTURE(s_moved, s_kept, s_ref);
  CHECK(s_moved >= 0.8 * kShift_m);
  CHECK(s_kept <= 1.5 * s_ref);
  CHECK(s_kept >= s_ref / 1.5);
}

TEST_CASE("ends: a frame among flagged neighbours is checked against the frames beyond them",
          "[tracker][unit]") {
  // combine_ends() on 60 synthetic release frames (both ends seen, 0.5 mm of noise per end):
  // frames 20-24 and 26-30 have their tail 0.1 m short (the wrong length: flagged, and not
  // used to predict their neighbours), frame 25 both ends 0.2 m ahead along the axis (the
  // right length). Frame 25 must be flagged inconsistent: its +-6 neighbours hold 2 consistent
  // frames, the wider +-18 window (both sides, frames whose ends were checked) enough. No frame
  // outside 19-31 is flagged. (Frames 19 and 31 are, 19 mm off: their own +-6 window has 5
  // frames with frame 25 among them, whose ends could not be checked. Known and left: using only
  // checked frames there too moved 22 frames in 6 of 47 clips, for better and worse, README.)
  constexpr double L = 0.696, kComFromTip_m = 0.376, kShift_m = 0.2, kShort_m = 0.1;
  const Calibration cal = test::sample_release_calibration();
  const auto c0 = cal.to_world(320.0, 256.0);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> N(0.0, 1.0);
  TrackResult res;
  std::vector<track_detail::Ends> ends;
  for (long i = 0; i < 60; ++i) {
    TrackedFrame f;
    f.frame = i;
    f.t_s = i / 500.0;
    const double t = f.t_s;
    f.phi_rad = deg_to_rad(35.0) - 3.0 * t;
    const track_detail::Vec2 e{std::cos(f.phi_rad), std::sin(f.phi_rad)},
        c{c0[0] - 0.2 + 12.0 * t, c0[1] + 7.0 * t - 4.905 * t * t};
    const track_detail::Vec2 n1{5e-4 * N(rng), 5e-4 * N(rng)}, n2{5e-4 * N(rng), 5e-4 * N(rng)};
    track_detail::Vec2 tip = c + kComFromTip_m * e + n1, tail = c - (L - kComFromTip_m) * e + n2;
    if (i >= 20 && i <= 30 && i != 25) tail = tail + kShort_m * e;
    if (i == 25) {
      tip = tip + kShift_m * e;
      tail = tail + kShift_m * e;
    }
    f.length_m = track_detail::norm(tip - tail);
    f.x_m = 0.5 * (tip.x + tail.x);
    f.y_m = 0.5 * (tip.y + tail.y);
    f.quality = 1.0;
    res.frames.push_back(f);
    ends.push_back({true, tail, tip, e});
  }
  track_detail::combine_ends(res, ends, L, track_detail::EndExtensions{}, kComFromTip_m, cal);
  CHECK(res.frames[25].inconsistent);
  long flagged_outside = 0;
  for (long i = 0; i < 60; ++i)
    if ((i < 19 || i > 31) && res.frames[static_cast<size_t>(i)].inconsistent) {
      UNSCOPED_INFO("flagged: frame " << i);
      ++flagged_outside;
    }
  CHECK(flagged_outside == 0);
}

TEST_CASE("timebase check: the track's sigmas weight the fit", "[tracker][unit]") {
  // 40 release samples over 0.1 s (400 frames/s) of a free flight (g = 9.80665), 0.2 mm of
  // noise in y, sigmas 0.5 mm along and 0.3 mm across at phi = 35 deg; frames 3-8 have their
  // tail lost, the centre 0.15 m ahead along the axis, and say so (sigma_along 0.2 m: alt
  // release evening seed 97, whose unweighted timebase check read +23 m/s^2). Weighted, g is
  // within 0.3 m/s^2 (three times its 0.1 m/s^2 standard error here); the same track without
  // its sigmas (ordinary least squares) is off by more than 2 m/s^2: the fault the weights fix.
  constexpr double kPhi = 0.6109, kShift_m = 0.15, kFps = 400.0;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  Track tr;
  tr.source = "synthetic";
  for (int k = 0; k < 40; ++k) {
    const double t = k / kFps;
    const bool lost = k >= 3 && k <= 8;
    tr.t_s.push_back(t);
    tr.x_m.push_back(12.0 * t + (lost ? kShift_m * std::cos(kPhi) : 0.0));
    tr.y_m.push_back(2.0 + 7.0 * t - 0.5 * kStandardGravity_mps2 * t * t + 2e-4 * N(rng) +
                     (lost ? kShift_m * std::sin(kPhi) : 0.0));
    tr.phi_rad.push_back(kPhi);
    tr.sigma_along_m.push_back(lost ? 0.2 : 5e-4);
    tr.sigma_cross_m.push_back(3e-4);
    tr.sigma_phi_rad.push_back(1e-3);
  }
  const auto g = fit_gravity(tr, 0.1);
  Track plain = tr;
  plain.sigma_along_m.clear();
  plain.sigma_cross_m.clear();
  plain.sigma_phi_rad.clear();
  const auto g0 = fit_gravity(plain, 0.1);
  CAPTURE(g[0], g[1], g0[0], g0[1]);
  CHECK(std::fabs(g[0] - kStandardGravity_mps2) <= 0.3);
  CHECK(std::fabs(g0[0] - kStandardGravity_mps2) > 2.0);
}
