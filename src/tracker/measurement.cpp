// The sub-pixel measurement of a picked candidate: its axis from a weighted line fit to the
// cross-section centroids on a strip along it, and each end from the zero crossing of its flank
// in the along-axis profile (see measure()).
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "javelin_outline.hpp"
#include "silhouette_fit.hpp"
#include "track_passes.hpp"

namespace turbojav::track_detail {
namespace {

// The ends are measured on luma when its profile has at least this fraction of the colour
// distance's signal-to-noise ratio (each in its own noise units).
constexpr double kLumaSnrFraction = 0.5;

double bilinear(const cv::Mat& m, double x, double y, bool& inside) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) {
    inside = false;
    return 0.0;
  }
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// The end along the profile from index `from` (inside the body) walking with step `dir`.
// Returns the sub-sample position (index units) and the end's own level; cut if it runs off.
struct End {
  double pos = 0, level = 0;
  double flank = 0;  // flank width lev / |slope| [samples]
  bool cut = false, ok = false;
};
// Pass 1 of find_end(): the rough end, the last sample >= a quarter of the body level before the
// profile stays below it for more than 3 samples. False when the walk meets an invalid sample or
// runs off the profile (the end is cut).
bool rough_end(const std::vector<double>& P, const std::vector<char>& valid, long from, int dir,
               double body_level, long& last_high) {
  const long n = static_cast<long>(P.size());
  long k = from;
  last_high = from;
  for (; k >= 0 && k < n; k += dir) {
    if (!valid[static_cast<size_t>(k)]) return false;
    if (P[static_cast<size_t>(k)] >= 0.25 * body_level)
      last_high = k;
    else if (std::labs(k - last_high) > 3)
      break;
  }
  return !(k < 0 || k >= n);
}

// Pass 2 of find_end(): the end's own level. A tip of another colour, or a taper, has a level of
// its own below the body's: the flank of the end is the outermost rise, from the profile's foot
// to where that rise flattens (the smoothed slope falls below a quarter of its peak for two
// samples), whatever the body does further in. Without a clear plateau: the largest value within
// `window` samples inside the rough end.
double end_level(const std::vector<double>& P, const std::vector<char>& valid, long from, int dir,
                 long window, long last_high, double noise) {
  const long n = static_cast<long>(P.size());
  auto at = [&](long j) { return P[static_cast<size_t>(j)]; };
  double lev_window = 0;
  for (long j = last_high; std::labs(j - last_high) <= window && j >= 0 && j < n; j -= dir) {
    lev_window = std::max(lev_window, at(j));
    if (j == from) break;
  }
  double lev = lev_window;
  const double foot = std::max(2.0 * noise, 0.05 * lev_window);
  long kf = last_high;
  while (at(kf) >= foot && kf + dir >= 0 && kf + dir < n && valid[static_cast<size_t>(kf + dir)])
    kf += dir;
  auto smooth = [&](long j) {  // [1 2 1] / 4 with the profile's ends repeated
    const long a = std::clamp(j - 1, 0L, n - 1), b = std::clamp(j + 1, 0L, n - 1);
    return 0.25 * at(a) + 0.5 * at(std::clamp(j, 0L, n - 1)) + 0.25 * at(b);
  };
  double gmax = 0, peak_lev = 0;
  int low = 0;
  bool plateau = false;
  for (long j = kf; std::labs(j - kf) <= std::labs(kf - last_high) + window; j -= dir) {
    if (j - dir < 1 || j - dir >= n - 1 || j == from) break;
    const double g = 0.5 * (smooth(j - dir) - smooth(j + dir));  // slope inward
    peak_lev = std::max(peak_lev, at(j));
    if (g > gmax) {
      gmax = g;
      low = 0;
    } else if (gmax > 0 && g < 0.25 * gmax) {
      if (++low >= 2) {
        plateau = true;
        break;
      }
    } else {
      low = 0;
    }
  }
  // Only a clear plateau: well above the noise, a sizeable part of the level further in, and
  // an end region resolved by enough samples for a slope (not on a javelin of a few pixels).
  if (plateau && window >= 12 && peak_lev > 10.0 * noise && peak_lev >= 0.35 * lev_window)
    lev = peak_lev;
  return lev;
}

// Pass 3 of find_end(): the outer flank, from the outermost sample >= 0.6 lev (khi) to the first
// one below lo (klo). False when the flank runs into an invalid sample or off the profile.
bool outer_flank(const std::vector<double>& P, const std::vector<char>& valid, long from, int dir,
                 long window, long last_high, double lev, double noise, long& khi, long& klo) {
  const long n = static_cast<long>(P.size());
  auto at = [&](long j) { return P[static_cast<size_t>(j)]; };
  const double hi = 0.6 * lev, lo = std::max(0.15 * lev, 2.0 * noise);
  khi = last_high;
  for (long j = last_high; std::labs(j - last_high) <= window && j >= 0 && j < n; j -= dir) {
    if (at(j) >= hi) {
      khi = j;
      break;
    }
    if (j == from) break;
  }
  klo = khi;
  while (at(klo) >= lo) {
    if (klo + dir < 0 || klo + dir >= n || !valid[static_cast<size_t>(klo + dir)]) return false;
    klo += dir;
  }
  return true;
}

// Pass 4 of find_end(): least-squares line through the flank samples khi..klo; the end is its
// zero crossing, kept within the sampled flank (a flat flank would run away). Sets e.pos and
// e.flank.
void flank_zero_crossing(const std::vector<double>& P, int dir, long khi, long klo, double lev,
                         End& e) {
  double sw = 0, ss = 0, sp = 0, sss = 0, ssp = 0;
  for (long j = khi;; j += dir) {
    const double s = static_cast<double>(j), p = P[static_cast<size_t>(j)];
    sw += 1;
    ss += s;
    sp += p;
    sss += s * s;
    ssp += s * p;
    if (j == klo) break;
  }
  double pos = static_cast<double>(klo);
  const double den = sw * sss - ss * ss;
  if (sw >= 2 && std::fabs(den) > 1e-12) {
    const double b = (sw * ssp - ss * sp) / den, a = (sp - b * ss) / sw;
    if (std::fabs(b) > 1e-12) {
      pos = -a / b;
      e.flank = lev / std::fabs(b);
    }
    const double b1 = static_cast<double>(std::min(khi, klo)),
                 b2 = static_cast<double>(std::max(khi, klo));
    pos = std::clamp(pos, b1, b2);
  }
  if (!(e.flank > 0)) e.flank = static_cast<double>(std::labs(klo - khi)) / 0.45;
  e.pos = pos;
}

End find_end(const std::vector<double>& P, const std::vector<char>& valid, long from, int dir,
             long window, double body_level, double noise) {
  End e;
  long last_high = from;
  if (!rough_end(P, valid, from, dir, body_level, last_high)) {
    e.cut = true;
    return e;
  }
  const double lev = end_level(P, valid, from, dir, window, last_high, noise);
  long khi = last_high, klo = last_high;
  if (!outer_flank(P, valid, from, dir, window, last_high, lev, noise, khi, klo)) {
    e.cut = true;
    return e;
  }
  flank_zero_crossing(P, dir, khi, klo, lev, e);
  e.level = lev;
  e.ok = true;
  return e;
}

constexpr double kStep = 0.5;  // sampling step of the strip along and across the axis [px]
// Cap of a cross-section sample's weight in the centroid, as a fraction of the section's peak
// (1 = the plain D-weighted centroid of before; 0.5: the half-maximum level of the edges).
constexpr double kCentroidClip = 0.5;

// One sampling of the strip along the current axis: the along-axis profile P (D above the
// background, summed across), its validity, and each cross-section's centre tc and weight.
struct Strip {
  // tc: each section's centre with weights capped at kCentroidClip of its peak; tc_low: the
  // same with the cap halved (the centre's sensitivity to the cap, see cross_systematics()).
  std::vector<double> P, tc, wsum, tc_low;
  std::vector<char> valid;
  double s0 = 0;  // axis coordinate of sample 0 [px]
  long ns = 0;
};

// Pass: sample the strip of half-width hw around the axis c + s d (crop coordinates, org the
// crop's origin in the frame), from ext before s_a to ext beyond s_b.
Strip sample_strip(const cv::Mat& D, Vec2 c, Vec2 d, Vec2 org, double s_a, double s_b, double hw,
                   double ext, double b0, double sig, int frame_w, int frame_h) {
  Strip st_;
  const Vec2 nrm{-d.y, d.x};
  st_.s0 = s_a - ext;
  const double s0 = st_.s0;
  const long ns = static_cast<long>((s_b - s_a + 2 * ext) / kStep) + 1;
  const long nt = static_cast<long>(2 * hw / kStep) + 1;
  st_.ns = ns;
  auto& P = st_.P;
  auto& valid = st_.valid;
  P.assign(static_cast<size_t>(ns), 0.0);
  valid.assign(static_cast<size_t>(ns), 1);
  st_.tc.assign(static_cast<size_t>(ns), 0.0);
  st_.wsum.assign(static_cast<size_t>(ns), 0.0);
  st_.tc_low.assign(static_cast<size_t>(ns), 0.0);
  auto& tc = st_.tc;
  auto& wsum = st_.wsum;
  std::vector<double> cross(static_cast<size_t>(nt));  // one cross-section's D above the noise
                                                       // (-1: outside)
  for (long i = 0; i < ns; ++i) {
    const double s = s0 + kStep * i;
    double sum = 0, sw = 0, st = 0;
    // A sample is valid when its axis point is inside the image (1 px margin); points of the
    // strip outside the image or the crop contribute nothing.
    const Vec2 pa = c + s * d + org;
    if (pa.x < 1 || pa.y < 1 || pa.x > frame_w - 2 || pa.y > frame_h - 2)
      valid[static_cast<size_t>(i)] = 0;
    // The cross-section's centre: the centroid of D above the noise, each sample's weight
    // capped at kCentroidClip of the section's peak, so the centre is set by where the two
    // edges rise rather than by the contrast inside the silhouette (a tube lit from one side,
    // a dark half against a bright pole: the plain centroid leaned toward the darker half).
    double peak = 0;
    for (long j = 0; j < nt; ++j) {
      const double t = -hw + kStep * j;
      const Vec2 p = c + s * d + t * nrm;
      bool inside = true;
      const double v = bilinear(D, p.x, p.y, inside);
      cross[static_cast<size_t>(j)] = inside ? std::max(0.0, v - b0 - 2.0 * sig) : -1.0;
      if (!inside) continue;
      sum += v - b0;
      peak = std::max(peak, cross[static_cast<size_t>(j)]);
    }
    const double cap = kCentroidClip * peak;
    double lw = 0, lt = 0;  // the same at half the cap (tc_low)
    for (long j = 0; j < nt; ++j) {
      const double v = cross[static_cast<size_t>(j)];
      if (!(v > 0) || !(cap > 0)) continue;
      const double t = -hw + kStep * j, w = std::min(v, cap), wl = std::min(v, 0.5 * cap);
      sw += w;
      st += w * t;
      lw += wl;
      lt += wl * t;
    }
    st_.tc_low[static_cast<size_t>(i)] = lw > 0 ? lt / lw : 0.0;
    P[static_cast<size_t>(i)] = sum * kStep;
    wsum[static_cast<size_t>(i)] = sw;
    tc[static_cast<size_t>(i)] = sw > 0 ? st / sw : 0.0;
  }
  return st_;
}

// Pass: the axis correction t = a + b s from the cross-section centres over the interior of the
// silhouette. Weighted line fit made robust by iteratively reweighted least squares (Tukey's
// biweight, c = 4.685 robust sds of the centroids about the line, that sd at least
// kMinCentroidSd_px): a cross-section pulled aside by clutter (foliage behind the fins that the
// background does not fully remove) would otherwise tilt the axis. kIrls rounds after the plain
// fit. Returns false when no line could be fitted.
bool fit_axis_correction(const Strip& sp, double s_a, double s_b, double& a, double& b) {
  constexpr int kIrls = 3;
  constexpr double kTukey = 4.685, kMinCentroidSd_px = 0.25;
  const long ns = sp.ns;
  const double s0 = sp.s0;
  const auto& valid = sp.valid;
  const auto& wsum = sp.wsum;
  const auto& tc = sp.tc;
  const double len = s_b - s_a;
  std::vector<double> rw(static_cast<size_t>(ns), 1.0);
  a = 0;
  b = 0;
  bool fitted = false;
  for (int round = 0; round <= kIrls; ++round) {
    double W = 0, Ss = 0, St = 0, Sss = 0, Sst = 0;
    for (long i = 0; i < ns; ++i) {
      const double s = s0 + kStep * i;
      if (s < s_a + 0.1 * len || s > s_b - 0.1 * len || !valid[static_cast<size_t>(i)]) continue;
      const double w = wsum[static_cast<size_t>(i)] * rw[static_cast<size_t>(i)];
      W += w;
      Ss += w * s;
      St += w * tc[static_cast<size_t>(i)];
      Sss += w * s * s;
      Sst += w * s * tc[static_cast<size_t>(i)];
    }
    const double den = W * Sss - Ss * Ss;
    if (!(W > 0) || std::fabs(den) < 1e-12) break;
    b = (W * Sst - Ss * St) / den;
    a = (St - b * Ss) / W;
    fitted = true;
    if (round == kIrls) break;
    std::vector<double> ar;
    for (long i = 0; i < ns; ++i) {
      const double s = s0 + kStep * i;
      if (s < s_a + 0.1 * len || s > s_b - 0.1 * len || !valid[static_cast<size_t>(i)] ||
          !(wsum[static_cast<size_t>(i)] > 0))
        continue;
      ar.push_back(std::fabs(tc[static_cast<size_t>(i)] - a - b * s));
    }
    if (ar.size() < 5) break;
    const double cut = kTukey * std::max(1.4826 * upper_median(ar), kMinCentroidSd_px);
    for (long i = 0; i < ns; ++i) {
      const double u = (tc[static_cast<size_t>(i)] - a - b * (s0 + kStep * i)) / cut;
      rw[static_cast<size_t>(i)] = std::fabs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
    }
  }
  return fitted;
}

// The systematic parts of the frame's cross-axis and attitude sigmas [px], measured on the final
// strip (issue #15: the sigma must come from the frame, not a constant fitted to one renderer).
// Both from the cross-section centres over the interior (as fit_axis_correction), about the
// robust line through them:
// - across: the centre's sensitivity to its own weighting. A section whose contrast is not
//   symmetric about the axis (a tube lit from above, its dark half against a dark background)
//   moves its centre when the cap on the weights changes; the median over the sections of
//   (centre at half the cap) - (centre at the cap), times kCapGain, is taken as the offset
//   the edges cannot resolve. On the alt_render release clips of seeds 61 and 67 the needed
//   systematic part (for z = 1 per clip) was 2-4.5 x this median where it is large (evening,
//   woods: median 0.06-0.15 px, cross-axis mean +0.21..+0.38 px); kCapGain = 2 (3: jav_render's
//   pooled z across 0.67, 2.5: 0.68; 2: 0.70 and alt_render's 1.43) is the largest that keeps
//   the pooled z of both renderers' development clips in [0.7, 1.5] (README). jav_render's
//   javelin, evenly shaded, measures 0.00-0.02 px (most frames at the 0.05 px floor).
// - attitude: the robust sd of the centres about the line, kSlopeGain x (the slope's sd over the
//   length for residuals correlated over ~2.4 px: sqrt(12 / N_eff) / 0.8 with N_eff = 0.8 L /
//   2.4 px sections; the point spread of ~1.5 px and the half-pixel samples that share pixels).
//   Random noise in the centres is also in the frame-to-frame scatter; only a residual that
//   exceeds the 0.2 px floor of assign_sigmas() counts. The gain, as the correlation length,
//   is set from the development clips: 1.0 (residuals correlated over a tube's diameter) gave
//   pooled z 1.16 on alt_render but 0.62 on jav_render, 0.6 gives 1.41 and 0.71.
void cross_systematics(const Strip& sp, double s_a, double s_b, Measure& m) {
  constexpr double kCapGain = 2.0, kSlopeGain = 0.6;
  double a = 0, b = 0;
  if (!fit_axis_correction(sp, s_a, s_b, a, b)) return;
  const double len = s_b - s_a;
  std::vector<double> res, shift;
  for (long i = 0; i < sp.ns; ++i) {
    const double s = sp.s0 + kStep * i;
    if (s < s_a + 0.1 * len || s > s_b - 0.1 * len || !sp.valid[static_cast<size_t>(i)] ||
        !(sp.wsum[static_cast<size_t>(i)] > 0))
      continue;
    res.push_back(std::fabs(sp.tc[static_cast<size_t>(i)] - a - b * s));
    shift.push_back(sp.tc_low[static_cast<size_t>(i)] - sp.tc[static_cast<size_t>(i)]);
  }
  if (res.size() < 5) return;
  m.sys.cross_px = kCapGain * std::fabs(upper_median(shift));
  m.sys.phi_px = kSlopeGain * 1.4826 * upper_median(res);
}

// The measured frame's axis and profile, kept for the silhouette fit (refit_ends()); m.ok.
void keep_profile(Strip&& sp, Vec2 c, Vec2 d, Vec2 org, Measure& m) {
  m.d_px = d;
  m.profile = std::move(sp.P);
  m.prof_valid = std::move(sp.valid);
  m.prof_s0 = sp.s0;
  m.prof_origin = org + c;
  m.ok = true;
}

// Pass: the two ends from the final profile (body level, find_end each way) into m; m.ok only
// when the body stands clear of the noise and at least one end is not cut.
void measure_ends(Strip&& sp, Vec2 c, Vec2 d, Vec2 org, double s_a, double s_b, double L_px,
                  double hw, double sig, Measure& m) {
  auto& P = sp.P;
  auto& valid = sp.valid;
  const double s0 = sp.s0;
  // Noise of one profile sample: sigma of D times sqrt(samples across), with the correlation of
  // bilinear half-pixel sampling (about 2 samples per independent pixel).
  const double noise = sig * std::sqrt(2.0 * hw / 1.0) * 1.0;
  const long ns = static_cast<long>(P.size());
  // Body level: median of the profile over the middle half of the region's extent.
  std::vector<double> mid;
  const long ia = static_cast<long>((s_a - s0) / kStep), ib = static_cast<long>((s_b - s0) / kStep);
  for (long i = ia + (ib - ia) / 4; i <= ib - (ib - ia) / 4; ++i)
    if (i >= 0 && i < ns && valid[static_cast<size_t>(i)]) mid.push_back(P[static_cast<size_t>(i)]);
  if (mid.size() < 3) return;
  std::nth_element(mid.begin(), mid.begin() + static_cast<long>(mid.size() / 2), mid.end());
  const double body = mid[mid.size() / 2];
  if (!(body > 3.0 * noise)) return;
  const long centre = (ia + ib) / 2;
  const long window = static_cast<long>(0.15 * L_px / kStep) + 2;
  const End eb = find_end(P, valid, centre, +1, window, body, noise);
  const End ea = find_end(P, valid, centre, -1, window, body, noise);
  m.cut_a = ea.cut || !ea.ok;
  m.cut_b = eb.cut || !eb.ok;
  if (m.cut_a && m.cut_b) return;
  // A cut end is put at the last valid sample, so that a -> b still runs along the axis.
  auto last_valid = [&](int dir) {
    long j = centre;
    while (j + dir >= 0 && j + dir < ns && valid[static_cast<size_t>(j + dir)]) j += dir;
    return static_cast<double>(j);
  };
  // The zero crossings; the blur correction (see apply_blur_correction) is applied once every
  // frame is measured, with the blur width of the frames around this one.
  const double pa = m.cut_a ? last_valid(-1) : ea.pos, pb = m.cut_b ? last_valid(+1) : eb.pos;
  m.end_a = org + c + (s0 + kStep * pa) * d;
  m.end_b = org + c + (s0 + kStep * pb) * d;
  m.level_a = ea.level;
  m.level_b = eb.level;
  m.flank_a_px = kStep * ea.flank;
  m.flank_b_px = kStep * eb.flank;
  m.snr = body / std::max(noise, 1e-9);
  keep_profile(std::move(sp), c, d, org, m);
}

// Pass: the ends of an assembled candidate (a tip and fins whose tube has the background's
// colour, fill_gaps()) from the region's extent; the profile is kept for the silhouette fit,
// which alone confirms the frame (drop_unconfirmed()). m.ok unless both ends are off the image
// or neither shows above the noise.
void measure_assembled_ends(Strip&& sp, Vec2 c, Vec2 d, Vec2 org, double s_a, double s_b,
                            double L_px, double hw, double sig, Measure& m) {
  const double noise = sig * std::sqrt(2.0 * hw);  // as measure_ends()
  const long ns = static_cast<long>(sp.P.size());
  auto index = [&](double s) {
    return std::clamp(static_cast<long>(std::lround((s - sp.s0) / kStep)), 0L, ns - 1);
  };
  // Each end's level: the profile's peak within 0.15 L of it, inward.
  auto level = [&](double s_end, double dir) {
    double peak = 0;
    const long i0 = index(s_end), i1 = index(s_end + dir * 0.15 * L_px);
    for (long i = std::min(i0, i1); i <= std::max(i0, i1); ++i)
      if (sp.valid[static_cast<size_t>(i)]) peak = std::max(peak, sp.P[static_cast<size_t>(i)]);
    return peak;
  };
  m.cut_a = !sp.valid[static_cast<size_t>(index(s_a))];
  m.cut_b = !sp.valid[static_cast<size_t>(index(s_b))];
  m.level_a = level(s_a, +1);
  m.level_b = level(s_b, -1);
  if ((m.cut_a && m.cut_b) || !(std::max(m.level_a, m.level_b) > 3.0 * noise)) return;
  m.end_a = org + c + s_a * d;
  m.end_b = org + c + s_b * d;
  m.flank_a_px = m.flank_b_px = 1.0;  // no flank measured; the fit sets the blur
  m.snr = std::min(m.level_a, m.level_b) / std::max(noise, 1e-9);
  keep_profile(std::move(sp), c, d, org, m);
}

Measure measure(const Candidate& cd, const cv::Mat& D, double L_px, int frame_w, int frame_h) {
  Measure m;
  // Local background level and noise of D in the crop.
  const auto [b0, sig] = robust_stats(D);
  Vec2 c = cd.c_px - Vec2{static_cast<double>(cd.origin.x), static_cast<double>(cd.origin.y)};
  Vec2 d = cd.d_px;
  double s_a = cd.s_min, s_b = cd.s_max;
  const double hw = 0.15 * L_px + 3.0;  // half-width of the strip [px]
  const double ext = 0.3 * L_px + 6.0;  // extra length beyond the region's extent [px]
  const Vec2 org{static_cast<double>(cd.origin.x), static_cast<double>(cd.origin.y)};
  // Three samplings, the axis corrected after the first two (the ends use the last).
  Strip sp;
  // An assembled candidate has no tube to correct its axis by: the axis through its blobs.
  for (int iter = cd.assembled ? 2 : 0; iter < 3; ++iter) {
    sp = sample_strip(D, c, d, org, s_a, s_b, hw, ext, b0, sig, frame_w, frame_h);
    if (iter == 2) break;
    double a = 0, b = 0;
    if (!fit_axis_correction(sp, s_a, s_b, a, b)) break;
    const Vec2 nrm{-d.y, d.x};
    c = c + a * nrm;
    const double ang = std::atan(b);
    d = Vec2{d.x * std::cos(ang) - d.y * std::sin(ang), d.x * std::sin(ang) + d.y * std::cos(ang)};
  }
  if (cd.assembled) {
    measure_assembled_ends(std::move(sp), c, d, org, s_a, s_b, L_px, hw, sig, m);
    return m;
  }
  cross_systematics(sp, s_a, s_b, m);
  measure_ends(std::move(sp), c, d, org, s_a, s_b, L_px, hw, sig, m);
  return m;
}

// The zero crossing of a flank is the true end for a tapered end (the tip), but lies half the
// blur width w outward for a sharp end (the fins' trailing edge), whose flank width is w itself.
// Each end is moved inward by (w / 2) (w / flank)^2: w / 2 for a sharp end, next to nothing for
// a taper much longer than w. w (motion blur, optics, anti-aliasing) is common to both ends: the
// frame's narrower flank, but at most kMaxBlurRatio times the median of the narrower flanks of
// the complete silhouettes within +-kBlurHalfWindow frames (at least one pixel). Before, the
// frame's own narrower flank was used as it was: a frame whose sharp end was lost in clutter
// (its flank wide) had its tapered tip taken for the sharp end and moved in by half the taper
// (4-5 px on the release tree line clip), and a frame with one end cut by the border used its
// one flank, sharp or not.
// Only silhouettes of about the clip's usual length count (within kLengthTolerance of L of the
// median length): one whose end was lost in clutter is short, and its flanks do not measure w.
void apply_blur_correction(std::vector<Raw>& raw, const Calibration& cal, double L) {
  constexpr long kBlurHalfWindow = 6;
  constexpr double kMinBlur_px = 1.0, kLengthTolerance = 0.05;
  // The frame's own narrower flank is kept (its sub-pixel sampling phase is the same as its
  // zero crossings') unless it is wider than kMaxBlurRatio times its neighbours' w: the blur
  // (fixed exposure, slowly changing speed) does not change by half from one frame to the next.
  constexpr double kMaxBlurRatio = 1.5;
  const long n = static_cast<long>(raw.size());
  std::vector<double> narrow(static_cast<size_t>(n), kNaN), len(static_cast<size_t>(n), kNaN);
  for (long i = 0; i < n; ++i) {
    const Raw& r = raw[static_cast<size_t>(i)];
    if (!r.ok || r.m.cut_a || r.m.cut_b) continue;
    try {
      len[static_cast<size_t>(i)] = norm(to_world(cal, r.m.end_b) - to_world(cal, r.m.end_a));
    } catch (const std::exception&) {
    }
  }
  std::vector<double> lens;
  for (double l : len)
    if (std::isfinite(l)) lens.push_back(l);
  const double len_med = upper_median(lens);
  for (long i = 0; i < n; ++i) {
    const Measure& m = raw[static_cast<size_t>(i)].m;
    if (std::isfinite(len[static_cast<size_t>(i)]) &&
        std::fabs(len[static_cast<size_t>(i)] - len_med) <= kLengthTolerance * L)
      narrow[static_cast<size_t>(i)] = std::min(m.flank_a_px, m.flank_b_px);
  }
  for (long i = 0; i < n; ++i) {
    Raw& r = raw[static_cast<size_t>(i)];
    if (!r.ok) continue;
    std::vector<double> near;
    for (long j = std::max(0L, i - kBlurHalfWindow); j <= std::min(n - 1, i + kBlurHalfWindow); ++j)
      if (std::isfinite(narrow[static_cast<size_t>(j)]))
        near.push_back(narrow[static_cast<size_t>(j)]);
    const double w_near = upper_median(near);
    double w = r.m.cut_a   ? r.m.flank_b_px
               : r.m.cut_b ? r.m.flank_a_px
                           : std::min(r.m.flank_a_px, r.m.flank_b_px);
    if (std::isfinite(w_near)) w = std::min(w, kMaxBlurRatio * w_near);
    w = std::max(w, kMinBlur_px);
    auto corr = [&](double flank) { return 0.5 * w * std::pow(w / std::max(flank, w), 2); };
    if (!r.m.cut_a) r.m.end_a = r.m.end_a + corr(r.m.flank_a_px) * r.m.d_px;
    if (!r.m.cut_b) r.m.end_b = r.m.end_b - corr(r.m.flank_b_px) * r.m.d_px;
  }
}

}  // namespace

