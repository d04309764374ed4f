// Unit cases of orientation.cpp: which end of the measured axis is the tip. Synthetic frames in
// the world (no video): a javelin flying point first, and one that tumbles through its path.
#include <cmath>
#include <vector>

#include "catch.hpp"
#include "track_passes.hpp"
#include "turbojav/units.hpp"

using namespace turbojav;
using track_detail::Raw;
using track_detail::Vec2;

namespace orientation_cases {

constexpr double kRate_fps = 50.0, kLength_m = 0.696;

// One measured frame: CoM c, tip direction at phi; the ends a/b in a given order (b_is_tip),
// the fins' end with the higher profile level when fins_visible (their vote), else equal.
Raw frame(Vec2 c, double phi, bool b_is_tip, double fin_level_gain) {
  Raw r;
  r.ok = true;
  const Vec2 e{std::cos(phi), std::sin(phi)};
  const Vec2 tip = c + 0.32 * e, tail = c - 0.376 * e;
  r.wa = b_is_tip ? tail : tip;
  r.wb = b_is_tip ? tip : tail;
  const double tip_level = 1.0, tail_level = fin_level_gain;
  r.m.level_a = b_is_tip ? tail_level : tip_level;
  r.m.level_b = b_is_tip ? tip_level : tail_level;
  return r;
}

// The CoM of a throw: 15 m/s at 40 deg from 2 m (gravity only: orientation needs no more).
Vec2 com_at(double t) {
  return {15 * std::cos(0.698) * t, 2.0 + 15 * std::sin(0.698) * t - 0.5 * kStandardGravity_mps2 * t * t};
}

// After orient(): in how many ok frames is b the true tip?
long tips_right(const std::vector<Raw>& raw, const std::vector<double>& phi) {
  long n = 0;
  for (size_t i = 0; i < raw.size(); ++i) {
    const Vec2 e{std::cos(phi[i]), std::sin(phi[i])};
    if (raw[i].ok && dot(raw[i].wb - raw[i].wa, e) > 0) ++n;
  }
  return n;
}

// The measured frames of a flight at the attitudes phi (one per frame, kRate_fps), the ends'
// order swapped in every frame k with k % swap_period == 0, the fins' level fin_level_gain.
std::vector<Raw> flight(const std::vector<double>& phi, int swap_period, double fin_level_gain) {
  std::vector<Raw> raw;
  for (size_t k = 0; k < phi.size(); ++k)
    raw.push_back(frame(com_at(static_cast<double>(k) / kRate_fps), phi[k],
                        static_cast<int>(k) % swap_period == 0, fin_level_gain));
  return raw;
}

}  // namespace orientation_cases

using namespace orientation_cases;

TEST_CASE("orientation: a javelin that tumbles tail first is oriented by its fins, not its motion",
          "[tracker][unit]") {
  // Pitch rate -5.2 rad/s from 37 deg: after ~0.3 s the javelin flies tail first, for most of
  // the 2 s flight (another renderer's seed 89). The fins' end carries 30 % more signal. The
  // measured ends come in an arbitrary order in every frame (orient() makes them continuous).
  std::vector<double> phi;
  for (int k = 0; k < 100; ++k) {
    const double t = k / kRate_fps;
    phi.push_back(0.646 - 5.2 * t + 1.2 * t * t);
  }
  std::vector<Raw> raw = flight(phi, 3, 1.3);
  track_detail::orient(raw, kLength_m);
  CHECK(tips_right(raw, phi) == 100);
}

TEST_CASE("orientation: a javelin flying point first is oriented by its motion against its fins",
          "[tracker][unit]") {
  // The attitude follows the path within a few degrees; the fins' vote points the wrong way
  // (the tip here carries more signal: a bright tip against a dark background). The motion
  // must win, as before the tumbling rule.
  std::vector<double> phi;
  for (int k = 0; k < 100; ++k) {
    const double t = k / kRate_fps;
    const Vec2 v{15 * std::cos(0.698), 15 * std::sin(0.698) - kStandardGravity_mps2 * t};
    phi.push_back(std::atan2(v.y, v.x) + 0.03);
  }
  std::vector<Raw> raw = flight(phi, 2, 0.7);
  track_detail::orient(raw, kLength_m);
  CHECK(tips_right(raw, phi) == 100);
}

TEST_CASE("orientation: lost ends that jerk the midpoint back do not make a tumbling javelin",
          "[tracker][unit]") {
  // A release camera at 400 frames/s (a displacement of 0.05 L per frame) flying point first,
  // its tail lost against the background in every other frame of 3-13 and 40-50 (the tail end
  // 0.4 m forward: the midpoint 0.2 m ahead, then back), the fins' vote misleading as above.
  // Over one frame the midpoint then moves backwards in 11 of 59 frames (19 % dissent: called
  // tumbling and decided by the fins, all tips wrong, without the length baseline); over a
  // length it never does.
  constexpr double kRelease_fps = 400.0;
  std::vector<Raw> raw;
  std::vector<double> phi;
  for (int k = 0; k < 60; ++k) {
    const double t = k / kRelease_fps;
    const Vec2 v{15 * std::cos(0.698), 15 * std::sin(0.698) - kStandardGravity_mps2 * t};
    phi.push_back(std::atan2(v.y, v.x) + 0.03);
    const bool b_is_tip = k % 2 == 0;
    Raw r = frame(com_at(t), phi.back(), b_is_tip, 0.7);
    const bool lost = ((k >= 3 && k <= 13) || (k >= 40 && k <= 50)) && k % 2 == 1;
    if (lost) {
      const Vec2 e{std::cos(phi.back()), std::sin(phi.back())};
      (b_is_tip ? r.wa : r.wb) = (b_is_tip ? r.wa : r.wb) + 0.4 * e;
    }
    raw.push_back(r);
  }
  track_detail::orient(raw, kLength_m);
  CHECK(tips_right(raw, phi) == 60);
}
