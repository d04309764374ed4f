// Tip vs tail: the axis direction is made continuous from frame to frame, then one sign per
// run of frames is chosen from the motion (the tip leads: e . v > 0) with the fins' heavier
// profile (the fin end carries more signal) as a weak second vote. A javelin that tumbles (a
// release with a large pitch rate: another renderer's seed 89 turned through 305 degrees in the
// field camera's 2 s and flew tail first for most of them) breaks "the tip leads": its frames'
// motion votes then disagree among themselves, and the run is decided by the fins alone.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "track_passes.hpp"

namespace turbojav::track_detail {

namespace {
// A frame's motion says clearly which end leads when |cos alpha| exceeds this (alpha within 60
// degrees of the path either way).
constexpr double kDecisiveCos = 0.5;
// A javelin flying point first has every decisive frame agree (over a baseline of a length,
// below, the ends' errors cannot reverse its motion); more than 5 % dissent means it turned
// across its path (set between the two populations measured, so not yet tested on unseen
// ones). Measured dissent: 0.0 % on 42 clips of both renderers that do not tumble, 10.4-12.1 %
// on alt_render seed 89's five field clips that do (10 % before the baseline, with one-frame
// displacements: 0-3.6 % and one false 12.0 % against 12.2-17.5 %).
constexpr double kMaxDissent = 0.05;
// A frame's motion is its midpoint's displacement since the latest earlier frame of the run at
// least kBaseline_L lengths away (up to kMaxBaseline frames back): a lost or extended end moves
// the midpoint by up to half the length, which can reverse the one-frame displacement of a
// release camera (0.07 L at 400 frames/s); only two such errors in opposite directions could
// cancel one of a whole length. Found on alt release evening seed 97: its tail lost in frames
// 3-13 and 48-53 gave 12 % dissent with one-frame displacements to a javelin flying point first.
constexpr double kBaseline_L = 1.0;
constexpr long kMaxBaseline = 30;
}  // namespace

std::vector<Vec2> orient(std::vector<Raw>& raw, double L) {
  const long nframes = static_cast<long>(raw.size());
  // Orientation: world direction from a to b, made continuous; then one sign per run.
  std::vector<Vec2> dir(static_cast<size_t>(nframes));
  std::vector<Vec2> mid(static_cast<size_t>(nframes));
  long prev = -1;
  for (long i = 0; i < nframes; ++i) {
    auto& r = raw[static_cast<size_t>(i)];
    if (!r.ok) continue;
    Vec2 e = r.wb - r.wa;
    const double len = norm(e);
    if (!(len > 1e-9)) {
      r.ok = false;
      continue;
    }
    e = (1.0 / len) * e;
    bool flip = false;
    if (prev >= 0 && dot(e, dir[static_cast<size_t>(prev)]) < 0) flip = true;
    if (flip) {
      r.swap_ends();
      e = -1.0 * e;
    }
    dir[static_cast<size_t>(i)] = e;
    mid[static_cast<size_t>(i)] = 0.5 * (r.wa + r.wb);
    prev = i;
  }
  // Runs of frames: a gap longer than 10 frames or a turn beyond 60 degrees starts a new run.
  std::vector<std::pair<long, long>> runs;
  long start = -1, last = -1;
  for (long i = 0; i < nframes; ++i) {
    if (!raw[static_cast<size_t>(i)].ok) continue;
    if (start < 0 || i - last > 10 ||
        dot(dir[static_cast<size_t>(i)], dir[static_cast<size_t>(last)]) < 0.5) {
      if (start >= 0) runs.push_back({start, last});
      start = i;
    }
    last = i;
  }
  if (start >= 0) runs.push_back({start, last});
  for (const auto& [r0, r1] : runs) {
    double vote_motion = 0, vote_fins = 0;
    long n_lead_b = 0, n_lead_a = 0;  // frames whose motion clearly says b (a) leads
    for (long i = r0; i <= r1; ++i) {
      const auto& r = raw[static_cast<size_t>(i)];
      if (!r.ok) continue;
      long j = i - 1;
      for (; j >= std::max(r0, i - kMaxBaseline); --j)
        if (raw[static_cast<size_t>(j)].ok &&
            norm(mid[static_cast<size_t>(i)] - mid[static_cast<size_t>(j)]) >= kBaseline_L * L)
          break;
      if (j >= std::max(r0, i - kMaxBaseline)) {
        const Vec2 v = mid[static_cast<size_t>(i)] - mid[static_cast<size_t>(j)];
        const double c = dot(v, dir[static_cast<size_t>(i)]) / norm(v);
        vote_motion += c;
        if (c > kDecisiveCos) ++n_lead_b;
        if (c < -kDecisiveCos) ++n_lead_a;
      }
      // Fins at b: the b end carries more signal than the a end.
      const double la = r.m.level_a, lb = r.m.level_b;
      if (la + lb > 0 && !r.m.cut_a && !r.m.cut_b) vote_fins += (lb - la) / (la + lb);
    }
    // The motion is a vote only while the javelin flies point first through the run: when more
    // than kMaxDissent of its decisive frames (|cos alpha| > kDecisiveCos, alpha beyond 60 deg
    // either way) say the other end leads, the javelin has turned across its path.
    const long n_decisive = n_lead_a + n_lead_b;
    const bool tumbling = n_decisive > 0 && static_cast<double>(std::min(n_lead_a, n_lead_b)) >
                                                kMaxDissent * static_cast<double>(n_decisive);
    // b is the tip if the motion says so; fins at b say the tip is a.
    const double vote = (tumbling ? 0.0 : vote_motion) - 0.5 * vote_fins;
    if (std::getenv("TURBOJAV_TRACK_DEBUG"))
      std::fprintf(stderr,
                   "orient run %ld-%ld motion %+.2f (b leads %ld, a leads %ld%s) fins %+.2f\n", r0,
                   r1, vote_motion, n_lead_b, n_lead_a, tumbling ? ", tumbling" : "", vote_fins);
    if (vote < 0) {
      for (long i = r0; i <= r1; ++i) {
        auto& r = raw[static_cast<size_t>(i)];
        if (!r.ok) continue;
        r.swap_ends();
        dir[static_cast<size_t>(i)] = -1.0 * dir[static_cast<size_t>(i)];
      }
    }
  }
  return dir;
}

}  // namespace turbojav::track_detail