std::vector<Raw> measure_picked(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                                const Calibration& cal, double L, int width_px, int height_px) {
  const long nframes = static_cast<long>(fr.size());
  std::vector<Raw> raw(static_cast<size_t>(nframes));
  for (long i = 0; i < nframes; ++i) {
    const int p = pick[static_cast<size_t>(i)];
    if (p < 0) continue;
    const Candidate& cd = fr[static_cast<size_t>(i)].cands[static_cast<size_t>(p)];
    const double L_px = cd.length_px(L);
    Raw r;
    // Whether the frame has a usable silhouette is decided on the colour distance (what it was
    // detected on); its ends are then measured on luma (full resolution in the codec) unless the
    // javelin's luma contrast is too weak (e.g. a grey-on-grey or isoluminant look).
    const Measure mc = measure(cd, cd.crop, std::max(L_px, 8.0), width_px, height_px);
    if (!mc.ok) continue;
    const Measure my = measure(cd, cd.crop_y, std::max(L_px, 8.0), width_px, height_px);
    r.m = my.ok && my.snr >= kLumaSnrFraction * mc.snr ? my : mc;
    r.m.snr = mc.snr;  // quality from the detection signal
    r.ok = true;
    r.guided = cd.guided;
    raw[static_cast<size_t>(i)] = r;
  }
  apply_blur_correction(raw, cal, L);
  for (long i = 0; i < nframes; ++i) {
    Raw& r = raw[static_cast<size_t>(i)];
    if (!r.ok) continue;
    r.ok = false;
    try {
      r.wa = to_world(cal, r.m.end_a);
      r.wb = to_world(cal, r.m.end_b);
    } catch (const std::exception&) {
      continue;
    }
    r.ok = std::isfinite(r.wa.x) && std::isfinite(r.wa.y) && std::isfinite(r.wb.x) &&
           std::isfinite(r.wb.y);
    // A silhouette cut by the border must still show half the javelin for a usable axis.
    if (r.ok && (r.m.cut_a || r.m.cut_b) && norm(r.wb - r.wa) < 0.5 * L) r.ok = false;
  }
  return raw;
}

