// Placement: the centre of mass and tip by geometry from the measured ends, the two ends'
// estimates combined by how well each follows the clip's own smooth motion, and the frames whose
// measurement disagrees with it flagged (never dropped, smoothed or interpolated).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "track_passes.hpp"
#include "turbojav/units.hpp"

namespace turbojav::track_detail {

double upper_median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

Vec2 to_world(const Calibration& cal, Vec2 p) {
  const auto w = cal.to_world(p.x, p.y);
  return {w[0], w[1]};
}
Vec2 to_pixel(const Calibration& cal, Vec2 w) {
  const auto p = cal.to_pixel(w.x, w.y);
  return {p[0], p[1]};
}

namespace {

// The centre of mass and the tip of a frame in recorded pixels (NaN if either maps to infinity).
void set_pixels(TrackedFrame& f, const Calibration& cal, Vec2 com, Vec2 tip) {
  try {
    const Vec2 cp = to_pixel(cal, com), tp = to_pixel(cal, tip);
    f.u_px = cp.x;
    f.v_px = cp.y;
    f.tip_u_px = tp.x;
    f.tip_v_px = tp.y;
  } catch (const std::exception&) {
    f.u_px = f.v_px = f.tip_u_px = f.tip_v_px = kNaN;
  }
}

}  // namespace

long place_frames(const std::vector<Raw>& raw, const std::vector<Vec2>& dir,
                  const EndExtensions& ext, const Calibration& cal, const TrackOptions& o,
                  TrackResult& res) {
  const long nframes = static_cast<long>(raw.size());
  const double L = o.javelin.length_m;
  res.frames.resize(static_cast<size_t>(nframes));
  long n_partial = 0;
  for (long i = 0; i < nframes; ++i) {
    TrackedFrame& f = res.frames[static_cast<size_t>(i)];
    f.frame = i;
    f.t_s = cal.frame_time_s(i);
    const auto& r = raw[static_cast<size_t>(i)];
    if (!r.ok) {
      f.x_m = f.y_m = f.phi_rad = f.u_px = f.v_px = f.tip_u_px = f.tip_v_px = f.length_m = kNaN;
      continue;
    }
    const Vec2 e = dir[static_cast<size_t>(i)];
    Vec2 tip;
    double q = std::min(1.0, r.m.snr / 15.0);
    f.length_m = norm(r.wb - r.wa);
    if (!r.m.cut_a && !r.m.cut_b) {
      tip = 0.5 * (r.wa + r.wb) + (0.5 * L) * e;
      const double rel = (f.length_m - L - ext.tip_m - ext.tail_m) / L;
      q *= std::exp(-0.5 * (rel / 0.1) * (rel / 0.1));
    } else if (!r.m.cut_b) {
      tip = r.wb - ext.tip_m * e;  // tip end seen, tail cut by the border
      f.partial = true;
      q *= 0.3;
    } else {
      tip = r.wa + (L + ext.tail_m) * e;  // tail end seen, tip cut by the border
      f.partial = true;
      q *= 0.3;
    }
    const Vec2 com = tip - o.javelin.com_from_tip_m * e;
    f.x_m = com.x;
    f.y_m = com.y;
    f.phi_rad = std::atan2(e.y, e.x);
    set_pixels(f, cal, com, tip);
    // Quality is reported in (0, 1]: a found frame never reports 0.
    f.quality = std::clamp(q, 1e-3, 1.0);
    if (f.partial) ++n_partial;
    ++res.n_found;
  }
  return n_partial;
}

// Normal-equation sums of a least-squares quadratic in u = (t_j - t_i) / u_scale through the
// samples `val` of the frames j with min_gap <= |j - i| <= half_window and use[j]; counts the
// frames before and after i.
struct QuadraticSums {
  double S[5] = {0, 0, 0, 0, 0}, Rx[3] = {0, 0, 0}, Ry[3] = {0, 0, 0};
  int before = 0, after = 0;
};
QuadraticSums quadratic_sums(const std::vector<TrackedFrame>& frames, const std::vector<Vec2>& val,
                             const std::vector<char>& use, long i, long half_window, long min_gap,
                             double u_scale) {
  QuadraticSums q;
  const long n = static_cast<long>(frames.size());
  const double ti = frames[static_cast<size_t>(i)].t_s;
  for (long j = std::max(0L, i - half_window); j <= std::min(n - 1, i + half_window); ++j) {
    if (std::labs(j - i) < min_gap || !use[static_cast<size_t>(j)]) continue;
    const double u = (frames[static_cast<size_t>(j)].t_s - ti) / u_scale;
    const Vec2 v = val[static_cast<size_t>(j)];
    double p = 1;
    for (double& x : q.S) {
      x += p;
      p *= u;
    }
    q.Rx[0] += v.x, q.Rx[1] += v.x * u, q.Rx[2] += v.x * u * u;
    q.Ry[0] += v.y, q.Ry[1] += v.y * u, q.Ry[2] += v.y * u * u;
    (j < i ? q.before : q.after) += 1;
  }
  return q;
}

// Least-squares quadratic in time through the samples `val` of the frames j != i within
// +-half_window of i that have `use[j]`, evaluated at frame i (needs >= 5 samples, some on each
// side: no extrapolation). Returns false when it cannot.
bool predict_quadratic(const std::vector<TrackedFrame>& frames, const std::vector<Vec2>& val,
                       const std::vector<char>& use, long i, long half_window, Vec2& out,
                       bool two_sided) {
  const QuadraticSums q = quadratic_sums(frames, val, use, i, half_window, 1, 1.0);
  const double *S = q.S, *Rx = q.Rx, *Ry = q.Ry;
  if (q.before + q.after < 5 || (two_sided && (q.before < 1 || q.after < 1))) return false;
  const double A[3][3] = {{S[0], S[1], S[2]}, {S[1], S[2], S[3]}, {S[2], S[3], S[4]}};
  auto det3 = [](const double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
           M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  const double d = det3(A);
  if (!(std::fabs(d) > 0)) return false;
  auto c0 = [&](const double R[3]) {  // constant term, Cramer's rule
    const double M[3][3] = {
        {R[0], A[0][1], A[0][2]}, {R[1], A[1][1], A[1][2]}, {R[2], A[2][1], A[2][2]}};
    return det3(M) / d;
  };
  out = {c0(Rx), c0(Ry)};
  return std::isfinite(out.x) && std::isfinite(out.y);
}

namespace {

constexpr double kOutlier = 4.0, kMinWeight = 0.1, kLenOutlier = 5.0;
// A frame of the wrong length is placed from the end that agrees with its neighbours (within
// kOutlier sds) or, when neither does, from the end that is kClearlyBetter times closer.
constexpr double kClearlyBetter = 4.0;
constexpr long kHalfWindow = 6;

std::string note(const char* fmt, long i, double a, double b, double c) {
  char line[160];
  std::snprintf(line, sizeof line, fmt, i, a, b, c);
  return line;
}

// Along-axis residual of each end's estimate about its neighbours' quadratic.
void along_resid(const std::vector<TrackedFrame>& fr, const std::vector<Ends>& ends,
                 const std::vector<char>& use, const std::vector<Vec2>& val,
                 const std::vector<char>& from, std::vector<double>& r, std::vector<char>& ok) {
  const long n = static_cast<long>(fr.size());
  r.assign(static_cast<size_t>(n), 0.0);
  ok.assign(static_cast<size_t>(n), 0);
  for (long i = 0; i < n; ++i) {
    if (!use[static_cast<size_t>(i)]) continue;
    Vec2 P;
    if (!predict_quadratic(fr, val, from, i, kHalfWindow, P)) continue;
    r[static_cast<size_t>(i)] =
        dot(val[static_cast<size_t>(i)] - P, ends[static_cast<size_t>(i)].e);
    ok[static_cast<size_t>(i)] = 1;
  }
}

double robust_sd(const std::vector<double>& r, const std::vector<char>& ok,
                 const std::vector<char>& in, double L) {
  std::vector<double> a;
  for (size_t i = 0; i < r.size(); ++i)
    if (ok[i] && in[i]) a.push_back(std::fabs(r[i]));
  // Floor 0.2 % of L (1.4 mm): sharp, clean ends would otherwise get all the weight.
  return a.size() < 5 ? kNaN : std::max(1.4826 * upper_median(a), 0.002 * L);
}

// Two passes per end: the second predicts from the frames whose end was within kOutlier sds
// in the first, so that a few wild ends neither spoil their neighbours' predictions nor
// inflate the end's sd (least squares is not robust on its own).
double end_scatter(const std::vector<TrackedFrame>& fr, const std::vector<Ends>& ends,
                   const std::vector<char>& use, double L, const std::vector<Vec2>& val,
                   std::vector<double>& r, std::vector<char>& ok, std::vector<char>& inlier) {
  along_resid(fr, ends, use, val, use, r, ok);
  const double s1 = robust_sd(r, ok, use, L);
  inlier = use;
  if (!std::isfinite(s1)) return s1;
  for (size_t i = 0; i < r.size(); ++i)
    if (ok[i] && std::fabs(r[i]) > kOutlier * s1) inlier[i] = 0;
  along_resid(fr, ends, use, val, inlier, r, ok);
  return robust_sd(r, ok, inlier, L);
}

// Attitude: the axis of a frame more than kOutlier robust sds from its neighbours' quadratic
// in time (two passes, as for the ends) is flagged (a bird touching one end tilts it); its
// value is kept. Returns the flags; *sd_out gets the robust scatter (NaN if too few frames).
std::vector<char> attitude_outliers(const std::vector<TrackedFrame>& fr,
                                    const std::vector<char>& use, double* sd_out) {
  const long n = static_cast<long>(fr.size());
  std::vector<char> phi_bad(static_cast<size_t>(n), 0);
  *sd_out = kNaN;
  std::vector<Vec2> phi(static_cast<size_t>(n));
  double prev = 0;
  bool first = true;
  for (long i = 0; i < n; ++i) {
    if (!use[static_cast<size_t>(i)]) continue;
    double a = fr[static_cast<size_t>(i)].phi_rad;
    if (!first) a = prev + wrap_pi(a - prev);
    phi[static_cast<size_t>(i)] = {a, 0.0};
    prev = a;
    first = false;
  }
  std::vector<char> in = use;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> r(static_cast<size_t>(n), 0.0), a;
    std::vector<char> ok(static_cast<size_t>(n), 0);
    for (long i = 0; i < n; ++i) {
      Vec2 P;
      if (!use[static_cast<size_t>(i)] || !predict_quadratic(fr, phi, in, i, kHalfWindow, P))
        continue;
      r[static_cast<size_t>(i)] = phi[static_cast<size_t>(i)].x - P.x;
      ok[static_cast<size_t>(i)] = 1;
      if (in[static_cast<size_t>(i)]) a.push_back(std::fabs(r[static_cast<size_t>(i)]));
    }
    if (a.size() < 5) break;
    // Floor 0.05 deg: a clean release clip's scatter is far below what matters.
    const double sd = std::max(1.4826 * upper_median(a), deg_to_rad(0.05));
    *sd_out = sd;
    for (long i = 0; i < n; ++i) {
      const bool bad =
          ok[static_cast<size_t>(i)] && std::fabs(r[static_cast<size_t>(i)]) > kOutlier * sd;
      if (pass == 0)
        in[static_cast<size_t>(i)] = use[static_cast<size_t>(i)] && !bad;
      else
        phi_bad[static_cast<size_t>(i)] = bad;
    }
  }
  return phi_bad;
}

// A silhouette much longer or shorter than the clip's usual L + b has a bad end even when its
// neighbours share the fault (a ghost in the background joined to the tail for several frames):
// beyond kLenOutlier robust spreads of the lengths (floor 0.5 % of L).
std::vector<char> length_outliers(const std::vector<TrackedFrame>& fr,
                                  const std::vector<char>& use, double L,
                                  const EndExtensions& ext) {
  std::vector<double> dev;
  for (size_t k = 0; k < fr.size(); ++k)
    if (use[k]) dev.push_back(std::fabs(fr[k].length_m - L - ext.tip_m - ext.tail_m));
  const double s_len = std::max(1.4826 * upper_median(dev), 0.005 * L);
  std::vector<char> bad(fr.size(), 0);
  for (size_t k = 0; k < fr.size(); ++k)
    bad[k] = use[k] && std::fabs(fr[k].length_m - L - ext.tip_m - ext.tail_m) > kLenOutlier * s_len;
  return bad;
}

}  // namespace

// The centre of mass from the two ends, weighted by how well each end follows the track's own
// smooth motion, and the frames whose measurement disagrees with it.
//
// Each end gives an estimate on its own: C_tip = tip - (com_from_tip + b/2) e and
// C_tail = tail + (L - com_from_tip + b/2) e, b = the clip's median excess length (blur plus
// the ends' mean outward offsets, so both have the same along-axis bias as their midpoint). How
// noisy each end is depends on the footage (a faint tapered tip in a small image, fins lost in
// a textured background), not on a fixed rule: its along-axis scatter about a least-squares
// quadratic in time through the neighbouring frames (+-kHalfWindow, the frame itself left out)
// gives a robust sd per end, and the two estimates are combined with inverse-variance weights
// (each at least kMinWeight; equal weights are the plain midpoint).
// A frame whose combined estimate is more than kOutlier robust sds from the prediction of its
// neighbours is inconsistent (a noise run beyond a faint tip, a bird touching an end): it is
// placed from the end that agrees with the prediction if one does, else kept as measured; both
// flagged (`inconsistent`, quality x 0.3), never dropped or smoothed.
EndsSummary combine_ends(TrackResult& res, const std::vector<Ends>& ends, double L,
                         const EndExtensions& ext, double com_from_tip_m, const Calibration& cal) {
  EndsSummary sum;
  auto& fr = res.frames;
  const long n = static_cast<long>(fr.size());
  std::vector<Vec2> c_tip(static_cast<size_t>(n)), c_tail(static_cast<size_t>(n));
  std::vector<char> use(static_cast<size_t>(n), 0);
  long n_complete = 0;
  for (long i = 0; i < n; ++i) {
    const Ends& en = ends[static_cast<size_t>(i)];
    if (!en.complete) continue;
    c_tip[static_cast<size_t>(i)] = en.tip - (com_from_tip_m + ext.tip_m) * en.e;
    c_tail[static_cast<size_t>(i)] = en.tail + (L - com_from_tip_m + ext.tail_m) * en.e;
    use[static_cast<size_t>(i)] = 1;
    ++n_complete;
  }
  if (n_complete < 8) return sum;
  std::vector<double> r_tip, r_tail;
  std::vector<char> ok_tip, ok_tail, in_tip, in_tail;
  const double s_tip = end_scatter(fr, ends, use, L, c_tip, r_tip, ok_tip, in_tip),
               s_tail = end_scatter(fr, ends, use, L, c_tail, r_tail, ok_tail, in_tail);
  if (!std::isfinite(s_tip) || !std::isfinite(s_tail)) return sum;
  const double w_tip =
      std::clamp(s_tail * s_tail / (s_tip * s_tip + s_tail * s_tail), kMinWeight, 1 - kMinWeight);
  std::vector<Vec2> c(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    if (use[static_cast<size_t>(i)])
      c[static_cast<size_t>(i)] =
          w_tip * c_tip[static_cast<size_t>(i)] + (1 - w_tip) * c_tail[static_cast<size_t>(i)];
  // Outliers: against the prediction of the combined estimates of the frames that are
  // themselves consistent with their ends' scatter (a first pass on each end's residual) and
  // length. A frame with too few good neighbours within +-kHalfWindow (a stretch of flagged
  // frames) is checked against the frames within 3 kHalfWindow, both sides, whose ends were
  // themselves checked and found consistent (good alone also admits frames not checkable).
  const std::vector<char> len_bad = length_outliers(fr, use, L, ext);
  std::vector<char> good(static_cast<size_t>(n), 0), checked(static_cast<size_t>(n), 0);
  for (size_t k = 0; k < static_cast<size_t>(n); ++k) {
    good[k] = use[k] && !len_bad[k] && !(ok_tip[k] && std::fabs(r_tip[k]) > kOutlier * s_tip) &&
              !(ok_tail[k] && std::fabs(r_tail[k]) > kOutlier * s_tail);
    checked[k] = good[k] && ok_tip[k] && ok_tail[k];
  }
  const double s_c =
      std::sqrt(w_tip * w_tip * s_tip * s_tip + (1 - w_tip) * (1 - w_tip) * s_tail * s_tail);
  sum.combined = true;
  sum.s_tip_m = s_tip;
  sum.s_tail_m = s_tail;
  sum.w_tip = w_tip;
  sum.s_combined_m = s_c;
  const std::vector<char> phi_bad = attitude_outliers(fr, use, &sum.s_phi_rad);
  for (long i = 0; i < n; ++i) {
    if (!use[static_cast<size_t>(i)]) continue;
    TrackedFrame& f = fr[static_cast<size_t>(i)];
    const Vec2 e = ends[static_cast<size_t>(i)].e;
    Vec2 best = c[static_cast<size_t>(i)];
    if (phi_bad[static_cast<size_t>(i)]) {
      f.inconsistent = true;
      sum.notes.push_back("inconsistent " + std::to_string(i) + ": attitude off its neighbours");
    }
    Vec2 P;
    if (len_bad[static_cast<size_t>(i)]) {
      // Which end is bad: the one whose estimate disagrees with the consistent frames nearby
      // (a wider window, one side allowed: the neighbours may share the fault).
      f.inconsistent = true;
      if (predict_quadratic(fr, c, good, i, 3 * kHalfWindow, P, false)) {
        const double dt = std::fabs(dot(c_tip[static_cast<size_t>(i)] - P, e)) / s_tip,
                     da = std::fabs(dot(c_tail[static_cast<size_t>(i)] - P, e)) / s_tail;
        if (std::min(dt, da) <= kOutlier || kClearlyBetter * std::min(dt, da) <= std::max(dt, da))
          best = dt <= da ? c_tip[static_cast<size_t>(i)] : c_tail[static_cast<size_t>(i)];
        sum.notes.push_back(
            note("inconsistent %ld: length %+.4f m off; tip %.1f sd, tail %.1f sd", i,
                 fr[static_cast<size_t>(i)].length_m - L - ext.tip_m - ext.tail_m, dt, da));
      }
    } else if (predict_quadratic(fr, c, good, i, kHalfWindow, P) ||
               predict_quadratic(fr, c, checked, i, 3 * kHalfWindow, P)) {
      const double d = std::fabs(dot(best - P, e));
      if (d > kOutlier * s_c) {
        f.inconsistent = true;
        const double dt = std::fabs(dot(c_tip[static_cast<size_t>(i)] - P, e)) / s_tip,
                     da = std::fabs(dot(c_tail[static_cast<size_t>(i)] - P, e)) / s_tail;
        if (std::min(dt, da) <= kOutlier)
          best = dt <= da ? c_tip[static_cast<size_t>(i)] : c_tail[static_cast<size_t>(i)];
        sum.notes.push_back(
            note("inconsistent %ld: %.4f m from the prediction; tip %.1f sd, tail %.1f sd", i, d,
                 dt, da));
      }
    }
    f.x_m = best.x;
    f.y_m = best.y;
    set_pixels(f, cal, best, best + com_from_tip_m * e);
    if (f.inconsistent) f.quality = std::max(1e-3, 0.3 * f.quality);
  }
  return sum;
}

std::vector<Ends> complete_ends(const std::vector<Raw>& raw, const std::vector<Vec2>& dir) {
  std::vector<Ends> ends(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    const auto& r = raw[i];
    if (!r.ok || r.m.cut_a || r.m.cut_b) continue;
    ends[i] = {true, r.wa, r.wb, dir[i]};
  }
  return ends;
}

void debug_ends(const EndsSummary& s) {
  if (s.combined)
    std::fprintf(stderr,
                 "ends: sd tip %.4f m, tail %.4f m, weight of the tip %.3f, combined sd %.4f m\n",
                 s.s_tip_m, s.s_tail_m, s.w_tip, s.s_combined_m);
  for (const auto& n : s.notes) std::fprintf(stderr, "%s\n", n.c_str());
}

namespace {

// Residuals of val (projected on dir[i]) about the neighbours' quadratic and their robust sd,
// in two passes as end_scatter (no floor). ok[i]: the residual could be computed.
// A frame with too few consistent neighbours within +-kHalfWindow (a stretch where most frames
// are flagged) is checked against the consistent frames within 3 kHalfWindow, both sides
// (interpolated, never extrapolated): its residual then counts for its own sigma but not for
// the scatter. Found on alt release evening seed 97: frame 6, 214 mm off along the axis between
// flagged frames, had no residual and kept a 6.4 mm sigma. (Requiring those frames to have been
// checked themselves lost it again: at the clip's start its earlier neighbours never are.)
double residual_scatter(const std::vector<TrackedFrame>& fr, const std::vector<Vec2>& val,
                        const std::vector<Vec2>& dir, const std::vector<char>& use,
                        std::vector<double>& r, std::vector<char>& ok) {
  const long n = static_cast<long>(fr.size());
  std::vector<char> in = use;
  double sd = kNaN;
  for (int pass = 0; pass < 2; ++pass) {
    r.assign(static_cast<size_t>(n), 0.0);
    ok.assign(static_cast<size_t>(n), 0);
    std::vector<double> a;
    for (long i = 0; i < n; ++i) {
      if (!(fr[static_cast<size_t>(i)].quality > 0)) continue;
      Vec2 P;
      if (!predict_quadratic(fr, val, in, i, kHalfWindow, P)) continue;
      r[static_cast<size_t>(i)] = dot(val[static_cast<size_t>(i)] - P, dir[static_cast<size_t>(i)]);
      ok[static_cast<size_t>(i)] = 1;
      if (in[static_cast<size_t>(i)]) a.push_back(std::fabs(r[static_cast<size_t>(i)]));
    }
    if (a.size() < 5) return kNaN;
    sd = 1.4826 * upper_median(a);
    if (pass == 0)
      for (long i = 0; i < n; ++i)
        if (ok[static_cast<size_t>(i)] && std::fabs(r[static_cast<size_t>(i)]) > kOutlier * sd)
          in[static_cast<size_t>(i)] = 0;
  }
  for (long i = 0; i < n; ++i) {
    Vec2 P;
    if (ok[static_cast<size_t>(i)] || !(fr[static_cast<size_t>(i)].quality > 0) ||
        !predict_quadratic(fr, val, in, i, 3 * kHalfWindow, P))
      continue;
    r[static_cast<size_t>(i)] = dot(val[static_cast<size_t>(i)] - P, dir[static_cast<size_t>(i)]);
    ok[static_cast<size_t>(i)] = 1;
  }
  return sd;
}

}  // namespace

namespace {

// Prediction of frame i from a least-squares quadratic in time through the frames j with
// kRunGap <= |j - i| <= half_window and use[j] (the frame's own run of up to 2 kRunGap - 1
// frames left out, so a run that shares a fault cannot support itself). Needs kMinEachSide
// frames on each side.
constexpr long kRunGap = 3;
bool gap_predict(const std::vector<TrackedFrame>& frames, const std::vector<Vec2>& val,
                 const std::vector<char>& use, long i, long half_window, Vec2& out) {
  constexpr int kMinEachSide = 3;
  const long n = static_cast<long>(frames.size());
  const double ti = frames[static_cast<size_t>(i)].t_s;
  const double us = std::max(
      1e-12, std::fabs(frames[static_cast<size_t>(std::min(n - 1, i + half_window))].t_s - ti) +
                 std::fabs(frames[static_cast<size_t>(std::max(0L, i - half_window))].t_s - ti));
  const QuadraticSums q = quadratic_sums(frames, val, use, i, half_window, kRunGap, us);
  const double *S = q.S, *Rx = q.Rx, *Ry = q.Ry;
  if (q.before < kMinEachSide || q.after < kMinEachSide) return false;
  Eigen::Matrix3d A;
  A << S[0], S[1], S[2], S[1], S[2], S[3], S[2], S[3], S[4];
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::Vector3d cx = ldlt.solve(Eigen::Vector3d(Rx[0], Rx[1], Rx[2])),
                        cy = ldlt.solve(Eigen::Vector3d(Ry[0], Ry[1], Ry[2]));
  out = {cx(0), cy(0)};
  return std::isfinite(out.x) && std::isfinite(out.y);
}

}  // namespace

RunCheck flag_runs(TrackResult& res, std::vector<std::string>* notes) {
  // A run of frames sharing a fault (release tree line seed 31, frames 9-13: the axis ~1 deg
  // and 1.6-1.9 mm off across it, the ends displaced across the axis by clutter the background
  // does not remove) follows itself in the +-6-frame checks. Here each frame is predicted from
  // a quadratic through the frames 3 to kRunHalfWindow away (gap_predict: its own run of up to
  // 5 left out), in two passes as the other checks (the second from the frames within kOutlier
  // robust sds in the first); a frame more than kOutlier robust sds (of the clip's second-pass
  // residuals, floors 0.05 deg and 0.1 mm) off in attitude or across the axis is flagged.
  constexpr long kRunHalfWindow = 12;
  const double kFloorPhi = deg_to_rad(0.05), kFloorCross_m = 1e-4;
  auto& fr = res.frames;
  const long n = static_cast<long>(fr.size());
  RunCheck rc;
  std::vector<char> use(static_cast<size_t>(n), 0), ok(static_cast<size_t>(n), 0);
  std::vector<Vec2> phi(static_cast<size_t>(n)), pos(static_cast<size_t>(n));
  double prev = 0;
  bool first = true;
  for (long i = 0; i < n; ++i) {
    const TrackedFrame& f = fr[static_cast<size_t>(i)];
    if (!(f.quality > 0) || f.partial) continue;
    double a = f.phi_rad;
    if (!first) a = prev + wrap_pi(a - prev);
    prev = a;
    first = false;
    phi[static_cast<size_t>(i)] = {a, 0.0};
    pos[static_cast<size_t>(i)] = {f.x_m, f.y_m};
    use[static_cast<size_t>(i)] = 1;
  }
  std::vector<char> in = use;
  for (int pass = 0; pass < 2; ++pass) {
    rc.phi_resid.assign(static_cast<size_t>(n), 0.0);
    rc.cross_resid_m.assign(static_cast<size_t>(n), 0.0);
    ok.assign(static_cast<size_t>(n), 0);
    std::vector<double> ap, ac;
    for (long i = 0; i < n; ++i) {
      if (!use[static_cast<size_t>(i)]) continue;
      Vec2 P, Q;
      if (!gap_predict(fr, phi, in, i, kRunHalfWindow, P) ||
          !gap_predict(fr, pos, in, i, kRunHalfWindow, Q))
        continue;
      const TrackedFrame& f = fr[static_cast<size_t>(i)];
      const Vec2 nrm{-std::sin(f.phi_rad), std::cos(f.phi_rad)};
      rc.phi_resid[static_cast<size_t>(i)] = phi[static_cast<size_t>(i)].x - P.x;
      rc.cross_resid_m[static_cast<size_t>(i)] = dot(pos[static_cast<size_t>(i)] - Q, nrm);
      ok[static_cast<size_t>(i)] = 1;
      if (in[static_cast<size_t>(i)]) {
        ap.push_back(std::fabs(rc.phi_resid[static_cast<size_t>(i)]));
        ac.push_back(std::fabs(rc.cross_resid_m[static_cast<size_t>(i)]));
      }
    }
    if (ap.size() < 5) return rc;
    rc.sd_phi = std::max(1.4826 * upper_median(ap), kFloorPhi);
    rc.sd_cross_m = std::max(1.4826 * upper_median(ac), kFloorCross_m);
    if (pass == 0)
      for (long i = 0; i < n; ++i)
        if (ok[static_cast<size_t>(i)] &&
            (std::fabs(rc.phi_resid[static_cast<size_t>(i)]) > kOutlier * rc.sd_phi ||
             std::fabs(rc.cross_resid_m[static_cast<size_t>(i)]) > kOutlier * rc.sd_cross_m))
          in[static_cast<size_t>(i)] = 0;
  }
  rc.flagged.assign(static_cast<size_t>(n), 0);
  for (long i = 0; i < n; ++i) {
    if (!ok[static_cast<size_t>(i)]) continue;
    const double zp = std::fabs(rc.phi_resid[static_cast<size_t>(i)]) / rc.sd_phi,
                 zc = std::fabs(rc.cross_resid_m[static_cast<size_t>(i)]) / rc.sd_cross_m;
    if (zp <= kOutlier && zc <= kOutlier) continue;
    rc.flagged[static_cast<size_t>(i)] = 1;
    TrackedFrame& f = fr[static_cast<size_t>(i)];
    if (!f.inconsistent) {
      f.inconsistent = true;
      f.quality = std::max(1e-3, 0.3 * f.quality);
      ++rc.n_flagged;
    }
    if (notes)
      notes->push_back(
          note("inconsistent %ld: off the fit through the frames 3-12 away: "
               "attitude %.1f sd, across %.1f sd (%.4f m)",
               i, zp, zc, rc.cross_resid_m[static_cast<size_t>(i)]));
  }
  return rc;
}

// 1-sigma per frame. The random part is the scatter of the frame's own output about the smooth
// motion of its neighbours: the robust sd of the residual about the least-squares quadratic
// through +-kHalfWindow frames (the frame left out), divided by kLeverage because that
// prediction carries noise of its own (for 12 evenly spaced neighbours var(r) = 1.212 sigma^2).
// Scatter cannot see an offset common to the clip (the two ends found a fraction of a pixel
// in or out by different amounts); a systematic part of kSys*_px pixels, at the frame's own
// scale, is added in quadrature. A frame off its neighbours by more than kOutlier sds gets its
// own deviation added; a partial frame (one end seen) kPartialFactor times the clip's values; an
// inconsistent one half its length's deviation from the clip's (ext_m: the ends' extensions).
// Through a lens model, the cross-axis sigma adds the sagitta of the javelin's curved image.
void assign_sigmas(TrackResult& res, const Calibration& cal, double L, double ext_m,
                   const RunCheck& runs, const std::vector<SystematicPx>& sys) {
  // 1 / sqrt(1 + [(X^T X)^-1]_00) for a quadratic through t = +-1 ... +-6 frames.
  constexpr double kLeverage = 1.101;
  // Systematic part in pixels of the javelin's own image scale: along the axis (the two ends'
  // offsets do not cancel), across it and over the length (attitude).
  // Set on the seed 9 release clips (pooled rms z along 1.00 with the silhouette fit; 0.55 with
  // the 0.3 px of before, which the fit's smaller along-axis offsets left too cautious), checked
  // on the new seeds 47 and 53 (README); 0.5 / 0.1 before the blur-width and robust-axis
  // changes of the measurement. The attitude's part re-set from the measured errors: 0.5 px gave
  // pooled z 0.45 (release) / 0.52 (field) on 10 jav_render clips of seeds 47 and 53 (755
  // frames); recomputing their sigmas with S in place of 0.5 px (the terms add in quadrature)
  // gives z 0.93 / 0.86 at 0.2 px, and 1.04 on four alt_render clips of seed 61 (README).
  // These are floors now (issue #15, measured per frame): each frame's own systematic part is
  // the larger of the floor and what its measurement says (sys[k], from Measure::sys; NaN,
  // <= the floor or no entry: the floor): along, the silhouette fit's misfit times
  // the edge width (refit_ends); across, the cross-section centre's sensitivity to its weighting
  // cap; attitude, the centres' scatter about the axis line (cross_systematics(),
  // measurement.cpp). On jav_render, whose outline the fit models, the measured parts are mostly
  // below the floors; on alt_render (other fins and tip, an unsharp mask, a tube shaded from
  // above) they are not: pooled z on its release clips of seeds 61 and 67 along / across / attitude
  // 1.85 / 2.71 / 1.54 with the floors alone (README).
  constexpr double kSysAlong_px = 0.15, kSysCross_px = 0.05, kSysPhi_px = 0.2;
  constexpr double kPartialFactor = 2.0;
  // Too few frames for a scatter: this many pixels instead.
  constexpr double kFallbackAlong_px = 1.0, kFallbackCross_px = 0.5, kFallbackPhi_px = 1.0;
  auto& fr = res.frames;
  const long n = static_cast<long>(fr.size());
  std::vector<Vec2> pos(static_cast<size_t>(n)), e(static_cast<size_t>(n)),
      nrm(static_cast<size_t>(n)), phi(static_cast<size_t>(n)),
      ex(static_cast<size_t>(n), Vec2{1.0, 0.0});
  std::vector<char> use(static_cast<size_t>(n), 0);
  std::vector<double> L_px(static_cast<size_t>(n), kNaN);
  double prev = 0;
  bool first = true;
  for (long i = 0; i < n; ++i) {
    const TrackedFrame& f = fr[static_cast<size_t>(i)];
    if (!(f.quality > 0)) continue;
    const size_t k = static_cast<size_t>(i);
    pos[k] = {f.x_m, f.y_m};
    e[k] = {std::cos(f.phi_rad), std::sin(f.phi_rad)};
    nrm[k] = {-e[k].y, e[k].x};
    double a = f.phi_rad;
    if (!first) a = prev + wrap_pi(a - prev);
    phi[k] = {a, 0.0};
    prev = a;
    first = false;
    use[k] = !f.partial && !f.inconsistent;
    try {
      L_px[k] =
          norm(to_pixel(cal, pos[k] + (0.5 * L) * e[k]) - to_pixel(cal, pos[k] - (0.5 * L) * e[k]));
    } catch (const std::exception&) {
    }
  }
  std::vector<double> r_a, r_c, r_p;
  std::vector<char> ok_a, ok_c, ok_p;
  const double s_a = residual_scatter(fr, pos, e, use, r_a, ok_a),
               s_c = residual_scatter(fr, pos, nrm, use, r_c, ok_c),
               s_p = residual_scatter(fr, phi, ex, use, r_p, ok_p);
  for (long i = 0; i < n; ++i) {
    TrackedFrame& f = fr[static_cast<size_t>(i)];
    const size_t k = static_cast<size_t>(i);
    if (!(f.quality > 0)) {
      f.sigma_along_m = f.sigma_cross_m = f.sigma_phi_rad = kNaN;
      continue;
    }
    auto measured = [](double floor_px, double v_px) {
      return std::isfinite(v_px) && v_px > floor_px ? v_px : floor_px;
    };
    const SystematicPx got = k < sys.size() ? sys[k] : SystematicPx{};
    const double sys_a_px = measured(kSysAlong_px, got.along_px),
                 sys_c_px = measured(kSysCross_px, got.cross_px),
                 sys_p_px = measured(kSysPhi_px, got.phi_px);
    const double lpx = std::isfinite(L_px[k]) && L_px[k] > 1.0 ? L_px[k] : 1.0;
    const double m_px = L / lpx;  // metres per pixel along the javelin
    auto one = [&](double s, double sys_px, double fallback_px, double scale, double r, bool ok) {
      double sg =
          std::isfinite(s) ? std::hypot(s / kLeverage, sys_px * scale) : fallback_px * scale;
      if (ok && std::isfinite(s) && std::fabs(r) > kOutlier * s) sg = std::hypot(sg, r);
      if (f.partial) sg *= kPartialFactor;
      return std::max(sg, 1e-6 * scale);
    };
    f.sigma_along_m = one(s_a, sys_a_px, kFallbackAlong_px, m_px, r_a[k], ok_a[k]);
    // An inconsistent frame: one end may be off by as much as the length is, and the frame is
    // placed from one end or the midpoint; half the length's deviation is its scale.
    if (f.inconsistent && std::isfinite(f.length_m))
      f.sigma_along_m = std::hypot(f.sigma_along_m, 0.5 * (f.length_m - L - ext_m));
    f.sigma_cross_m = one(s_c, sys_c_px, kFallbackCross_px, m_px, r_c[k], ok_c[k]);
    // Through a distorting lens the javelin's image is curved while the strip it is measured on
    // is straight: the image's sagitta (its middle's distance from the chord of its ends,
    // recorded pixels, from the lens model) is a cross-axis offset the scatter does not see.
    if (cal.lens.enabled) {
      try {
        const Vec2 a = to_pixel(cal, pos[k] - (0.5 * L) * e[k]),
                   b = to_pixel(cal, pos[k] + (0.5 * L) * e[k]), m = to_pixel(cal, pos[k]);
        const Vec2 ab = b - a;
        const double sag_px =
            std::fabs(ab.x * (m.y - a.y) - ab.y * (m.x - a.x)) / std::max(norm(ab), 1e-9);
        f.sigma_cross_m = std::hypot(f.sigma_cross_m, sag_px * m_px);
      } catch (const std::exception&) {
      }
    }
    f.sigma_phi_rad = one(s_p, sys_p_px, kFallbackPhi_px, 1.0 / lpx, r_p[k], ok_p[k]);
    // An inconsistent frame's attitude: at least the flagging threshold (kOutlier sds) off.
    // (Applied after the scatter's value; before, it was overwritten by it.)
    if (f.inconsistent && std::isfinite(s_p))
      f.sigma_phi_rad = std::hypot(f.sigma_phi_rad, kOutlier * s_p);
    // A frame of a faulty run, or flagged by another check: its residuals about the fit through
    // the frames 3-12 away are what the local scatter did not see (0 where it could not be made).
    if (k < runs.flagged.size() && (runs.flagged[k] || f.inconsistent)) {
      f.sigma_phi_rad = std::hypot(f.sigma_phi_rad, runs.phi_resid[k]);
      f.sigma_cross_m = std::hypot(f.sigma_cross_m, runs.cross_resid_m[k]);
    }
  }
}

}  // namespace turbojav::track_detail
