// Pass 2 of track_video(): candidates in every frame (colour distance to the background,
// hysteresis threshold, elongated regions of about the javelin's world length); static ones
// dropped. linking.cpp chains them across frames.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <tuple>
#include <vector>

#include <Eigen/Dense>

#include "track_passes.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/units.hpp"

namespace turbojav::track_detail {
namespace {

// The noise scale of the difference image from its upper tail: (q - median) / z of the
// kTailQuantile quantile q, z its normal deviate, over the same ~40000 samples robust_stats()
// takes. For Gaussian noise it agrees with 1.4826 MAD; in codec-compressed footage whose static
// blocks are copied from frame to frame (most differences exactly 0, the rest changing at key
// frames: H.264) the MAD sees only the zeros and the threshold fell into the block noise, which
// then joined the javelin into regions 1.5-2.5 x its length.
double tail_scale(const cv::Mat& S, double med) {
  constexpr double kTailQuantile = 0.975, kZ = 1.95996;
  std::vector<float> v;
  const int step = std::max(1, static_cast<int>(std::sqrt(S.total() / 40000.0)));
  for (int r = 0; r < S.rows; r += step) {
    const float* p = S.ptr<float>(r);
    for (int c = (r / step) % step; c < S.cols; c += step) v.push_back(p[c]);
  }
  if (v.empty()) return 0.0;
  auto q = v.begin() + static_cast<long>(kTailQuantile * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), q, v.end());
  return (static_cast<double>(*q) - med) / kZ;
}

// The regions of one frame's (or roi's) smoothed difference image S and the candidates made of
// them; consider() and split() call each other (a rejected region is split at the high
// threshold and its parts considered once more).
struct RegionScan {
  const cv::Mat& S;      // smoothed difference image of the roi
  const cv::Mat& D;      // difference image of the roi
  const cv::Mat& hi;     // S above the high threshold
  const cv::Mat& frame;  // the whole frame and its background (for the luma crops)
  const cv::Mat& bg;
  const Calibration& cal;
  const TrackOptions& o;
  cv::Rect roi;
  cv::Size frame_size;
  double thr_lo, thr_hi;
  std::vector<Candidate>& cands;
  double min_elongation = kMinElongation;
  // Set for an assembled candidate (union_candidate()): the predicted axis instead of the
  // region's principal axis, and no elongation gate (the moments of a dark tip and faint fins
  // are the tip's).
  const Vec2* fixed_axis = nullptr;

  void consider(const cv::Mat& lab, cv::Point off, int i, cv::Rect box, bool can_split);
  void split(int i, cv::Rect box, const cv::Mat& lab, cv::Point off);
  bool shape(const cv::Mat& lab, cv::Point off, int i, cv::Rect box, Candidate& cd,
             double& m0) const;
};

// Pass: a region's weighted centroid, axis, elongation and extent along the axis (roi pixels).
// False when the region has no weight or no extent.
bool RegionScan::shape(const cv::Mat& lab, cv::Point off, int i, cv::Rect box, Candidate& cd,
                       double& m0) const {
  m0 = 0;
  double mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
  for (int r = box.y; r < box.y + box.height; ++r) {
    const int* l = lab.ptr<int>(r - off.y) - off.x;
    const float* s = S.ptr<float>(r);
    for (int c = box.x; c < box.x + box.width; ++c) {
      if (l[c] != i) continue;
      // Weight above the low threshold: the faint halo of compression noise around a small
      // javelin, joined by the hysteresis, then hardly counts.
      const double w = std::max(0.0, s[c] - thr_lo);
      m0 += w;
      mx += w * c;
      my += w * r;
      mxx += w * c * c;
      myy += w * r * r;
      mxy += w * c * r;
    }
  }
  if (!(m0 > 0)) return false;
  cd.c_px = {mx / m0, my / m0};
  const double cxx = mxx / m0 - cd.c_px.x * cd.c_px.x, cyy = myy / m0 - cd.c_px.y * cd.c_px.y,
               cxy = mxy / m0 - cd.c_px.x * cd.c_px.y;
  const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  const double l1 = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det)),
               l2 = std::max(0.0, tr - l1);
  const double a = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  cd.d_px = fixed_axis ? *fixed_axis : Vec2{std::cos(a), std::sin(a)};
  cd.elongation = fixed_axis ? 1e9 : std::sqrt(l1 / std::max(l2, 0.05));
  cd.s_min = 1e300;
  cd.s_max = -1e300;
  // Extent along the axis from the pixels above the middle of the two thresholds.
  const double thr_mid = 0.5 * (thr_lo + thr_hi);
  for (int r = box.y; r < box.y + box.height; ++r) {
    const int* l = lab.ptr<int>(r - off.y) - off.x;
    const float* sr = S.ptr<float>(r);
    for (int c = box.x; c < box.x + box.width; ++c) {
      if (l[c] != i || sr[c] < thr_mid) continue;
      const double s = dot(Vec2{c - cd.c_px.x, r - cd.c_px.y}, cd.d_px);
      cd.s_min = std::min(cd.s_min, s);
      cd.s_max = std::max(cd.s_max, s);
    }
  }
  return cd.s_max > cd.s_min;
}

