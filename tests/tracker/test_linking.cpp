// Unit cases of linking.cpp: the chain whose motion a thrown body can have, and the segments of
// one flight joined across a long gap. Synthetic candidates in the world, no video.
#include <cmath>
#include <random>
#include <vector>

#include "catch.hpp"
#include "track_passes.hpp"
#include "turbojav/tracker.hpp"
#include "turbojav/units.hpp"

using namespace turbojav;
using track_detail::FrameData;

namespace {

constexpr double kFps = 50.0, kL = 0.696;

// A thrown javelin's centroid: 13 m/s at 40 deg from 2 m, with a drag-like deceleration of
// 0.8 m/s^2 along x (the path is then not exactly a quadratic in time).
track_detail::Vec2 javelin_at(double t) {
  const double vx = 13 * std::cos(0.698), vy = 13 * std::sin(0.698);
  return {vx * t - 0.4 * t * t - 0.02 * t * t * t,
          2.0 + vy * t - 0.5 * kStandardGravity_mps2 * t * t};
}

void add(FrameData& f, track_detail::Vec2 c_w, double score) {
  track_detail::Candidate c;
  c.c_w = c_w;
  c.score = score;
  f.cands.push_back(c);
}

// Which candidate of frame k the pick is: 'j' javelin, 'o' other, '-' none.
char who(const std::vector<FrameData>& fr, const std::vector<int>& pick, long k, double t) {
  const int p = pick[static_cast<size_t>(k)];
  if (p < 0) return '-';
  const auto c = fr[static_cast<size_t>(k)].cands[static_cast<size_t>(p)].c_w;
  const auto j = javelin_at(t);
  return std::hypot(c.x - j.x, c.y - j.y) < 1e-9 ? 'j' : 'o';
}

}  // namespace

TEST_CASE("linking: a stronger object that flies level or walks loses to the falling javelin",
          "[tracker][unit]") {
  // 80 frames at 50 frames/s (1.6 s). A gliding bird flies level at 12 m/s with 3 x the
  // javelin's score (crowd seed 67 of the second renderer: a bird chained for 60 frames); a
  // person walks at 1 m/s with 2 x its score, present in 3 frames of 4 (so the static filter,
  // which looks 0.045 s away, can miss it). Centroid noise 1 cm on everything.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  Calibration cal;
  cal.fps = kFps;
  TrackOptions o;
  constexpr long kFrames = 80;
  std::vector<FrameData> fr(kFrames);
  std::vector<FrameData> jav_only(kFrames), bird_only(kFrames), walker_only(kFrames);
  for (long k = 0; k < kFrames; ++k) {
    const double t = static_cast<double>(k) / kFps;
    const auto j = javelin_at(t);
    add(fr[static_cast<size_t>(k)], j, 10.0);
    add(jav_only[static_cast<size_t>(k)], j, 10.0);
    const track_detail::Vec2 bird{30.0 - 12.0 * t + noise(rng), 6.0 + noise(rng)};
    add(fr[static_cast<size_t>(k)], bird, 30.0);
    add(bird_only[static_cast<size_t>(k)], bird, 30.0);
    if (k % 4 != 3) {
      const track_detail::Vec2 walker{12.0 + 1.0 * t + noise(rng), 0.9 + noise(rng)};
      add(fr[static_cast<size_t>(k)], walker, 20.0);
      add(walker_only[static_cast<size_t>(k)], walker, 20.0);
    }
  }
  auto all = [](long n) { return std::vector<int>(static_cast<size_t>(n), 0); };
  // The motion test alone: the javelin falls at g within the aerodynamic allowance.
  const auto mj = track_detail::chain_motion(jav_only, all(kFrames), kFps, kL);
  REQUIRE(mj.known);
  CHECK(std::fabs(mj.accel_y_mps2 + kStandardGravity_mps2) < 0.2);
  CHECK(std::fabs(mj.speed_mps - 9.30) < 0.3);  // at the mid time, 0.79 s: (9.28, 0.51) m/s
  CHECK(track_detail::motion_plausible(mj));
  const auto mb = track_detail::chain_motion(bird_only, all(kFrames), kFps, kL);
  REQUIRE(mb.known);
  CHECK(std::fabs(mb.accel_y_mps2) < 1.0);
  CHECK_FALSE(track_detail::motion_plausible(mb));
  std::vector<int> wp(static_cast<size_t>(kFrames), -1);
  for (long k = 0; k < kFrames; ++k)
    if (!walker_only[static_cast<size_t>(k)].cands.empty()) wp[static_cast<size_t>(k)] = 0;
  const auto mw = track_detail::chain_motion(walker_only, wp, kFps, kL);
  REQUIRE(mw.known);
  CHECK(mw.speed_mps < track_detail::kMinFlightSpeed_mps);
  CHECK_FALSE(track_detail::motion_plausible(mw));
  // Too short to judge: 5 frames.
  const std::vector<FrameData> five(jav_only.begin(), jav_only.begin() + 5);
  CHECK_FALSE(track_detail::chain_motion(five, all(5), kFps, kL).known);
  // link() follows the javelin in every frame.
  const auto pick = track_detail::link(fr, cal, o);
  long javelin = 0;
  for (long k = 0; k < kFrames; ++k)
    javelin += who(fr, pick, k, static_cast<double>(k) / kFps) == 'j' ? 1 : 0;
  CHECK(javelin == kFrames);
}

TEST_CASE("linking: the two segments of one flight are joined across a long gap",
          "[tracker][unit]") {
  // The javelin is a candidate in frames 0-29 and 55-99 only (lost against a sky of its own
  // brightness for 25 frames, more than a chain bridges); a bird flies level through the
  // gap's frames and beyond. The chain of the longer segment wins, the earlier segment lies on
  // its trajectory and joins it; the bird is never picked.
  Calibration cal;
  cal.fps = kFps;
  TrackOptions o;
  constexpr long kFrames = 100;
  std::vector<FrameData> fr(kFrames);
  for (long k = 0; k < kFrames; ++k) {
    const double t = static_cast<double>(k) / kFps;
    if (k < 30 || k >= 55) add(fr[static_cast<size_t>(k)], javelin_at(t), 10.0);
    if (k >= 20 && k < 70) add(fr[static_cast<size_t>(k)], {40.0 - 12.0 * t, 8.0}, 12.0);
  }
  const auto pick = track_detail::link(fr, cal, o);
  long javelin = 0, other = 0;
  for (long k = 0; k < kFrames; ++k) {
    const char c = who(fr, pick, k, static_cast<double>(k) / kFps);
    javelin += c == 'j' ? 1 : 0;
    other += c == 'o' ? 1 : 0;
  }
  CHECK(javelin == 75);
  CHECK(other == 0);
}