namespace {
// Margin around a fitted edge that must be on valid profile samples [px].
constexpr double kEdgeMargin_px = 1.0;

// Whether the profile samples over s in [s_lo, s_hi] (px along d_px from prof_origin) all exist
// and are valid (inside the image).
bool edge_in_view(const Measure& m, double s_lo, double s_hi) {
  const long n = static_cast<long>(m.profile.size());
  const long i0 = static_cast<long>(std::floor((s_lo - m.prof_s0) / kStep)),
             i1 = static_cast<long>(std::ceil((s_hi - m.prof_s0) / kStep));
  if (i0 < 0 || i1 >= n) return false;
  for (long i = i0; i <= i1; ++i)
    if (!m.prof_valid[static_cast<size_t>(i)]) return false;
  return true;
}

// The moved image ends of r in the world; r.ok cleared when the calibration throws or gives a
// non-finite point. False only when it threw (the caller skips the frame).
bool ends_to_world(const Calibration& cal, Raw& r) {
  try {
    r.wa = to_world(cal, r.m.end_a);
    r.wb = to_world(cal, r.m.end_b);
  } catch (const std::exception&) {
    r.ok = false;
    return false;
  }
  if (!(std::isfinite(r.wa.x) && std::isfinite(r.wa.y) && std::isfinite(r.wb.x) &&
        std::isfinite(r.wb.y)))
    r.ok = false;
  return true;
}
// The along-axis motion per frame [px] of each frame with have[i]: from the flank ends of the
// nearest found frames within 3 on either side (an end seen in both frames); NaN where none.
std::vector<double> along_motion(const std::vector<Raw>& raw, const std::vector<char>& have) {
  const long n = static_cast<long>(raw.size());
  std::vector<double> motion(static_cast<size_t>(n), kNaN);
  for (long i = 0; i < n; ++i) {
    if (!have[static_cast<size_t>(i)]) continue;
    const Measure& m = raw[static_cast<size_t>(i)].m;
    auto end_motion = [&](long j, long k) {  // along-axis motion per frame between j < k
      const Measure& mj = raw[static_cast<size_t>(j)].m;
      const Measure& mk = raw[static_cast<size_t>(k)].m;
      Vec2 dj;
      if (!mj.cut_b && !mk.cut_b)
        dj = mk.end_b - mj.end_b;
      else if (!mj.cut_a && !mk.cut_a)
        dj = mk.end_a - mj.end_a;
      else
        return kNaN;
      return std::fabs(dot(dj, m.d_px)) / static_cast<double>(k - j);
    };
    long jp = -1, jn = -1;
    for (long j = i - 1; j >= std::max(0L, i - 3); --j)
      if (raw[static_cast<size_t>(j)].ok) {
        jp = j;
        break;
      }
    for (long j = i + 1; j <= std::min(n - 1, i + 3); ++j)
      if (raw[static_cast<size_t>(j)].ok) {
        jn = j;
        break;
      }
    const double v = jp >= 0 && jn >= 0 ? end_motion(jp, jn)
                     : jp >= 0          ? end_motion(jp, i)
                     : jn >= 0          ? end_motion(i, jn)
                                        : kNaN;
    motion[static_cast<size_t>(i)] = v;
  }
  return motion;
}

// The clip's exposure as blur = b0 + rho x motion (refit_ends); rho NaN when fewer than 5 frames
// have a free fit and a motion above 0.2 px; b_med the median fitted blur.
struct ClipBlur {
  double rho = kNaN, b0 = 0.0, b_med = kNaN;
};
ClipBlur clip_blur(const std::vector<double>& motion, const std::vector<SilhouetteFitResult>& first) {
  const long n = static_cast<long>(motion.size());
  std::vector<double> bx, by;
  for (long i = 0; i < n; ++i) {
    const auto& f = first[static_cast<size_t>(i)];
    if (f.ok && std::isfinite(motion[static_cast<size_t>(i)]) &&
        motion[static_cast<size_t>(i)] > 0.2) {
      bx.push_back(motion[static_cast<size_t>(i)]);
      by.push_back(f.blur_px);
    }
  }
  ClipBlur cb;
  double& rho = cb.rho;
  double& b0 = cb.b0;
  double& b_med = cb.b_med;
  if (bx.size() >= 5) {
    std::vector<double> ratio(bx.size());
    for (size_t j = 0; j < bx.size(); ++j) ratio[j] = by[j] / bx[j];
    rho = upper_median(ratio);
    b_med = upper_median(by);
    std::vector<double> sx = bx;
    std::sort(sx.begin(), sx.end());
    const double q1 = sx[sx.size() / 4], q3 = sx[3 * sx.size() / 4], med = sx[sx.size() / 2];
    if (q3 - q1 > 0.2 * med) {
      // Robust line by iteratively reweighted least squares, from the median ratio.
      double a0 = 0, a1 = rho;
      for (int round = 0; round < 5; ++round) {
        std::vector<double> res(bx.size());
        for (size_t j = 0; j < bx.size(); ++j) res[j] = std::fabs(by[j] - a0 - a1 * bx[j]);
        const double sc = 4.685 * std::max(1.4826 * upper_median(res), 0.05);
        double W = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
        for (size_t j = 0; j < bx.size(); ++j) {
          const double u = res[j] / sc, w = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
          W += w;
          Sx += w * bx[j];
          Sy += w * by[j];
          Sxx += w * bx[j] * bx[j];
          Sxy += w * bx[j] * by[j];
        }
        const double den = W * Sxx - Sx * Sx;
        if (!(W > 0) || !(std::fabs(den) > 1e-12)) break;
        a1 = (W * Sxy - Sx * Sy) / den;
        a0 = (Sy - a1 * Sx) / W;
      }
      if (std::isfinite(a0) && std::isfinite(a1) && a1 >= 0) {
        b0 = a0;
        rho = a1;
      }
    }
  }
  return cb;
}

// A frame the outline does not describe (clutter across the javelin, misfit above kMaxMisfit
// of refit_ends) keeps its flank ends, moved by the clip's median offset of the flank ends from
// the fitted ones (each end, at least kMinOffsetFrames frames), so that its ends have the same
// reference as the fitted frames' (a faint tip the flanks find 3-4 px inside).
void shift_unfitted(std::vector<Raw>& raw, const Calibration& cal, const std::vector<char>& fitted,
                    const std::vector<double>& off_tip, const std::vector<double>& off_tail) {
  const long n = static_cast<long>(raw.size());
  constexpr size_t kMinOffsetFrames = 5;
  const double d_tip = off_tip.size() >= kMinOffsetFrames ? upper_median(off_tip) : 0.0,
               d_tail = off_tail.size() >= kMinOffsetFrames ? upper_median(off_tail) : 0.0;
  for (long i = 0; i < n; ++i) {
    Raw& r = raw[static_cast<size_t>(i)];
    if (!r.ok || fitted[static_cast<size_t>(i)] || (d_tip == 0.0 && d_tail == 0.0)) continue;
    Measure& m = r.m;
    const Vec2 ab = m.end_b - m.end_a;
    if (!(norm(ab) > 1e-9)) continue;
    const Vec2 u_tip = (1.0 / norm(ab)) * ab;  // b is the tip (after orient())
    if (!m.cut_b) m.end_b = m.end_b - d_tip * u_tip;
    if (!m.cut_a) m.end_a = m.end_a + d_tail * u_tip;
    (void)ends_to_world(cal, r);
  }
}

}  // namespace