// Pass: region i of labels `lab` (offset off) as a candidate: its shape, world length, the
// length and elongation gates (a rejected region is split once), score and crops.
void RegionScan::consider(const cv::Mat& lab, cv::Point off, int i, cv::Rect box, bool can_split) {
  const double L = o.javelin.length_m;
  const Vec2 roi_off{static_cast<double>(roi.x), static_cast<double>(roi.y)};
  Candidate cd;
  double m0 = 0;
  if (!shape(lab, off, i, box, cd, m0)) return;
  Vec2 e1 = cd.c_px + cd.s_min * cd.d_px + roi_off, e2 = cd.c_px + cd.s_max * cd.d_px + roi_off;
  try {
    const Vec2 w1 = to_world(cal, e1), w2 = to_world(cal, e2);
    cd.length_m = norm(w2 - w1);
    cd.c_w = to_world(cal, cd.c_px + roi_off);
  } catch (const std::exception&) {
    return;
  }
  if (!std::isfinite(cd.length_m)) return;
  // A silhouette cut by the image border may be short: allow it if it touches the border.
  const bool at_border = box.x + roi.x <= 1 || box.y + roi.y <= 1 ||
                         box.x + roi.x + box.width >= frame_size.width - 1 ||
                         box.y + roi.y + box.height >= frame_size.height - 1;
  const double min_len = (at_border ? 0.2 : o.min_length_fraction) * L;
  // Birds and leaves: axis ratio <= 3. The javelin's own ratio depends on its fins and the
  // scale: 5.6-6.8 for jav_render's outline at 31 px, but 3.5-4.1 for alt_render's broad
  // trapezoidal fins (13 cm span over 12.5 cm of chord) at 33 px, where a limit of 3.5 lost
  // it in 48 of 123 field frames (bluesky seed 61): kMinElongation sits between the two.
  // Where the chain predicts the javelin (fill_gaps()), min_elongation is kGuidedMinElongation.
  if (cd.length_m < min_len || cd.length_m > o.max_length_fraction * L ||
      cd.elongation < min_elongation) {
    // A javelin joined to a nearby blob by the low threshold: split the region at the high
    // threshold and try its parts.
    if (can_split) split(i, box, lab, off);
    return;
  }
  cd.mass = m0;
  const double lr = std::log(cd.length_m / (1.1 * L));
  // Elongation counts squared: birds and leaves are blobs of axis ratio 1-3, a javelin >= 5.
  cd.score = std::sqrt(m0) * std::exp(-lr * lr / (2 * 0.3 * 0.3)) *
             std::pow(std::min(1.0, cd.elongation / 6.0), 2);
  const double L_px = (cd.s_max - cd.s_min) * L / cd.length_m;
  const int margin = static_cast<int>(std::ceil(0.35 * L_px + 8));
  cv::Rect crop(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin);
  crop &= cv::Rect(0, 0, D.cols, D.rows);
  cd.crop = D(crop).clone();
  cd.origin = crop.tl() + roi.tl();
  cd.crop_y = luma_distance(frame, bg, cv::Rect(cd.origin, crop.size()));
  cd.c_px = cd.c_px + roi_off;
  cands.push_back(std::move(cd));
}