long refit_ends(std::vector<Raw>& raw, const Calibration& cal, const JavelinModel& jm) {
  // The length prior's 1-sigma: kLengthPriorRel of the length plus kLengthPriorAbs_px (the
  // world length is known; the image scale at the frame comes from the calibration, so what
  // remains is the outline's own approximation and sub-pixel sampling).
  constexpr double kLengthPriorRel = 0.01, kLengthPriorAbs_px = 0.2;
  // Fixed point spread: the pixel footprint (1 px box) and the bilinear sampling of the strip
  // (a triangle of sd 0.41 px) together have sd ~0.5 px, a box of 1.5-1.7 px; the codec and
  // the optics add a little, the fitted blur takes what is left.
  constexpr double kPsf_px = 1.5;
  // The blur prior of the second pass: kBlurPriorRel of the clip's prediction plus
  // kBlurPriorAbs_px.
  constexpr double kBlurPriorRel = 0.15, kBlurPriorAbs_px = 0.3;
  // A fit that moves the tip by more than this fraction of the length from where the flanks
  // put it has locked onto something else (clutter, a bird): the flank ends are kept.
  constexpr double kMaxShift = 0.25;
  // A frame whose residual rms exceeds this fraction of the fitted silhouette's peak is not
  // described by the outline (clutter or a tree line across the javelin, the background under
  // it wrong where it has just entered): it keeps its flank ends (see below). Measured misfits:
  // 0.004-0.03 on clean frames (release clips, the sample footage), 0.03-0.07 on the field dusk
  // clip (noise), 0.12-0.26 on the first frames of the release tree line and dusk clips of
  // seeds 9 and 31, whose fitted ends were 5-34 mm off.
  constexpr double kMaxMisfit = 0.1;
  const JavelinOutline ol = JavelinOutline::turbo_jav(jm);
  const double L = jm.length_m;
  const long n = static_cast<long>(raw.size());
  std::vector<SilhouetteFitInput> inputs(static_cast<size_t>(n));
  std::vector<char> have(static_cast<size_t>(n), 0);
  std::vector<SilhouetteFitResult> first(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i) {
    Raw& r = raw[static_cast<size_t>(i)];
    if (!r.ok || r.m.profile.empty() || (r.m.cut_a && r.m.cut_b)) continue;
    const Measure& m = r.m;
    const Vec2 d = m.d_px;
    auto s_of = [&](Vec2 p) { return dot(p - m.prof_origin, d); };
    double len_px = kNaN;
    try {
      const Vec2 e = (1.0 / std::max(norm(r.wb - r.wa), 1e-12)) * (r.wb - r.wa);
      const Vec2 w0 = m.cut_a ? r.wb - L * e : m.cut_b ? r.wa : 0.5 * (r.wa + r.wb) - (0.5 * L) * e;
      len_px = norm(to_pixel(cal, w0 + L * e) - to_pixel(cal, w0));
    } catch (const std::exception&) {
      continue;
    }
    if (!(len_px > 4)) continue;
    SilhouetteFitInput& in = inputs[static_cast<size_t>(i)];
    in.profile = m.profile;
    in.valid = m.prof_valid;
    in.s0_px = m.prof_s0;
    in.step_px = 0.5;
    const double sa = s_of(m.end_a), sb = s_of(m.end_b);
    in.tip_at_high_s = sb > sa;
    const double sg = in.tip_at_high_s ? 1.0 : -1.0;
    in.s_tip0_px = m.cut_a ? sb : m.cut_b ? sa + sg * len_px : 0.5 * (sa + sb) + 0.5 * sg * len_px;
    const double flank = m.cut_a   ? m.flank_b_px
                         : m.cut_b ? m.flank_a_px
                                   : std::min(m.flank_a_px, m.flank_b_px);
    in.blur0_px = std::max(0.3, flank - kPsf_px);
    in.length_prior_px = len_px;
    in.sigma_length_px = kLengthPriorRel * len_px + kLengthPriorAbs_px;
    in.psf_px = kPsf_px;
    in.window_margin_px = in.blur0_px + 0.1 * len_px + 4.0;
    // An end cut by the border: the fins are not all in view, their contrast is the tube's (with
    // a free one the first frames of release clips entering at the border were fitted 21-30 mm
    // off, sigma 2-4 mm: alt release woods and evening seed 83).
    in.free_fin_contrast = !m.cut_a && !m.cut_b;
    have[static_cast<size_t>(i)] = 1;
    // Pass 1: the blur free, no reweighting (only the clip's blur is taken from it).
    in.robust_rounds = 0;
    first[static_cast<size_t>(i)] = fit_silhouette(in, ol, jm.com_from_tip_m);
    in.robust_rounds = 2;
  }
  // The clip's blur: motion blur is the exposure times the motion along the axis, the same
  // exposure in every frame. The along-axis motion per frame from the flank ends of the frames
  // around (an end seen in both frames), then blur = b0 + rho * motion by a robust line fit
  // (Tukey's biweight) over the frames whose free fit worked; with little spread in the motion
  // (a release clip) rho = the median ratio and b0 = 0.
  const std::vector<double> motion = along_motion(raw, have);
  const ClipBlur cb = clip_blur(motion, first);
  const double rho = cb.rho, b0 = cb.b0, b_med = cb.b_med;
  long n_fitted = 0;
  // Flank ends minus fitted ends, outward along the axis [px], of the frames fitted (per end).
  std::vector<double> off_tip, off_tail;
  std::vector<char> fitted(static_cast<size_t>(n), 0);
  for (long i = 0; i < n; ++i) {
    if (!have[static_cast<size_t>(i)]) continue;
    Raw& r = raw[static_cast<size_t>(i)];
    Measure& m = r.m;
    SilhouetteFitInput& in = inputs[static_cast<size_t>(i)];
    const double sg = in.tip_at_high_s ? 1.0 : -1.0;
    const double s_flank = in.s_tip0_px;
    SilhouetteFitResult f = first[static_cast<size_t>(i)];
    // Pass 2: the blur held to the clip's exposure times this frame's motion.
    double b_pred = std::isfinite(rho) && std::isfinite(motion[static_cast<size_t>(i)])
                        ? b0 + rho * motion[static_cast<size_t>(i)]
                        : b_med;
    if (std::isfinite(b_pred)) {
      b_pred = std::max(b_pred, 0.05);
      in.blur_prior_px = b_pred;
      in.sigma_blur_px = kBlurPriorRel * b_pred + kBlurPriorAbs_px;
      in.blur0_px = b_pred;
      if (f.ok && std::fabs(f.s_tip_px - s_flank) <= kMaxShift * in.length_prior_px &&
          std::fabs(f.blur_px - b_pred) <= 3 * in.sigma_blur_px)
        in.s_tip0_px = f.s_tip_px;
      f = fit_silhouette(in, ol, jm.com_from_tip_m);
    }
    // Developer aid: TURBOJAV_TRACK_PROFILE=N prints frame N's profile and fitted model.
    if (const char* pf = std::getenv("TURBOJAV_TRACK_PROFILE"); pf && std::atol(pf) == i) {
      const std::vector<double> mod = silhouette_model(in, ol, f);
      std::fprintf(stderr,
                   "profile: ok %d s_tip %.3f len %.3f (prior %.3f) blur %.3f (prior %.3f) amp "
                   "%.1f %.1f %.1f %.1f fin %.1f\n",
                   f.ok, f.s_tip_px, f.length_px, in.length_prior_px, f.blur_px, in.blur_prior_px,
                   f.offset, f.amp_tip, f.amp_body, f.amp_trend, f.amp_fin);
      for (size_t j = 0; j < in.profile.size(); ++j)
        std::fprintf(stderr, "prof %.2f %.3f %.3f %d\n", in.s0_px + 0.5 * static_cast<double>(j),
                     in.profile[j], mod[j], in.valid[j]);
    }
    m.fit_misfit = f.misfit;
    // The along-axis systematic part: a misfit (residual rms / the silhouette's peak) at an edge
    // of width w = blur + point spread moves that edge by about misfit x w (the profile's slope
    // there is peak / w). Measured: 0.005-0.02 x 3-7 px = 0.02-0.13 px on jav_render (below
    // the 0.15 px floor of assign_sigmas()), 0.034-0.09 x 4.5-13 px = 0.17-1.1 px on
    // alt_render, whose fins (trapezoidal, spinning), rubber tip and unsharp mask the outline
    // does not model (README).
    // Also for a frame whose fit is rejected (misfit above kMaxMisfit): its flank ends are no
    // better than the outline describes its profile. The profile's own noise (1 / snr of the
    // silhouette's peak: the body level over one sample's noise, measure_ends()) is random and
    // already in the frame-to-frame scatter; only the misfit beyond it, in quadrature, counts
    // (without this, field dusk seed 47, snr ~10-20, had pooled z along 0.52).
    if (std::isfinite(f.misfit) && std::isfinite(f.blur_px) && f.blur_px >= 0) {
      const double noise_rel = m.snr > 0 ? 1.0 / m.snr : 0.0;
      m.sys.along_px = std::sqrt(std::max(0.0, f.misfit * f.misfit - noise_rel * noise_rel)) *
                       (f.blur_px + kPsf_px);
    }
    // A fit rejected for its shift or its misfit is a second estimate of the centre that the
    // kept flank ends may disagree with; either may be the one on clutter, so their disagreement
    // bounds the along part: half the shift (alt field overcast seed 79 frame 117: the flank
    // ends 190 mm off, the fit's tip 9+ px from theirs with misfit 0.03; the sigma had been
    // 4.6 mm).
    const double shift_px = std::fabs(f.s_tip_px - s_flank);
    if (!f.ok || shift_px > kMaxShift * in.length_prior_px || !(f.misfit <= kMaxMisfit)) {
      if (f.ok)
        m.sys.along_px = std::isfinite(m.sys.along_px) ? std::max(m.sys.along_px, 0.5 * shift_px)
                                                       : 0.5 * shift_px;
      continue;
    }
    // An end whose fitted edge (blur and point spread, +- kEdgeMargin_px) is not all on valid
    // samples lies on the border: not measured, cut (alt release woods and evening seed 83: the
    // tail at the left border in frames 0-2, not cut by the flanks, fitted 5-7 px outside the
    // image with a length 4 % long, the centre 21-30 mm off).
    const double half_edge = 0.5 * (f.blur_px + kPsf_px) + kEdgeMargin_px;
    const double s_tail = f.s_tip_px - sg * f.length_px;
    if (!m.cut_b && !edge_in_view(m, f.s_tip_px - half_edge, f.s_tip_px + half_edge))
      m.cut_b = true;
    if (!m.cut_a && !edge_in_view(m, s_tail - half_edge, s_tail + half_edge)) m.cut_a = true;
    if (m.cut_a && m.cut_b) {
      r.ok = false;
      continue;
    }
    const Vec2 u_tip = sg * m.d_px;  // tail to tip
    if (!m.cut_b) {
      const Vec2 fb = m.prof_origin + f.s_tip_px * m.d_px;
      off_tip.push_back(dot(m.end_b - fb, u_tip));
      m.end_b = fb;
    }
    if (!m.cut_a) {
      const Vec2 fa = m.prof_origin + (f.s_tip_px - sg * f.length_px) * m.d_px;
      off_tail.push_back(-dot(m.end_a - fa, u_tip));
      m.end_a = fa;
    }
    m.fitted = true;
    fitted[static_cast<size_t>(i)] = 1;
    m.fit_blur_px = f.blur_px;
    m.fit_sd_com_px = f.sd_com_px;
    m.fit_length_px = f.length_px;
    if (!ends_to_world(cal, r)) continue;
    ++n_fitted;
  }
  shift_unfitted(raw, cal, fitted, off_tip, off_tail);
  return n_fitted;
}