// Pass: region i split at the high threshold; each part of >= 4 pixels is considered (once).
void RegionScan::split(int i, cv::Rect box, const cv::Mat& lab, cv::Point off) {
  if (box.area() < 12) return;
  cv::Mat sub = cv::Mat::zeros(box.size(), CV_8U);
  for (int r = 0; r < box.height; ++r) {
    const int* l = lab.ptr<int>(box.y + r - off.y) - off.x;
    const uchar* h = hi.ptr<uchar>(box.y + r);
    for (int c = 0; c < box.width; ++c)
      if (l[box.x + c] == i && h[box.x + c]) sub.at<uchar>(r, c) = 255;
  }
  cv::Mat sl, ss, sc;
  const int m = cv::connectedComponentsWithStats(sub, sl, ss, sc, 8, CV_32S);
  if (m <= 2) return;  // nothing to split
  for (int j = 1; j < m; ++j) {
    if (ss.at<int>(j, cv::CC_STAT_AREA) < 4) continue;
    const cv::Rect b(box.x + ss.at<int>(j, cv::CC_STAT_LEFT),
                     box.y + ss.at<int>(j, cv::CC_STAT_TOP), ss.at<int>(j, cv::CC_STAT_WIDTH),
                     ss.at<int>(j, cv::CC_STAT_HEIGHT));
    consider(sl, box.tl(), j, b, false);
  }
}

// The regions of a (roi's) difference image D at the frame's thresholds: the smoothed image,
// the low threshold's components (dilated by one pixel) and which of them the high threshold
// seeds. The noise statistics are the whole frame's (a roi reuses those of an earlier search).
struct Regions {
  // lo lives as long as the rest: freeing it alone, before the others, made glibc return the
  // heap's top to the system every frame (6.6 x the page faults, sample field +35 % CPU).
  cv::Mat S, lo, hi, labels, stats;
  std::vector<char> seeded;
  double thr_lo = 0, thr_hi = 0;
  int n = 0;
};

Regions threshold_regions(const cv::Mat& D, cv::Rect roi, cv::Size frame_size,
                          const TrackOptions& o, DiffStats* fstats) {
  Regions g;
  cv::GaussianBlur(D, g.S, cv::Size(0, 0), 1.0);
  if (roi.size() == frame_size) {
    std::tie(fstats->s_med, fstats->s_sig) = robust_stats(g.S);
    fstats->s_sig = std::max(fstats->s_sig, tail_scale(g.S, fstats->s_med));
    std::tie(fstats->d_med, fstats->d_sig) = robust_stats(D);
  }
  const double med = fstats->s_med, sig = fstats->s_sig;
  g.thr_lo = med + 2.5 * sig;
  g.thr_hi = med + o.threshold_sigma * sig;
  g.lo = g.S > g.thr_lo;
  g.hi = g.S > g.thr_hi;
  cv::dilate(g.lo, g.lo, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  cv::Mat cents;
  g.n = cv::connectedComponentsWithStats(g.lo, g.labels, g.stats, cents, 8, CV_32S);
  g.seeded.assign(static_cast<size_t>(g.n), 0);
  for (int r = 0; r < g.hi.rows; ++r) {
    const uchar* h = g.hi.ptr<uchar>(r);
    const int* l = g.labels.ptr<int>(r);
    for (int c = 0; c < g.hi.cols; ++c)
      if (h[c]) g.seeded[static_cast<size_t>(l[c])] = 1;
  }
  return g;
}

cv::Rect region_box(const Regions& g, int i) {
  return {g.stats.at<int>(i, cv::CC_STAT_LEFT), g.stats.at<int>(i, cv::CC_STAT_TOP),
          g.stats.at<int>(i, cv::CC_STAT_WIDTH), g.stats.at<int>(i, cv::CC_STAT_HEIGHT)};
}

// Candidates of one frame, or of the region `roi` of it (D is then that region's difference
// image, g its regions at the frame's thresholds). Positions are in frame pixels.
FrameData detect_regions(const Regions& g, const cv::Mat& D, cv::Rect roi, const cv::Mat& frame,
                         const cv::Mat& bg, const Calibration& cal, const TrackOptions& o,
                         const DiffStats* fstats, double min_elongation) {
  const cv::Size frame_size = frame.size();
  FrameData fd;
  fd.level = fstats->d_med;
  fd.sigma = fstats->d_sig;
  // Pass: each seeded region of a plausible size as a candidate.
  RegionScan scan{g.S,        D,        g.hi,     frame,    bg,  cal, o, roi, frame_size,
                  g.thr_lo, g.thr_hi, fd.cands, min_elongation};
  for (int i = 1; i < g.n; ++i) {
    if (!g.seeded[static_cast<size_t>(i)] || g.stats.at<int>(i, cv::CC_STAT_AREA) < 4) continue;
    const cv::Rect box = region_box(g, i);
    // A region larger than the image's half diagonal is background change, not a javelin.
    if (std::hypot(box.width, box.height) > 0.5 * std::hypot(frame_size.width, frame_size.height))
      continue;
    scan.consider(g.labels, cv::Point(0, 0), i, box, true);
  }
  // Pass: the best candidates by score.
  std::sort(fd.cands.begin(), fd.cands.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  // More than are linked (kMaxLinked, drop_static_candidates()): static clutter is dropped
  // first, so that it cannot push the javelin out of the list.
  constexpr size_t kMaxCandidates = 2 * kMaxLinked;
  if (fd.cands.size() > kMaxCandidates) fd.cands.resize(kMaxCandidates);
  return fd;
}

// The same from the difference image alone (`stats` the whole frame's, from an earlier search,
// when D is a roi's).
FrameData detect(const cv::Mat& D, cv::Rect roi, const cv::Mat& frame, const cv::Mat& bg,
                 const Calibration& cal, const TrackOptions& o, DiffStats* fstats,
                 double min_elongation = kMinElongation) {
  const Regions g = threshold_regions(D, roi, frame.size(), o, fstats);
  return detect_regions(g, D, roi, frame, bg, cal, o, fstats, min_elongation);
}

// Where the chain expects the javelin in a frame (predict_pick()): its world centroid, image
// axis, length in pixels and extent along the axis about the centroid [px].
struct Prediction {
  Vec2 c_w, d_px;
  double length_px = 0, s_lo = 0, s_hi = 0;
};

// Where the chain predicts the javelin with no region of its own (fill_gaps()): the regions
// inside the predicted band taken together as one candidate. A javelin whose tube has the
// sky's colour shows its dark tip and fins as two blobs one length apart. Only regions that lie
// wholly within the nearest pick's extent about the predicted centre, widened by
// kUnionMargin l_px + 2 px, count (a marker pole or a bird just beyond an end does not stretch
// the union), at least one of them seeded by the high threshold; the union must then span
// kUnionMinExtent of that pick's extent (tip to fins), which a single blob does not.
// c_px: the predicted centre in roi pixels.
std::vector<Candidate> union_candidate(const Regions& g, const cv::Mat& D, cv::Rect roi,
                                       const cv::Mat& frame, const cv::Mat& bg,
                                       const Calibration& cal, const TrackOptions& o, Vec2 c_px,
                                       const Prediction& pr) {
  constexpr double kUnionMinExtent = 0.75, kUnionMargin = 0.25;
  const Vec2 d_px = pr.d_px;
  // Each region's extent along the predicted axis.
  std::vector<double> lo(static_cast<size_t>(g.n), 1e300), hi(static_cast<size_t>(g.n), -1e300);
  for (int r = 0; r < g.labels.rows; ++r) {
    const int* l = g.labels.ptr<int>(r);
    for (int c = 0; c < g.labels.cols; ++c) {
      if (l[c] <= 0) continue;
      const double s = dot(Vec2{c - c_px.x, r - c_px.y}, d_px);
      lo[static_cast<size_t>(l[c])] = std::min(lo[static_cast<size_t>(l[c])], s);
      hi[static_cast<size_t>(l[c])] = std::max(hi[static_cast<size_t>(l[c])], s);
    }
  }
  const double margin = kUnionMargin * pr.length_px + 2.0;
  std::vector<char> keep(static_cast<size_t>(g.n), 0);
  cv::Rect box;
  int parts = 0, seeded = 0;
  for (int i = 1; i < g.n; ++i) {
    const size_t u = static_cast<size_t>(i);
    if (lo[u] < pr.s_lo - margin || hi[u] > pr.s_hi + margin) continue;
    keep[u] = 1;
    seeded += g.seeded[u];
    ++parts;
    box = parts == 1 ? region_box(g, i) : (box | region_box(g, i));
  }
  std::vector<Candidate> out;
  if (parts < 2 || seeded < 1) return out;
  // One label for the regions kept (one pass: a cluttered roi has hundreds of regions).
  cv::Mat lab = cv::Mat::zeros(D.size(), CV_32S);
  for (int r = 0; r < lab.rows; ++r) {
    const int* l = g.labels.ptr<int>(r);
    int* o = lab.ptr<int>(r);
    for (int c = 0; c < lab.cols; ++c) o[c] = keep[static_cast<size_t>(l[c])];
  }
  RegionScan scan{g.S,      D,        g.hi, frame, bg, cal, o, roi, frame.size(),
                  g.thr_lo, g.thr_hi, out,  kGuidedMinElongation, &d_px};
  scan.consider(lab, cv::Point(0, 0), 1, box, false);  // one region, not split: <= 1 candidate
  if (out.empty() || out[0].s_max - out[0].s_min < kUnionMinExtent * (pr.s_hi - pr.s_lo))
    return {};
  Candidate& cd = out[0];
  cd.assembled = true;
  // Placed where the whole silhouette's centroid would be: the nearest pick's centroid offset
  // from the middle of its extent, applied to the union's extent (the weighted centroid of a
  // dark tip and faint fins lies near the tip, a third of a length from the javelin's).
  const double shift = 0.5 * (cd.s_min + cd.s_max) - 0.5 * (pr.s_lo + pr.s_hi);
  cd.c_px = cd.c_px + shift * cd.d_px;
  cd.s_min -= shift;
  cd.s_max -= shift;
  try {
    cd.c_w = to_world(cal, cd.c_px);
  } catch (const std::exception&) {
    return {};
  }
  return out;
}

// Zero outside the band a javelin at centre c_px (roi pixels) with axis d_px and length
// l_px can cover: +-(kBandHalfLength l_px) along, +-(kBandHalfWidth l_px + 4 px) across (the
// fins' half span is 0.09 l, the strip measure() samples 0.15 l + 3 px). Clutter beside the
// javelin (a spectator, a fence post) then cannot join its region.
cv::Mat band_only(const cv::Mat& D, Vec2 c_px, Vec2 d_px, double l_px) {
  constexpr double kBandHalfLength = 0.9, kBandHalfWidth = 0.2;
  cv::Mat out = D.clone();
  const double ha = kBandHalfLength * l_px, hc = kBandHalfWidth * l_px + 4.0;
  for (int r = 0; r < out.rows; ++r) {
    float* p = out.ptr<float>(r);
    for (int c = 0; c < out.cols; ++c) {
      const Vec2 q{c - c_px.x, r - c_px.y};
      if (std::fabs(dot(q, d_px)) > ha || std::fabs(-q.x * d_px.y + q.y * d_px.x) > hc) p[c] = 0;
    }
  }
  return out;
}

}  // namespace

long drop_static_candidates(std::vector<FrameData>& fr, const Calibration& cal, double L) {
  // The javelin flies at >= ~5 m/s (kMinSpeed_mps): over kStaticWindow_s it moves more than
  // 0.3 L. A candidate with another candidate within kStaticDist L of its world centroid
  // kStaticWindow_s before and after (the one side that exists at the clip's ends) is something
  // that stays: a pole, foliage the background does not remove, a codec's block pattern that
  // changes only at key frames (H.264 footage: dozens of such candidates per frame pushed the
  // javelin out of the 30 kept).
  constexpr double kStaticWindow_s = 0.045, kStaticDist = 0.15;
  const long n = static_cast<long>(fr.size());
  const long m = std::max(2L, static_cast<long>(std::ceil(kStaticWindow_s * cal.fps)));
  long dropped = 0;
  std::vector<std::vector<char>> stat(static_cast<size_t>(n));
  for (long k = 0; k < n; ++k) {
    const auto& cs = fr[static_cast<size_t>(k)].cands;
    stat[static_cast<size_t>(k)].assign(cs.size(), 0);
    for (size_t i = 0; i < cs.size(); ++i) {
      int sides = 0, matched = 0;
      for (long j : {k - m, k + m}) {
        if (j < 0 || j >= n) continue;
        ++sides;
        for (const auto& q : fr[static_cast<size_t>(j)].cands)
          if (norm(q.c_w - cs[i].c_w) < kStaticDist * L) {
            ++matched;
            break;
          }
      }
      stat[static_cast<size_t>(k)][i] = sides > 0 && matched == sides;
    }
  }
  for (long k = 0; k < n; ++k) {
    auto& cs = fr[static_cast<size_t>(k)].cands;
    std::vector<Candidate> keep;
    for (size_t i = 0; i < cs.size(); ++i)
      if (!stat[static_cast<size_t>(k)][i]) keep.push_back(std::move(cs[i]));
    dropped += static_cast<long>(cs.size() - keep.size());
    if (keep.size() > kMaxLinked) keep.resize(kMaxLinked);
    cs = std::move(keep);
  }
  return dropped;
}

std::vector<FrameData> detect_all(const std::string& video_path, long nframes, const cv::Mat& bg,
                                  const std::vector<cv::Rect>& roi, std::vector<DiffStats>& dstats,
                                  const Calibration& cal, const TrackOptions& o,
                                  double* noise_sigma) {
  std::vector<FrameData> fr(static_cast<size_t>(nframes));
  cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
  if (!cap.isOpened()) throw DataError(video_path, 0, "cannot re-open the video");
  long k = 0;
  std::vector<double> sigmas;
  cv::Mat frame, D;
  while (k < nframes && cap.read(frame)) {
    frame = to_bgr(frame);
    const cv::Rect r =
        roi.empty() ? cv::Rect(0, 0, frame.cols, frame.rows) : roi[static_cast<size_t>(k)];
    colour_distance(frame, bg, r, D);
    // A frame searched whole for the first time gets its own thresholds.
    DiffStats& st = dstats[static_cast<size_t>(k)];
    fr[static_cast<size_t>(k)] = detect(D, r, frame, bg, cal, o, &st);
    sigmas.push_back(fr[static_cast<size_t>(k)].sigma);
    ++k;
    if (o.progress && k % 10 == 0) o.progress(k, nframes);
  }
  cap.release();
  if (!sigmas.empty() && noise_sigma) *noise_sigma = upper_median(sigmas);
  return fr;
}

std::vector<cv::Rect> search_regions(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                                     cv::Size frame_size, double L) {
  const cv::Rect whole(0, 0, frame_size.width, frame_size.height);
  std::vector<cv::Rect> roi(fr.size(), whole);
  for (size_t i = 0; i < fr.size(); ++i) {
    const int p = pick[i];
    if (p < 0) continue;
    const Candidate& cd = fr[i].cands[static_cast<size_t>(p)];
    const int grow = static_cast<int>(std::ceil(0.65 * cd.length_px(L) + 16));
    cv::Rect r(cd.origin.x - grow, cd.origin.y - grow, cd.crop.cols + 2 * grow,
               cd.crop.rows + 2 * grow);
    roi[i] = r & whole;
  }
  return roi;
}

namespace {

// Where the chain expects the javelin in frame k: its world centroid from a least-squares
// polynomial in time (quadratic with >= 4 picks, else linear) through the picked frames within
// kGapWindow of k, with picks on both sides, or on one side within kMaxExtrapolation frames;
// the javelin's length in pixels and its extent along the axis about the centroid at the
// nearest pick, and its image axis from a line in time through the picks' axis angles (taken
// modulo pi about the nearest one's). False where it cannot.
bool predict_pick(const std::vector<FrameData>& fr, const std::vector<int>& pick, long k,
                  Prediction& pr, double L) {
  constexpr long kGapWindow = 8, kMaxExtrapolation = 3;
  const long n = static_cast<long>(fr.size());
  std::vector<long> ks;
  long before = 0, after = 0, nearest = -1;
  for (long j = std::max(0L, k - kGapWindow); j <= std::min(n - 1, k + kGapWindow); ++j) {
    if (j == k || pick[static_cast<size_t>(j)] < 0) continue;
    ks.push_back(j);
    (j < k ? before : after) += 1;
    if (nearest < 0 || std::labs(j - k) < std::labs(nearest - k)) nearest = j;
  }
  if (ks.size() < 3) return false;
  if ((before == 0 || after == 0) && std::labs(nearest - k) > kMaxExtrapolation) return false;
  auto picked = [&](long j) -> const Candidate& {
    return fr[static_cast<size_t>(j)].cands[static_cast<size_t>(pick[static_cast<size_t>(j)])];
  };
  const int deg = ks.size() >= 4 ? 2 : 1;
  Eigen::MatrixXd A(static_cast<long>(ks.size()), deg + 1);
  Eigen::MatrixXd b(static_cast<long>(ks.size()), 2);
  for (size_t i = 0; i < ks.size(); ++i) {
    const double u = static_cast<double>(ks[i] - k);
    for (int p = 0; p <= deg; ++p) A(static_cast<long>(i), p) = std::pow(u, p);
    const Candidate& c = picked(ks[i]);
    b(static_cast<long>(i), 0) = c.c_w.x;
    b(static_cast<long>(i), 1) = c.c_w.y;
  }
  const Eigen::MatrixXd coef = A.colPivHouseholderQr().solve(b);
  pr.c_w = {coef(0, 0), coef(0, 1)};
  pr.length_px = picked(nearest).length_px(L);
  const Vec2 dn = picked(nearest).d_px;
  const double a0 = std::atan2(dn.y, dn.x);
  Eigen::MatrixXd Aa(static_cast<long>(ks.size()), 2);
  Eigen::VectorXd ba(static_cast<long>(ks.size()));
  for (size_t i = 0; i < ks.size(); ++i) {
    const Vec2 d = picked(ks[i]).d_px;
    Aa(static_cast<long>(i), 0) = 1.0;
    Aa(static_cast<long>(i), 1) = static_cast<double>(ks[i] - k);
    // The axis has no sign: its angle modulo pi, nearest the nearest pick's.
    ba(static_cast<long>(i)) = a0 + std::remainder(std::atan2(d.y, d.x) - a0, kPi);
  }
  const double a = Aa.colPivHouseholderQr().solve(ba)(0);
  pr.d_px = {std::cos(a), std::sin(a)};
  const bool same = dot(pr.d_px, dn) >= 0;  // the nearest pick's extent along the new axis
  pr.s_lo = same ? picked(nearest).s_min : -picked(nearest).s_max;
  pr.s_hi = same ? picked(nearest).s_max : -picked(nearest).s_min;
  return std::isfinite(pr.c_w.x) && std::isfinite(pr.c_w.y) && std::isfinite(a);
}

}  // namespace

long fill_gaps(const std::string& video_path, const cv::Mat& bg,
               std::vector<DiffStats>& dstats, const Calibration& cal, const TrackOptions& o,
               std::vector<FrameData>& fr, std::vector<int>& pick) {
  const long n = static_cast<long>(fr.size());
  const double L = o.javelin.length_m;
  const cv::Rect whole(0, 0, bg.cols, bg.rows);
  // The gate: the prediction's error over a gap of a few frames (a quarter length) plus the
  // centroid's own shift along the body when the silhouette changes.
  constexpr double kGate = 0.25;
  // Each pass decodes the video once, in order: a frame filled extends the prediction to the
  // next ones at once (forwards), backwards by kMaxExtrapolation frames per pass.
  constexpr int kMaxPasses = 4;
  long filled = 0;
  std::vector<char> tried(static_cast<size_t>(n), 0);
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    // No decoding unless some frame is to be searched (a clip found in every frame pays nothing).
    bool any = false;
    for (long k = 0; k < n && !any; ++k) {
      Prediction pr;
      any = pick[static_cast<size_t>(k)] < 0 && !tried[static_cast<size_t>(k)] &&
            predict_pick(fr, pick, k, pr, L);
    }
    if (!any) break;
    cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
    if (!cap.isOpened()) throw DataError(video_path, 0, "cannot re-open the video");
    long filled_now = 0;
    cv::Mat frame, D;
    for (long k = 0; k < n && cap.grab(); ++k) {
      if (pick[static_cast<size_t>(k)] >= 0 || tried[static_cast<size_t>(k)]) continue;
      Prediction pr;
      Vec2 c_px;
      if (!predict_pick(fr, pick, k, pr, L)) continue;
      const Vec2 c_w = pr.c_w, d_px = pr.d_px;
      const double l_px = pr.length_px;
      try {
        c_px = to_pixel(cal, c_w);
      } catch (const std::exception&) {
        continue;
      }
      const int half = static_cast<int>(std::ceil(0.9 * l_px + 16));
      const cv::Rect r = cv::Rect(static_cast<int>(c_px.x) - half,
                                  static_cast<int>(c_px.y) - half, 2 * half, 2 * half) &
                         whole;
      if (r.area() <= 0 || !cap.retrieve(frame)) continue;
      tried[static_cast<size_t>(k)] = 1;  // a prediction searched once is not searched again
      frame = to_bgr(frame);
      colour_distance(frame, bg, r, D);
      // Only the band the predicted javelin can cover is searched; its regions alone, else
      // taken together (union_candidate()). The candidate keeps the whole difference image.
      const Vec2 c_roi{c_px.x - r.x, c_px.y - r.y};
      const cv::Mat Db = band_only(D, c_roi, d_px, l_px);
      DiffStats* st = &dstats[static_cast<size_t>(k)];
      const Regions g = threshold_regions(Db, r, frame.size(), o, st);
      FrameData got = detect_regions(g, Db, r, frame, bg, cal, o, st, kGuidedMinElongation);
      if (got.cands.empty()) got.cands = union_candidate(g, Db, r, frame, bg, cal, o, c_roi, pr);
      for (Candidate& cd : got.cands)
        cd.crop = D(cv::Rect(cd.origin - r.tl(), cd.crop.size())).clone();
      int best = -1;
      double bd = kGate * L;
      for (size_t i = 0; i < got.cands.size(); ++i) {
        const double dist = norm(got.cands[i].c_w - c_w);
        if (dist < bd) {
          bd = dist;
          best = static_cast<int>(i);
        }
      }
      if (best < 0) continue;
      auto& cs = fr[static_cast<size_t>(k)].cands;
      // Found only here, it needs the silhouette fit's confirmation (drop_unconfirmed()): in
      // the band, clutter on the axis looks as elongated as a javelin (alt crowd seed 101 frame
      // 115: javelin and spectator, axis ratio >= 3.2, 23 deg off with sigma 6 deg).
      got.cands[static_cast<size_t>(best)].guided = true;
      cs.push_back(std::move(got.cands[static_cast<size_t>(best)]));
      pick[static_cast<size_t>(k)] = static_cast<int>(cs.size()) - 1;
      ++filled_now;
    }
    filled += filled_now;
    if (filled_now == 0) break;
  }
  return filled;
}

void debug_candidates(int round, const std::vector<FrameData>& fr, const std::vector<int>& pick) {
  for (size_t i = 0; i < fr.size(); ++i) {
    std::fprintf(stderr, "round %d frame %zu pick %d:", round, i, pick[i]);
    for (const auto& c : fr[i].cands)
      std::fprintf(stderr, " [%.1f,%.1f len %.3f el %.1f sc %.1f]", c.c_px.x, c.c_px.y, c.length_m,
                   c.elongation, c.score);
    std::fprintf(stderr, "\n");
  }
}

}  // namespace turbojav::track_detail