EndExtensions end_extensions(const std::vector<Raw>& raw, double L) {
  // At least kMinFrames complete silhouettes for the medians; fewer: half the excess (>= 0) each.
  constexpr size_t kMinFrames = 8;
  std::vector<double> excess, fa, fb;
  for (const auto& r : raw)
    if (r.ok && !r.m.cut_a && !r.m.cut_b) {
      excess.push_back(norm(r.wb - r.wa) - L);
      fa.push_back(r.m.flank_a_px);
      fb.push_back(r.m.flank_b_px);
    }
  EndExtensions x;
  if (excess.empty()) return x;
  x.excess_m = upper_median(excess);
  x.tip_m = x.tail_m = 0.5 * std::max(0.0, x.excess_m);
  if (excess.size() < kMinFrames) return x;
  x.flank_tail_px = upper_median(fa);
  x.flank_tip_px = upper_median(fb);
  if (!(x.flank_tail_px > 0 && x.flank_tip_px > 0)) return x;
  // Each end's offset is taken as uncertain in proportion to the width of the flank it was
  // located on: the excess is shared in that proportion.
  x.tip_share = x.flank_tip_px / (x.flank_tip_px + x.flank_tail_px);
  x.tip_m = x.tip_share * x.excess_m;
  x.tail_m = (1 - x.tip_share) * x.excess_m;
  return x;
}

double median_excess_length(const std::vector<Raw>& raw, double L) {
  std::vector<double> excess;
  for (auto& r : raw)
    if (r.ok && !r.m.cut_a && !r.m.cut_b) excess.push_back(norm(r.wb - r.wa) - L);
  return excess.empty() ? 0.0 : std::max(0.0, upper_median(excess));
}

long drop_unconfirmed(std::vector<Raw>& raw) {
  long dropped = 0;
  for (Raw& r : raw)
    if (r.ok && r.guided && !r.m.fitted) {
      r.ok = false;
      ++dropped;
    }
  return dropped;
}

void debug_measurements(const std::vector<Raw>& raw, double blur_m) {
  for (size_t i = 0; i < raw.size(); ++i) {
    const Raw& r = raw[i];
    if (!r.ok) continue;
    std::fprintf(stderr,
                 "meas %zu snr %.2f len_m %.4f blur_m %.4f cut %d %d lev %.1f %.1f end_a %.2f %.2f "
                 "end_b %.2f %.2f fit %d blur %.2f px sd_com %.3f px len %.2f px misfit %.4f "
                 "sys %.3f %.3f %.3f px%s\n",
                 i, r.m.snr, norm(r.wb - r.wa), blur_m, r.m.cut_a, r.m.cut_b, r.m.level_a,
                 r.m.level_b, r.m.end_a.x, r.m.end_a.y, r.m.end_b.x, r.m.end_b.y, r.m.fitted,
                 r.m.fit_blur_px, r.m.fit_sd_com_px, r.m.fit_length_px, r.m.fit_misfit,
                 r.m.sys.along_px, r.m.sys.cross_px, r.m.sys.phi_px,
                 r.guided ? " guided" : "");
  }
}

void debug_extensions(const EndExtensions& x) {
  std::fprintf(stderr,
               "ends: excess %+.4f m, flank tip %.2f px tail %.2f px, tip share %.3f, extension "
               "tip %+.4f m tail %+.4f m\n",
               x.excess_m, x.flank_tip_px, x.flank_tail_px, x.tip_share, x.tip_m, x.tail_m);
}

}  // namespace turbojav::track_detail
