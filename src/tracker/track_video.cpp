// track_video(): background model, candidate detection, linking across frames, sub-pixel
// measurement of the silhouette's ends along its axis, and tip/tail resolution.
//
// Method (see tracker.hpp for the geometry):
//  1. Background: per-pixel, per-channel median of up to `background_samples` frames spread over
//     the video (the javelin moves, so it covers any pixel in a minority of them).
//  2. Each frame: D = colour distance to the background, S = D smoothed (sigma 1 px); robust noise
//     level from the median and MAD of S; hysteresis threshold (low 2.5, high threshold_sigma).
//     Connected regions become candidates if their length mapped to the world is compatible with
//     the javelin's known length and they are elongated.
//  3. Linking: seed on the frame whose best candidate agrees with its neighbours, then extend
//     forwards and backwards with a constant-velocity prediction in the world and a gate.
//  4. Measurement on a rectified strip along the candidate's axis: the axis is refined by a
//     weighted line fit to the cross-section centroids; the along-axis profile (sum across the
//     strip) gives each end by extrapolating the end's flank (15%..60% of the end's own level) to
//     zero. This is unbiased for a tapered tip and for a blurred end alike, up to half the
//     point-spread width on a sharp edge, which is about the same at both ends.
//  5. Tip vs tail: the axis sign is made continuous from frame to frame, then one sign per run of
//     frames is chosen from the motion (the tip leads: e . v > 0) with the fin asymmetry of the
//     profile (the fin end carries more signal) as a weak second vote.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <functional>
#include <fstream>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <tuple>

#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/tracker.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

void TrackOptions::validate() const {
  javelin.validate();
  detail::require(std::isfinite(threshold_sigma) && threshold_sigma >= 2.0 && threshold_sigma <= 50.0,
                  "TrackOptions::threshold_sigma", threshold_sigma, "2 <= threshold_sigma <= 50");
  detail::require(std::isfinite(end_fraction) && end_fraction > 0.05 && end_fraction < 0.9,
                  "TrackOptions::end_fraction", end_fraction, "0.05 < end_fraction < 0.9");
  detail::require(background_samples >= 5 && background_samples <= 501,
                  "TrackOptions::background_samples", background_samples, "5 ... 501");
  detail::require(background_rounds >= 1 && background_rounds <= 5, "TrackOptions::background_rounds",
                  background_rounds, "1 ... 5");
  detail::require(std::isfinite(max_speed_mps) && max_speed_mps > 0, "TrackOptions::max_speed_mps",
                  max_speed_mps, "> 0");
  detail::require(min_length_fraction > 0 && min_length_fraction < 1,
                  "TrackOptions::min_length_fraction", min_length_fraction, "0 < f < 1");
  detail::require(max_length_fraction > 1 && max_length_fraction < 20,
                  "TrackOptions::max_length_fraction", max_length_fraction, "1 < f < 20");
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The ends are measured on luma when its profile has at least this fraction of the colour
// distance's signal-to-noise ratio (each in its own noise units).
constexpr double kLumaSnrFraction = 0.5;

struct Vec2 {
  double x = 0, y = 0;
};
Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
double norm(Vec2 a) { return std::hypot(a.x, a.y); }

Vec2 to_world(const Homography& H, Vec2 p) {
  const auto w = H.to_world(p.x, p.y);
  return {w[0], w[1]};
}
Vec2 to_pixel(const Homography& H, Vec2 w) {
  const auto p = H.to_pixel(w.x, w.y);
  return {p[0], p[1]};
}

// Robust location and scale of a float image, from a regular subsample.
std::pair<double, double> robust_stats(const cv::Mat& S) {
  std::vector<float> v;
  const int step = std::max(1, static_cast<int>(std::sqrt(S.total() / 40000.0)));
  for (int r = 0; r < S.rows; r += step) {
    const float* p = S.ptr<float>(r);
    for (int c = (r / step) % step; c < S.cols; c += step) v.push_back(p[c]);
  }
  if (v.empty()) return {0.0, 1.0};
  auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  const double med = *mid;
  for (auto& x : v) x = std::fabs(x - static_cast<float>(med));
  std::nth_element(v.begin(), mid, v.end());
  // 1.4826 MAD = sigma for a normal distribution. The floor of one grey level: on smooth,
  // compressed skies most differences are exactly 0 and the MAD would vanish.
  return {med, std::max(1.4826 * *mid, 1.0)};
}

// A candidate silhouette in one frame, with the crop of the difference image around it.
struct Candidate {
  Vec2 c_px;        // weighted centroid
  Vec2 d_px;        // unit principal direction (sign arbitrary)
  double s_min = 0, s_max = 0;  // extent along d from c [px]
  Vec2 c_w;         // centroid in the world
  double length_m = 0, elongation = 0, mass = 0, score = 0;
  cv::Mat crop;     // D (float) around the candidate
  cv::Mat crop_y;   // |luma difference| (float) over the same pixels (see luma_distance)
  cv::Point origin; // crop offset in the frame
};

struct FrameData {
  std::vector<Candidate> cands;
  double level = 0, sigma = 1;  // robust stats of D
};

// Per-pixel, per-channel median of the sample frames.
// With masks (CV_8U, same size, non-zero = the javelin was seen there; may be empty), a
// sample's pixel under its mask is left out; a pixel masked in every sample uses them all.
// With `prev` (the median of the same samples without masks), only the pixels masked in some
// sample are recomputed: elsewhere the result is the same median.
// `unknown` (if given) gets the pixels masked in every sample: no sample shows the background
// there (a javelin that moves less than its length between the first and last sample).
cv::Mat median_background(const std::vector<cv::Mat>& samples, const std::vector<cv::Mat>& masks = {},
                          const cv::Mat& prev = cv::Mat(), cv::Mat* unknown = nullptr) {
  if (unknown) *unknown = cv::Mat::zeros(samples[0].size(), CV_8U);
  const int rows = samples[0].rows, cols = samples[0].cols, ch = samples[0].channels();
  cv::Mat bg = prev.empty() ? cv::Mat(samples[0].size(), samples[0].type()) : prev.clone();
  std::vector<uchar> v(samples.size());
  const size_t ns = samples.size();
  std::vector<const uchar*> ptr(ns), mp(ns);
  for (int r = 0; r < rows; ++r) {
    bool row_masked = false;
    for (size_t k = 0; k < ns; ++k) {
      ptr[k] = samples[k].ptr<uchar>(r);
      mp[k] = k < masks.size() && !masks[k].empty() ? masks[k].ptr<uchar>(r) : nullptr;
      if (mp[k] && cv::countNonZero(masks[k].row(r)) > 0) row_masked = true;
    }
    if (!prev.empty() && !row_masked) continue;
    uchar* out = bg.ptr<uchar>(r);
    for (int c = 0; c < cols; ++c) {
      if (!prev.empty()) {
        bool masked = false;
        for (size_t k = 0; k < ns && !masked; ++k) masked = mp[k] && mp[k][c];
        if (!masked) continue;
      }
      for (int q = 0; q < ch; ++q) {
        size_t m = 0;
        for (size_t k = 0; k < ns; ++k)
          if (!mp[k] || !mp[k][c]) v[m++] = ptr[k][c * ch + q];
        if (m == 0) {
          for (size_t k = 0; k < ns; ++k) v[k] = ptr[k][c * ch + q];
          m = ns;
          if (unknown) unknown->at<uchar>(r, c) = 255;
        }
        const auto mid = static_cast<long>(m / 2);
        std::nth_element(v.begin(), v.begin() + mid, v.begin() + static_cast<long>(m));
        out[c * ch + q] = v[static_cast<size_t>(mid)];
      }
    }
  }
  return bg;
}

// Colour distance |frame - bg| (Euclidean over the channels) in `roi`, into `out` (CV_32F, roi
// size; its buffer is reused from frame to frame). 8-bit BGR goes through a table of square
// roots of the integer sum of squares (the same float values as the general path below).
void colour_distance(const cv::Mat& frame, const cv::Mat& bg, cv::Rect roi, cv::Mat& out);

cv::Mat colour_distance(const cv::Mat& frame, const cv::Mat& bg) {
  cv::Mat f, b, d;
  frame.convertTo(f, CV_32F);
  bg.convertTo(b, CV_32F);
  cv::subtract(f, b, d);
  d = d.mul(d);
  std::vector<cv::Mat> ch;
  cv::split(d, ch);
  cv::Mat sum = ch[0].clone();
  for (size_t i = 1; i < ch.size(); ++i) sum += ch[i];
  cv::sqrt(sum, sum);
  return sum;
}

void colour_distance(const cv::Mat& frame, const cv::Mat& bg, cv::Rect roi, cv::Mat& out) {
  if (frame.type() != CV_8UC3 || bg.type() != CV_8UC3) {
    out = colour_distance(frame(roi), bg(roi));
    return;
  }
  static const std::vector<float> root = [] {
    std::vector<float> t(3 * 255 * 255 + 1);
    for (size_t i = 0; i < t.size(); ++i) t[i] = std::sqrt(static_cast<float>(i));
    return t;
  }();
  out.create(roi.size(), CV_32F);
  for (int r = 0; r < roi.height; ++r) {
    const uchar* f = frame.ptr<uchar>(roi.y + r) + 3 * roi.x;
    const uchar* b = bg.ptr<uchar>(roi.y + r) + 3 * roi.x;
    float* o = out.ptr<float>(r);
    for (int c = 0; c < roi.width; ++c, f += 3, b += 3) {
      const int d0 = f[0] - b[0], d1 = f[1] - b[1], d2 = f[2] - b[2];
      o[c] = root[static_cast<size_t>(d0 * d0 + d1 * d1 + d2 * d2)];
    }
  }
}

cv::Mat to_bgr(const cv::Mat& f);

// |Y(frame) - Y(bg)| in `rect` (Rec. 601 luma of BGR). Video codecs and most sensors keep luma
// at full resolution but chroma at half (4:2:0): an end located on the colour distance is
// smeared outward by the chroma's wider blur (measured: a red tip 1-1.5 px too far out in the
// field camera), an end located on luma is not.
cv::Mat luma_distance(const cv::Mat& frame, const cv::Mat& bg, cv::Rect rect) {
  cv::Mat out(rect.size(), CV_32F);
  if (frame.type() != CV_8UC3 || bg.type() != CV_8UC3) {
    cv::Mat a, b;
    cv::cvtColor(to_bgr(frame(rect)), a, cv::COLOR_BGR2GRAY);
    cv::cvtColor(to_bgr(bg(rect)), b, cv::COLOR_BGR2GRAY);
    a.convertTo(a, CV_32F);
    b.convertTo(b, CV_32F);
    cv::absdiff(a, b, out);
    return out;
  }
  for (int r = 0; r < rect.height; ++r) {
    const uchar* f = frame.ptr<uchar>(rect.y + r) + 3 * rect.x;
    const uchar* b = bg.ptr<uchar>(rect.y + r) + 3 * rect.x;
    float* o = out.ptr<float>(r);
    for (int c = 0; c < rect.width; ++c, f += 3, b += 3)
      o[c] = std::fabs(0.114f * static_cast<float>(f[0] - b[0]) + 0.587f * static_cast<float>(f[1] - b[1]) +
                       0.299f * static_cast<float>(f[2] - b[2]));
  }
  return out;
}

cv::Mat to_bgr(const cv::Mat& f) {
  if (f.channels() == 3) return f;
  cv::Mat out;
  if (f.channels() == 1) cv::cvtColor(f, out, cv::COLOR_GRAY2BGR);
  else cv::cvtColor(f, out, cv::COLOR_BGRA2BGR);
  return out;
}

// Robust statistics of a frame's difference image, kept so that a later search in a region of
// the frame uses the same thresholds as the whole-frame search.
struct DiffStats {
  double s_med = 0, s_sig = 1;  // of the smoothed difference S
  double d_med = 0, d_sig = 1;  // of D itself
};

// Candidates of one frame, or of the region `roi` of it (D is then that region's difference
// image; `stats` the whole frame's, from an earlier search). Positions are in frame pixels.
FrameData detect(const cv::Mat& D, cv::Rect roi, const cv::Mat& frame, const cv::Mat& bg,
                 const Calibration& cal, const TrackOptions& o, DiffStats* fstats) {
  const cv::Size frame_size = frame.size();
  FrameData fd;
  cv::Mat S;
  cv::GaussianBlur(D, S, cv::Size(0, 0), 1.0);
  if (roi.size() == frame_size) {
    std::tie(fstats->s_med, fstats->s_sig) = robust_stats(S);
    std::tie(fstats->d_med, fstats->d_sig) = robust_stats(D);
  }
  const double med = fstats->s_med, sig = fstats->s_sig;
  const Vec2 roi_off{static_cast<double>(roi.x), static_cast<double>(roi.y)};
  fd.level = fstats->d_med;
  fd.sigma = fstats->d_sig;
  const double thr_lo = med + 2.5 * sig, thr_hi = med + o.threshold_sigma * sig;
  cv::Mat lo = S > thr_lo, hi = S > thr_hi;
  cv::dilate(lo, lo, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(lo, labels, stats, cents, 8, CV_32S);
  std::vector<char> seeded(static_cast<size_t>(n), 0);
  for (int r = 0; r < hi.rows; ++r) {
    const uchar* h = hi.ptr<uchar>(r);
    const int* l = labels.ptr<int>(r);
    for (int c = 0; c < hi.cols; ++c)
      if (h[c]) seeded[static_cast<size_t>(l[c])] = 1;
  }
  const double L = o.javelin.length_m;
  std::function<void(const cv::Mat&, cv::Point, int, cv::Rect, bool)> consider;
  auto split = [&](int i, cv::Rect box, const cv::Mat& lab, cv::Point off) {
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
      const cv::Rect b(box.x + ss.at<int>(j, cv::CC_STAT_LEFT), box.y + ss.at<int>(j, cv::CC_STAT_TOP),
                       ss.at<int>(j, cv::CC_STAT_WIDTH), ss.at<int>(j, cv::CC_STAT_HEIGHT));
      consider(sl, box.tl(), j, b, false);
    }
  };
  consider = [&](const cv::Mat& lab, cv::Point off, int i, cv::Rect box, bool can_split) {
    double m0 = 0, mx = 0, my = 0, mxx = 0, myy = 0, mxy = 0;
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
    if (!(m0 > 0)) return;
    Candidate cd;
    cd.c_px = {mx / m0, my / m0};
    const double cxx = mxx / m0 - cd.c_px.x * cd.c_px.x, cyy = myy / m0 - cd.c_px.y * cd.c_px.y,
                 cxy = mxy / m0 - cd.c_px.x * cd.c_px.y;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double l1 = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det)),
                 l2 = std::max(0.0, tr - l1);
    const double a = 0.5 * std::atan2(2 * cxy, cxx - cyy);
    cd.d_px = {std::cos(a), std::sin(a)};
    cd.elongation = std::sqrt(l1 / std::max(l2, 0.05));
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
    if (!(cd.s_max > cd.s_min)) return;
    Vec2 e1 = cd.c_px + cd.s_min * cd.d_px + roi_off, e2 = cd.c_px + cd.s_max * cd.d_px + roi_off;
    try {
      const Vec2 w1 = to_world(cal.H, e1), w2 = to_world(cal.H, e2);
      cd.length_m = norm(w2 - w1);
      cd.c_w = to_world(cal.H, cd.c_px + roi_off);
    } catch (const std::exception&) {
      return;
    }
    if (!std::isfinite(cd.length_m)) return;
    // A silhouette cut by the image border may be short: allow it if it touches the border.
    const bool at_border = box.x + roi.x <= 1 || box.y + roi.y <= 1 ||
                           box.x + roi.x + box.width >= frame_size.width - 1 ||
                           box.y + roi.y + box.height >= frame_size.height - 1;
    const double min_len = (at_border ? 0.2 : o.min_length_fraction) * L;
    if (cd.length_m < min_len || cd.length_m > o.max_length_fraction * L || cd.elongation < 3.5) {
      // birds and leaves: axis ratio <= 3. A javelin joined to a nearby blob by the low
      // threshold: split the region at the high threshold and try its parts.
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
    fd.cands.push_back(std::move(cd));
  };
  for (int i = 1; i < n; ++i) {
    if (!seeded[static_cast<size_t>(i)] || stats.at<int>(i, cv::CC_STAT_AREA) < 4) continue;
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    // A region larger than the image's half diagonal is background change, not a javelin.
    if (std::hypot(box.width, box.height) > 0.5 * std::hypot(frame_size.width, frame_size.height)) continue;
    consider(labels, cv::Point(0, 0), i, box, true);
  }
  std::sort(fd.cands.begin(), fd.cands.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  constexpr size_t kMaxCandidates = 30;
  if (fd.cands.size() > kMaxCandidates) fd.cands.resize(kMaxCandidates);
  return fd;
}

// Extend a chain from one seed candidate forwards and backwards: constant-velocity prediction
// in the world and a gate. Returns the pick per frame (-1 none) and the chain's total score.
std::pair<std::vector<int>, double> chain_from(const std::vector<FrameData>& fr, const Calibration& cal,
                                               const TrackOptions& o, long seed, int seed_idx) {
  const long n = static_cast<long>(fr.size());
  std::vector<int> pick(static_cast<size_t>(n), -1);
  const double dt = 1.0 / cal.fps, L = o.javelin.length_m;
  const double vgate = o.max_speed_mps * dt;
  pick[static_cast<size_t>(seed)] = seed_idx;
  double total = fr[static_cast<size_t>(seed)].cands[static_cast<size_t>(seed_idx)].score;
  constexpr long kMaxGap = 15;  // frames without a detection before a direction gives up
  for (int dir : {+1, -1}) {
    std::vector<std::pair<long, Vec2>> hist{
        {seed, fr[static_cast<size_t>(seed)].cands[static_cast<size_t>(seed_idx)].c_w}};
    for (long k = seed + dir; k >= 0 && k < n; k += dir) {
      const long gap = std::labs(k - hist.back().first);
      if (gap > kMaxGap) break;
      Vec2 pred = hist.back().second;
      double gate = vgate * static_cast<double>(gap) + 0.3 * L;
      if (hist.size() >= 2) {
        const auto& a = hist[hist.size() - 2];
        const auto& b = hist.back();
        const Vec2 v = (1.0 / static_cast<double>(b.first - a.first)) * (b.second - a.second);
        pred = b.second + static_cast<double>(k - b.first) * v;
        gate = 0.25 * L + 0.5 * norm(v) * static_cast<double>(gap) +
               0.5 * 9.81 * std::pow(gap * dt, 2) + 0.05 * L * static_cast<double>(gap);
      }
      int bi = -1;
      double bc = 1e300;
      const auto& cs = fr[static_cast<size_t>(k)].cands;
      for (size_t i = 0; i < cs.size(); ++i) {
        const double dist = norm(cs[i].c_w - pred);
        if (dist > gate) continue;
        const double cost = dist / gate - 0.2 * cs[i].score / cs[0].score;
        if (cost < bc) {
          bc = cost;
          bi = static_cast<int>(i);
        }
      }
      if (bi < 0) continue;
      pick[static_cast<size_t>(k)] = bi;
      total += cs[static_cast<size_t>(bi)].score;
      hist.push_back({k, cs[static_cast<size_t>(bi)].c_w});
    }
  }
  return {pick, total};
}

// Pick one candidate (or none, -1) per frame: chains grown from the best-supported seeds (a
// candidate plus the best candidates near it in the neighbouring frames); the chain with the
// largest total score wins, so a consistent javelin beats a bird that is sometimes better.
std::vector<int> link(const std::vector<FrameData>& fr, const Calibration& cal,
                      const TrackOptions& o) {
  const long n = static_cast<long>(fr.size());
  const double vgate = o.max_speed_mps / cal.fps, L = o.javelin.length_m;
  struct Seed {
    double support;
    long frame;
    int idx;
  };
  std::vector<Seed> seeds;
  for (long k = 0; k < n; ++k) {
    const auto& cs = fr[static_cast<size_t>(k)].cands;
    for (size_t i = 0; i < std::min<size_t>(cs.size(), 4); ++i) {
      double sc = cs[i].score;
      for (long j : {k - 1, k + 1}) {
        if (j < 0 || j >= n) continue;
        double b = 0;
        for (const auto& q : fr[static_cast<size_t>(j)].cands)
          if (norm(q.c_w - cs[i].c_w) < vgate + 0.3 * L) b = std::max(b, q.score);
        sc += b;
      }
      seeds.push_back({sc, k, static_cast<int>(i)});
    }
  }
  std::sort(seeds.begin(), seeds.end(), [](const Seed& a, const Seed& b) { return a.support > b.support; });
  std::vector<int> best(static_cast<size_t>(n), -1);
  double best_total = -1;
  constexpr size_t kSeeds = 12;
  for (size_t s = 0; s < std::min(kSeeds, seeds.size()); ++s) {
    if (best[static_cast<size_t>(seeds[s].frame)] == seeds[s].idx) continue;  // already in the best chain
    auto [pick, total] = chain_from(fr, cal, o, seeds[s].frame, seeds[s].idx);
    if (total > best_total) {
      best_total = total;
      best = std::move(pick);
    }
  }
  return best;
}

// Result of the sub-pixel measurement of one candidate.
struct Measure {
  bool ok = false;
  Vec2 end_a, end_b;          // ends along +d (b) and -d (a), pixels
  bool cut_a = false, cut_b = false;  // end outside the image / crop
  double level_a = 0, level_b = 0;    // the ends' own profile levels
  double snr = 0;
  Vec2 d_px;
};

double bilinear(const cv::Mat& m, double x, double y, bool& inside) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) {
    inside = false;
    return 0.0;
  }
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// The end along the profile from index `from` (inside the body) walking with step `dir`.
// Returns the sub-sample position (index units) and the end's own level; cut if it runs off.
struct End {
  double pos = 0, level = 0;
  double flank = 0;  // flank width lev / |slope| [samples]
  bool cut = false, ok = false;
};
End find_end(const std::vector<double>& P, const std::vector<char>& valid, long from, int dir,
             long window, double body_level, double noise) {
  End e;
  const long n = static_cast<long>(P.size());
  auto at = [&](long j) { return P[static_cast<size_t>(j)]; };
  // Rough end: the last sample >= a quarter of the body level before the profile stays below
  // it for more than 3 samples.
  long k = from, last_high = from;
  for (; k >= 0 && k < n; k += dir) {
    if (!valid[static_cast<size_t>(k)]) {
      e.cut = true;
      return e;
    }
    if (at(k) >= 0.25 * body_level) last_high = k;
    else if (std::labs(k - last_high) > 3) break;
  }
  if (k < 0 || k >= n) {
    e.cut = true;
    return e;
  }
  // The end's own level. A tip of another colour, or a taper, has a level of its own below
  // the body's: the flank of the end is the outermost rise, from the profile's foot to where
  // that rise flattens (the smoothed slope falls below a quarter of its peak for two samples),
  // whatever the body does further in. Without a clear plateau: the largest value within
  // `window` samples inside the rough end.
  double lev_window = 0;
  for (long j = last_high; std::labs(j - last_high) <= window && j >= 0 && j < n; j -= dir) {
    lev_window = std::max(lev_window, at(j));
    if (j == from) break;
  }
  double lev = lev_window;
  {
    const double foot = std::max(2.0 * noise, 0.05 * lev_window);
    long kf = last_high;
    while (at(kf) >= foot && kf + dir >= 0 && kf + dir < n && valid[static_cast<size_t>(kf + dir)]) kf += dir;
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
  }
  // Outer flank: from the outermost sample >= 0.6 lev to the first one below lo.
  const double hi = 0.6 * lev, lo = std::max(0.15 * lev, 2.0 * noise);
  long khi = last_high;
  for (long j = last_high; std::labs(j - last_high) <= window && j >= 0 && j < n; j -= dir) {
    if (at(j) >= hi) {
      khi = j;
      break;
    }
    if (j == from) break;
  }
  long klo = khi;
  while (at(klo) >= lo) {
    if (klo + dir < 0 || klo + dir >= n || !valid[static_cast<size_t>(klo + dir)]) {
      e.cut = true;
      return e;
    }
    klo += dir;
  }
  // Least-squares line through the flank samples khi..klo; the end is its zero crossing,
  // kept within the sampled flank (a flat flank would run away).
  double sw = 0, ss = 0, sp = 0, sss = 0, ssp = 0;
  for (long j = khi;; j += dir) {
    const double s = static_cast<double>(j), p = at(j);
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
    const double b1 = static_cast<double>(std::min(khi, klo)), b2 = static_cast<double>(std::max(khi, klo));
    pos = std::clamp(pos, b1, b2);
  }
  if (!(e.flank > 0)) e.flank = static_cast<double>(std::labs(klo - khi)) / 0.45;
  e.pos = pos;
  e.level = lev;
  e.ok = true;
  return e;
}

Measure measure(const Candidate& cd, const cv::Mat& D, double L_px, int frame_w, int frame_h) {
  Measure m;
  // Local background level and noise of D in the crop.
  const auto [b0, sig] = robust_stats(D);
  Vec2 c = cd.c_px - Vec2{static_cast<double>(cd.origin.x), static_cast<double>(cd.origin.y)};
  Vec2 d = cd.d_px;
  double s_a = cd.s_min, s_b = cd.s_max;
  const double hw = 0.15 * L_px + 3.0;      // half-width of the strip [px]
  const double ext = 0.3 * L_px + 6.0;      // extra length beyond the region's extent [px]
  constexpr double kStep = 0.5;             // sampling step [px]
  std::vector<double> P;
  std::vector<char> valid;
  double s0 = 0;
  const Vec2 org{static_cast<double>(cd.origin.x), static_cast<double>(cd.origin.y)};
  for (int iter = 0; iter < 3; ++iter) {
    const Vec2 nrm{-d.y, d.x};
    s0 = s_a - ext;
    const long ns = static_cast<long>((s_b - s_a + 2 * ext) / kStep) + 1;
    const long nt = static_cast<long>(2 * hw / kStep) + 1;
    P.assign(static_cast<size_t>(ns), 0.0);
    valid.assign(static_cast<size_t>(ns), 1);
    std::vector<double> tc(static_cast<size_t>(ns), 0.0), wsum(static_cast<size_t>(ns), 0.0);
    for (long i = 0; i < ns; ++i) {
      const double s = s0 + kStep * i;
      double sum = 0, sw = 0, st = 0;
      // A sample is valid when its axis point is inside the image (1 px margin); points of the
      // strip outside the image or the crop contribute nothing.
      const Vec2 pa = c + s * d + org;
      if (pa.x < 1 || pa.y < 1 || pa.x > frame_w - 2 || pa.y > frame_h - 2) valid[static_cast<size_t>(i)] = 0;
      for (long j = 0; j < nt; ++j) {
        const double t = -hw + kStep * j;
        const Vec2 p = c + s * d + t * nrm;
        bool inside = true;
        const double v = bilinear(D, p.x, p.y, inside);
        if (!inside) continue;
        sum += v - b0;
        const double w = std::max(0.0, v - b0 - 2.0 * sig);
        sw += w;
        st += w * t;
      }
      P[static_cast<size_t>(i)] = sum * kStep;
      wsum[static_cast<size_t>(i)] = sw;
      tc[static_cast<size_t>(i)] = sw > 0 ? st / sw : 0.0;
    }
    if (iter == 2) break;
    // Weighted line fit t = a + b s over the interior of the silhouette.
    const double len = s_b - s_a;
    double W = 0, Ss = 0, St = 0, Sss = 0, Sst = 0;
    for (long i = 0; i < ns; ++i) {
      const double s = s0 + kStep * i;
      if (s < s_a + 0.1 * len || s > s_b - 0.1 * len || !valid[static_cast<size_t>(i)]) continue;
      const double w = wsum[static_cast<size_t>(i)];
      W += w;
      Ss += w * s;
      St += w * tc[static_cast<size_t>(i)];
      Sss += w * s * s;
      Sst += w * s * tc[static_cast<size_t>(i)];
    }
    const double den = W * Sss - Ss * Ss;
    if (!(W > 0) || std::fabs(den) < 1e-12) break;
    const double b = (W * Sst - Ss * St) / den, a = (St - b * Ss) / W;
    c = c + a * nrm;
    const double ang = std::atan(b);
    d = Vec2{d.x * std::cos(ang) - d.y * std::sin(ang), d.x * std::sin(ang) + d.y * std::cos(ang)};
  }
  // Noise of one profile sample: sigma of D times sqrt(samples across), with the correlation of
  // bilinear half-pixel sampling (about 2 samples per independent pixel).
  const double noise = sig * std::sqrt(2.0 * hw / 1.0) * 1.0;
  const long ns = static_cast<long>(P.size());
  // Body level: median of the profile over the middle half of the region's extent.
  std::vector<double> mid;
  const long ia = static_cast<long>((s_a - s0) / kStep), ib = static_cast<long>((s_b - s0) / kStep);
  for (long i = ia + (ib - ia) / 4; i <= ib - (ib - ia) / 4; ++i)
    if (i >= 0 && i < ns && valid[static_cast<size_t>(i)]) mid.push_back(P[static_cast<size_t>(i)]);
  if (mid.size() < 3) return m;
  std::nth_element(mid.begin(), mid.begin() + static_cast<long>(mid.size() / 2), mid.end());
  const double body = mid[mid.size() / 2];
  if (!(body > 3.0 * noise)) return m;
  const long centre = (ia + ib) / 2;
  const long window = static_cast<long>(0.15 * L_px / kStep) + 2;
  const End eb = find_end(P, valid, centre, +1, window, body, noise);
  const End ea = find_end(P, valid, centre, -1, window, body, noise);
  m.cut_a = ea.cut || !ea.ok;
  m.cut_b = eb.cut || !eb.ok;
  if (m.cut_a && m.cut_b) return m;
  // A cut end is put at the last valid sample, so that a -> b still runs along the axis.
  auto last_valid = [&](int dir) {
    long j = centre;
    while (j + dir >= 0 && j + dir < ns && valid[static_cast<size_t>(j + dir)]) j += dir;
    return static_cast<double>(j);
  };
  // The zero crossing of a flank is the true end for a tapered end (the tip), but lies half the
  // blur width w outward for a sharp end (fins' trailing edge), whose flank width is w itself.
  // w is common to both ends (motion blur, optics, anti-aliasing): take the narrower flank, at
  // least one pixel, and move each end inward by (w / 2) (w / flank)^2: w / 2 for a sharp end,
  // next to nothing for a taper much longer than w.
  double w = 1.0 / kStep;
  if (!m.cut_a && !m.cut_b) w = std::max(w, std::min(ea.flank, eb.flank));
  else if (!m.cut_a) w = std::max(w, ea.flank);
  else if (!m.cut_b) w = std::max(w, eb.flank);
  auto corr = [&](const End& e) { return 0.5 * w * std::pow(w / std::max(e.flank, w), 2); };
  const double pa = m.cut_a ? last_valid(-1) : ea.pos + corr(ea),
               pb = m.cut_b ? last_valid(+1) : eb.pos - corr(eb);
  m.end_a = org + c + (s0 + kStep * pa) * d;
  m.end_b = org + c + (s0 + kStep * pb) * d;
  m.level_a = ea.level;
  m.level_b = eb.level;
  m.snr = body / std::max(noise, 1e-9);
  m.d_px = d;
  m.ok = true;
  return m;
}

// The two ends of a complete silhouette in the world (b = tip end), for the consistency check.
struct Ends {
  bool complete = false;
  Vec2 tail, tip, e;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Least-squares quadratic in time through the samples `val` of the frames j != i within
// +-half_window of i that have `use[j]`, evaluated at frame i (needs >= 5 samples, some on each
// side: no extrapolation). Returns false when it cannot.
bool predict_quadratic(const std::vector<TrackedFrame>& frames, const std::vector<Vec2>& val,
                       const std::vector<char>& use, long i, long half_window, Vec2& out,
                       bool two_sided = true) {
  const long n = static_cast<long>(frames.size());
  double S[5] = {0, 0, 0, 0, 0}, Rx[3] = {0, 0, 0}, Ry[3] = {0, 0, 0};
  int m = 0, before = 0, after = 0;
  const double ti = frames[static_cast<size_t>(i)].t_s;
  for (long j = std::max(0L, i - half_window); j <= std::min(n - 1, i + half_window); ++j) {
    if (j == i || !use[static_cast<size_t>(j)]) continue;
    const Vec2 v = val[static_cast<size_t>(j)];
    const double u = frames[static_cast<size_t>(j)].t_s - ti;
    double p = 1;
    for (double& x : S) {
      x += p;
      p *= u;
    }
    Rx[0] += v.x, Rx[1] += v.x * u, Rx[2] += v.x * u * u;
    Ry[0] += v.y, Ry[1] += v.y * u, Ry[2] += v.y * u * u;
    ++m;
    (j < i ? before : after) += 1;
  }
  if (m < 5 || (two_sided && (before < 1 || after < 1))) return false;
  const double A[3][3] = {{S[0], S[1], S[2]}, {S[1], S[2], S[3]}, {S[2], S[3], S[4]}};
  auto det3 = [](const double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  const double d = det3(A);
  if (!(std::fabs(d) > 0)) return false;
  auto c0 = [&](const double R[3]) {  // constant term, Cramer's rule
    const double M[3][3] = {{R[0], A[0][1], A[0][2]}, {R[1], A[1][1], A[1][2]}, {R[2], A[2][1], A[2][2]}};
    return det3(M) / d;
  };
  out = {c0(Rx), c0(Ry)};
  return std::isfinite(out.x) && std::isfinite(out.y);
}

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
void combine_ends(TrackResult& res, const std::vector<Ends>& ends, double L, double blur_m,
                  double com_from_tip_m, const Homography& H) {
  constexpr double kOutlier = 4.0, kMinWeight = 0.1, kLenOutlier = 5.0;
  constexpr long kHalfWindow = 6;
  const bool debug = std::getenv("TURBOJAV_TRACK_DEBUG") != nullptr;
  auto& fr = res.frames;
  const long n = static_cast<long>(fr.size());
  std::vector<Vec2> c_tip(static_cast<size_t>(n)), c_tail(static_cast<size_t>(n)), c_mid(static_cast<size_t>(n));
  std::vector<char> use(static_cast<size_t>(n), 0);
  long n_complete = 0;
  for (long i = 0; i < n; ++i) {
    const Ends& en = ends[static_cast<size_t>(i)];
    if (!en.complete) continue;
    c_tip[static_cast<size_t>(i)] = en.tip - (com_from_tip_m + 0.5 * blur_m) * en.e;
    c_tail[static_cast<size_t>(i)] = en.tail + (L - com_from_tip_m + 0.5 * blur_m) * en.e;
    c_mid[static_cast<size_t>(i)] = 0.5 * (c_tip[static_cast<size_t>(i)] + c_tail[static_cast<size_t>(i)]);
    use[static_cast<size_t>(i)] = 1;
    ++n_complete;
  }
  if (n_complete < 8) return;
  // Along-axis residual of each end's estimate about its neighbours' quadratic.
  auto along_resid = [&](const std::vector<Vec2>& val, const std::vector<char>& from, std::vector<double>& r,
                         std::vector<char>& ok) {
    r.assign(static_cast<size_t>(n), 0.0);
    ok.assign(static_cast<size_t>(n), 0);
    for (long i = 0; i < n; ++i) {
      if (!use[static_cast<size_t>(i)]) continue;
      Vec2 P;
      if (!predict_quadratic(fr, val, from, i, kHalfWindow, P)) continue;
      r[static_cast<size_t>(i)] = dot(val[static_cast<size_t>(i)] - P, ends[static_cast<size_t>(i)].e);
      ok[static_cast<size_t>(i)] = 1;
    }
  };
  auto robust_sd = [&](const std::vector<double>& r, const std::vector<char>& ok, const std::vector<char>& in) {
    std::vector<double> a;
    for (long i = 0; i < n; ++i)
      if (ok[static_cast<size_t>(i)] && in[static_cast<size_t>(i)]) a.push_back(std::fabs(r[static_cast<size_t>(i)]));
    // Floor 0.2 % of L (1.4 mm): sharp, clean ends would otherwise get all the weight.
    return a.size() < 5 ? kNaN : std::max(1.4826 * median_of(a), 0.002 * L);
  };
  // Two passes per end: the second predicts from the frames whose end was within kOutlier sds
  // in the first, so that a few wild ends neither spoil their neighbours' predictions nor
  // inflate the end's sd (least squares is not robust on its own).
  auto end_scatter = [&](const std::vector<Vec2>& val, std::vector<double>& r, std::vector<char>& ok,
                         std::vector<char>& inlier) {
    along_resid(val, use, r, ok);
    const double s1 = robust_sd(r, ok, use);
    inlier = use;
    if (!std::isfinite(s1)) return s1;
    for (long i = 0; i < n; ++i)
      if (ok[static_cast<size_t>(i)] && std::fabs(r[static_cast<size_t>(i)]) > kOutlier * s1) inlier[static_cast<size_t>(i)] = 0;
    along_resid(val, inlier, r, ok);
    return robust_sd(r, ok, inlier);
  };
  std::vector<double> r_tip, r_tail;
  std::vector<char> ok_tip, ok_tail, in_tip, in_tail;
  const double s_tip = end_scatter(c_tip, r_tip, ok_tip, in_tip),
               s_tail = end_scatter(c_tail, r_tail, ok_tail, in_tail);
  if (!std::isfinite(s_tip) || !std::isfinite(s_tail)) return;
  const double w_tip = std::clamp(s_tail * s_tail / (s_tip * s_tip + s_tail * s_tail), kMinWeight, 1 - kMinWeight);
  std::vector<Vec2> c(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    if (use[static_cast<size_t>(i)])
      c[static_cast<size_t>(i)] = w_tip * c_tip[static_cast<size_t>(i)] + (1 - w_tip) * c_tail[static_cast<size_t>(i)];
  // Outliers: against the prediction of the combined estimates of the frames that are
  // themselves consistent with their ends' scatter (a first pass on each end's residual).
  // A silhouette much longer or shorter than the clip's usual L + b has a bad end even when
  // its neighbours share the fault (a ghost in the background joined to the tail for several
  // frames): robust spread of the lengths, floor 0.5 % of L.
  std::vector<double> dev;
  for (long i = 0; i < n; ++i)
    if (use[static_cast<size_t>(i)]) dev.push_back(std::fabs(fr[static_cast<size_t>(i)].length_m - L - blur_m));
  const double s_len = std::max(1.4826 * median_of(dev), 0.005 * L);
  std::vector<char> len_bad(static_cast<size_t>(n), 0);
  for (long i = 0; i < n; ++i)
    len_bad[static_cast<size_t>(i)] =
        use[static_cast<size_t>(i)] && std::fabs(fr[static_cast<size_t>(i)].length_m - L - blur_m) > kLenOutlier * s_len;
  std::vector<char> good(static_cast<size_t>(n), 0);
  for (long i = 0; i < n; ++i)
    good[static_cast<size_t>(i)] = use[static_cast<size_t>(i)] && !len_bad[static_cast<size_t>(i)] &&
                                   !(ok_tip[static_cast<size_t>(i)] && std::fabs(r_tip[static_cast<size_t>(i)]) > kOutlier * s_tip) &&
                                   !(ok_tail[static_cast<size_t>(i)] && std::fabs(r_tail[static_cast<size_t>(i)]) > kOutlier * s_tail);
  const double s_c = std::sqrt(w_tip * w_tip * s_tip * s_tip + (1 - w_tip) * (1 - w_tip) * s_tail * s_tail);
  if (debug)
    std::fprintf(stderr, "ends: sd tip %.4f m, tail %.4f m, weight of the tip %.3f, combined sd %.4f m\n", s_tip,
                 s_tail, w_tip, s_c);
  // Attitude: the axis of a frame more than kOutlier robust sds from its neighbours' quadratic
  // in time (two passes, as for the ends) is flagged too (a bird touching one end tilts it);
  // its value is kept.
  std::vector<char> phi_bad(static_cast<size_t>(n), 0);
  {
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
        if (!use[static_cast<size_t>(i)] || !predict_quadratic(fr, phi, in, i, kHalfWindow, P)) continue;
        r[static_cast<size_t>(i)] = phi[static_cast<size_t>(i)].x - P.x;
        ok[static_cast<size_t>(i)] = 1;
        if (in[static_cast<size_t>(i)]) a.push_back(std::fabs(r[static_cast<size_t>(i)]));
      }
      if (a.size() < 5) break;
      // Floor 0.05 deg: a clean release clip's scatter is far below what matters.
      const double sd = std::max(1.4826 * median_of(a), deg_to_rad(0.05));
      for (long i = 0; i < n; ++i) {
        const bool bad = ok[static_cast<size_t>(i)] && std::fabs(r[static_cast<size_t>(i)]) > kOutlier * sd;
        if (pass == 0) in[static_cast<size_t>(i)] = use[static_cast<size_t>(i)] && !bad;
        else phi_bad[static_cast<size_t>(i)] = bad;
      }
    }
  }
  for (long i = 0; i < n; ++i) {
    if (!use[static_cast<size_t>(i)]) continue;
    TrackedFrame& f = fr[static_cast<size_t>(i)];
    const Vec2 e = ends[static_cast<size_t>(i)].e;
    Vec2 best = c[static_cast<size_t>(i)];
    if (phi_bad[static_cast<size_t>(i)]) {
      f.inconsistent = true;
      if (debug) std::fprintf(stderr, "inconsistent %ld: attitude off its neighbours\n", i);
    }
    Vec2 P;
    if (len_bad[static_cast<size_t>(i)]) {
      // Which end is bad: the one whose estimate disagrees with the consistent frames nearby
      // (a wider window, one side allowed: the neighbours may share the fault).
      f.inconsistent = true;
      if (predict_quadratic(fr, c, good, i, 3 * kHalfWindow, P, false)) {
        const double dt = std::fabs(dot(c_tip[static_cast<size_t>(i)] - P, e)) / s_tip,
                     da = std::fabs(dot(c_tail[static_cast<size_t>(i)] - P, e)) / s_tail;
        if (std::min(dt, da) <= kOutlier) best = dt <= da ? c_tip[static_cast<size_t>(i)] : c_tail[static_cast<size_t>(i)];
        if (debug)
          std::fprintf(stderr, "inconsistent %ld: length %+.4f m off; tip %.1f sd, tail %.1f sd\n", i,
                       fr[static_cast<size_t>(i)].length_m - L - blur_m, dt, da);
      }
    } else if (predict_quadratic(fr, c, good, i, kHalfWindow, P)) {
      const double d = std::fabs(dot(best - P, e));
      if (d > kOutlier * s_c) {
        f.inconsistent = true;
        const double dt = std::fabs(dot(c_tip[static_cast<size_t>(i)] - P, e)) / s_tip,
                     da = std::fabs(dot(c_tail[static_cast<size_t>(i)] - P, e)) / s_tail;
        if (std::min(dt, da) <= kOutlier) best = dt <= da ? c_tip[static_cast<size_t>(i)] : c_tail[static_cast<size_t>(i)];
        if (debug)
          std::fprintf(stderr, "inconsistent %ld: %.4f m from the prediction; tip %.1f sd, tail %.1f sd\n", i, d, dt, da);
      }
    }
    f.x_m = best.x;
    f.y_m = best.y;
    try {
      const Vec2 cp = to_pixel(H, best), tp = to_pixel(H, best + com_from_tip_m * e);
      f.u_px = cp.x;
      f.v_px = cp.y;
      f.tip_u_px = tp.x;
      f.tip_v_px = tp.y;
    } catch (const std::exception&) {
      f.u_px = f.v_px = f.tip_u_px = f.tip_v_px = kNaN;
    }
    if (f.inconsistent) f.quality = std::max(1e-3, 0.3 * f.quality);
  }
}

}  // namespace

TrackResult track_video(const std::string& video_path, const Calibration& cal,
                        const TrackOptions& o) {
  o.validate();
  if (!(cal.fps > 0)) throw InvalidInput("Calibration::fps = " + std::to_string(cal.fps) + ", need > 0");
  TrackResult res;
  const double L = o.javelin.length_m;
  {
    std::ifstream probe(video_path, std::ios::binary);
    if (!probe) throw DataError(video_path, 0, "cannot open the file (missing or unreadable)");
    if (probe.peek() == std::ifstream::traits_type::eof())
      throw DataError(video_path, 0, "the file is empty: no frames");
  }
  // Pass 1: count frames and keep evenly spread samples for the background.
  cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
  if (!cap.isOpened()) throw DataError(video_path, 0, "cannot open as a video (unreadable or not a video file)");
  res.container_fps = cap.get(cv::CAP_PROP_FPS);
  const double count_hint = cap.get(cv::CAP_PROP_FRAME_COUNT);
  // Samples stay in memory for the second background: at most about 160 MB of them.
  const double frame_bytes = 3.0 * std::max(1.0, cap.get(cv::CAP_PROP_FRAME_WIDTH)) *
                             std::max(1.0, cap.get(cv::CAP_PROP_FRAME_HEIGHT));
  const size_t want = static_cast<size_t>(std::clamp<double>(
      std::min<double>(o.background_samples, 160e6 / frame_bytes), 5.0, o.background_samples));
  long stride = count_hint > 0 ? std::max(1L, static_cast<long>(count_hint / static_cast<double>(want))) : 1;
  std::vector<cv::Mat> samples;
  std::vector<long> sample_frame;  // frame index of each sample
  long nframes = 0;
  cv::Mat frame;
  while (cap.read(frame)) {
    if (frame.empty()) break;
    frame = to_bgr(frame);
    if (nframes == 0) {
      res.width_px = frame.cols;
      res.height_px = frame.rows;
    } else if (frame.cols != res.width_px || frame.rows != res.height_px) {
      throw DataError(video_path, 0, "frame " + std::to_string(nframes) + " changes size");
    }
    if (nframes % stride == 0) {
      samples.push_back(frame.clone());
      sample_frame.push_back(nframes);
      if (samples.size() >= 2 * want) {  // frame count was unknown or wrong: thin out
        std::vector<cv::Mat> kept;
        std::vector<long> kept_frame;
        for (size_t i = 0; i < samples.size(); i += 2) {
          kept.push_back(samples[i]);
          kept_frame.push_back(sample_frame[i]);
        }
        samples.swap(kept);
        sample_frame.swap(kept_frame);
        stride *= 2;
      }
    }
    ++nframes;
    if (o.progress && nframes % 50 == 0) o.progress(nframes, count_hint > 0 ? static_cast<long>(count_hint) : -1);
  }
  cap.release();
  if (nframes == 0) throw DataError(video_path, 0, "the video has no frames (or cannot be decoded)");
  if (cal.width_px > 0 && (cal.width_px != res.width_px || cal.height_px != res.height_px)) {
    std::ostringstream os;
    os << "the video is " << res.width_px << " x " << res.height_px << " px but the calibration "
       << cal.source << " has image_size " << cal.width_px << " x " << cal.height_px;
    throw DataError(video_path, 0, os.str());
  }
  if (res.container_fps > 0 && std::fabs(res.container_fps - cal.fps) > 1e-3 * cal.fps) {
    std::ostringstream os;
    os << "the video file stores a playback rate of " << res.container_fps
       << " frames/s; times use the calibration's capture rate fps = " << cal.fps;
    res.warnings.push_back(os.str());
  }
  if (samples.size() < 3)
    res.warnings.push_back("only " + std::to_string(samples.size()) +
                           " frames for the background: a javelin that does not move cannot be told from it");
  const cv::Mat bg0 = median_background(samples);
  cv::Mat bg = bg0;

  // Pass 2: candidates in every frame, then linking. Run twice: the second time the background
  // leaves out, in each sample, the javelin found there (a slow clip, where the javelin covers a
  // pixel in about half the frames, would otherwise leave a ghost of it in the median).
  //
  // Speed: the first round searches every whole frame; later rounds search only a region around
  // the javelin the previous round picked (its crop widened by 0.65 javelin lengths + 16 px, so
  // the same silhouette with its measurement margin fits, whatever the new background removes)
  // with the first round's thresholds, and the whole frame where it picked nothing.
  std::vector<FrameData> fr;
  std::vector<int> pick;
  std::vector<DiffStats> dstats(static_cast<size_t>(nframes));
  const cv::Size fsize(res.width_px, res.height_px);
  const cv::Rect whole(0, 0, res.width_px, res.height_px);
  cv::Mat D;
  for (int round = 0; round < o.background_rounds; ++round) {
    std::vector<cv::Rect> roi(static_cast<size_t>(nframes), whole);
    if (round > 0)
      for (long i = 0; i < nframes; ++i) {
        const int p = pick[static_cast<size_t>(i)];
        if (p < 0) continue;
        const Candidate& cd = fr[static_cast<size_t>(i)].cands[static_cast<size_t>(p)];
        const double L_px = (cd.s_max - cd.s_min) * L / std::max(cd.length_m, 1e-9);
        const int grow = static_cast<int>(std::ceil(0.65 * L_px + 16));
        cv::Rect r(cd.origin.x - grow, cd.origin.y - grow, cd.crop.cols + 2 * grow, cd.crop.rows + 2 * grow);
        roi[static_cast<size_t>(i)] = r & whole;
      }
    fr.assign(static_cast<size_t>(nframes), FrameData{});
    cap.open(video_path, cv::CAP_FFMPEG);
    if (!cap.isOpened()) throw DataError(video_path, 0, "cannot re-open the video");
    long k = 0;
    std::vector<double> sigmas;
    while (k < nframes && cap.read(frame)) {
      frame = to_bgr(frame);
      const cv::Rect r = roi[static_cast<size_t>(k)];
      colour_distance(frame, bg, r, D);
      // A frame searched whole for the first time gets its own thresholds.
      DiffStats& st = dstats[static_cast<size_t>(k)];
      fr[static_cast<size_t>(k)] = detect(D, r, frame, bg, cal, o, &st);
      sigmas.push_back(fr[static_cast<size_t>(k)].sigma);
      ++k;
      if (o.progress && k % 10 == 0) o.progress(k, nframes);
    }
    cap.release();
    if (!sigmas.empty()) {
      std::nth_element(sigmas.begin(), sigmas.begin() + static_cast<long>(sigmas.size() / 2), sigmas.end());
      res.noise_sigma = sigmas[sigmas.size() / 2];
    }
    pick = link(fr, cal, o);
    if (std::getenv("TURBOJAV_TRACK_DEBUG")) {  // developer aid: candidates per frame on stderr
      for (long i = 0; i < nframes; ++i) {
        std::fprintf(stderr, "round %d frame %ld pick %d:", round, i, pick[static_cast<size_t>(i)]);
        for (const auto& c : fr[static_cast<size_t>(i)].cands)
          std::fprintf(stderr, " [%.1f,%.1f len %.3f el %.1f sc %.1f]", c.c_px.x, c.c_px.y, c.length_m,
                       c.elongation, c.score);
        std::fprintf(stderr, "\n");
      }
    }
    if (round + 1 == o.background_rounds || samples.size() < 3) break;
    std::vector<cv::Mat> masks(samples.size());
    bool any = false;
    for (size_t j = 0; j < samples.size(); ++j) {
      const long f = sample_frame[j];
      if (f >= nframes || pick[static_cast<size_t>(f)] < 0) continue;
      const Candidate& cd = fr[static_cast<size_t>(f)].cands[static_cast<size_t>(pick[static_cast<size_t>(f)])];
      const double L_px = (cd.s_max - cd.s_min) * L / std::max(cd.length_m, 1e-9);
      const double m = 0.1 * L_px + 4.0, hw = 0.15 * L_px + 4.0;
      const Vec2 nrm{-cd.d_px.y, cd.d_px.x};
      std::vector<cv::Point> poly;
      for (const auto& [s, t] : std::vector<std::pair<double, double>>{
               {cd.s_min - m, -hw}, {cd.s_max + m, -hw}, {cd.s_max + m, hw}, {cd.s_min - m, hw}}) {
        const Vec2 q = cd.c_px + s * cd.d_px + t * nrm;
        poly.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
      }
      masks[j] = cv::Mat::zeros(samples[j].size(), CV_8U);
      cv::fillConvexPoly(masks[j], poly, cv::Scalar(255));
      any = true;
    }
    if (!any) break;
    cv::Mat unknown;
    bg = median_background(samples, masks, bg0, &unknown);
    // Pixels the javelin covers in every sample: the median there would hold the javelin itself
    // (a ghost that joins the silhouette in the frames where it has moved on). Fill them from the
    // background around them instead (Telea inpainting, exact for a smooth sky, an
    // approximation for a textured one), and say so.
    const int n_unknown = cv::countNonZero(unknown);
    if (n_unknown > 0) {
      cv::inpaint(bg, unknown, bg, 3.0, cv::INPAINT_TELEA);
      if (round == 0)
        res.warnings.push_back("the javelin covers " + std::to_string(n_unknown) +
                               " pixels in every background sample: background filled in from around them");
    }
  }
  samples.clear();

  // Measurement of the picked candidates.
  struct Raw {
    bool ok = false;
    Measure m;
    Vec2 wa, wb;  // ends in the world
  };
  std::vector<Raw> raw(static_cast<size_t>(nframes));
  for (long i = 0; i < nframes; ++i) {
    const int p = pick[static_cast<size_t>(i)];
    if (p < 0) continue;
    const Candidate& cd = fr[static_cast<size_t>(i)].cands[static_cast<size_t>(p)];
    const double L_px = (cd.s_max - cd.s_min) * L / std::max(cd.length_m, 1e-9);
    Raw r;
    // Whether the frame has a usable silhouette is decided on the colour distance (what it was
    // detected on); its ends are then measured on luma (full resolution in the codec) unless the
    // javelin's luma contrast is too weak (e.g. a grey-on-grey or isoluminant look).
    const Measure mc = measure(cd, cd.crop, std::max(L_px, 8.0), res.width_px, res.height_px);
    if (!mc.ok) continue;
    const Measure my = measure(cd, cd.crop_y, std::max(L_px, 8.0), res.width_px, res.height_px);
    r.m = my.ok && my.snr >= kLumaSnrFraction * mc.snr ? my : mc;
    r.m.snr = mc.snr;  // quality from the detection signal
    try {
      r.wa = to_world(cal.H, r.m.end_a);
      r.wb = to_world(cal.H, r.m.end_b);
    } catch (const std::exception&) {
      continue;
    }
    r.ok = std::isfinite(r.wa.x) && std::isfinite(r.wa.y) && std::isfinite(r.wb.x) && std::isfinite(r.wb.y);
    // A silhouette cut by the border must still show half the javelin for a usable axis.
    if (r.ok && (r.m.cut_a || r.m.cut_b) && norm(r.wb - r.wa) < 0.5 * L) r.ok = false;
    raw[static_cast<size_t>(i)] = r;
  }
  // Blur estimate: median excess length of complete silhouettes (used for cut ones).
  std::vector<double> excess;
  for (auto& r : raw)
    if (r.ok && !r.m.cut_a && !r.m.cut_b) excess.push_back(norm(r.wb - r.wa) - L);
  double blur_m = 0;
  if (!excess.empty()) {
    std::nth_element(excess.begin(), excess.begin() + static_cast<long>(excess.size() / 2), excess.end());
    blur_m = std::max(0.0, excess[excess.size() / 2]);
  }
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
      std::swap(r.wa, r.wb);
      std::swap(r.m.end_a, r.m.end_b);
      std::swap(r.m.cut_a, r.m.cut_b);
      std::swap(r.m.level_a, r.m.level_b);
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
    long lastok = -1;
    for (long i = r0; i <= r1; ++i) {
      const auto& r = raw[static_cast<size_t>(i)];
      if (!r.ok) continue;
      if (lastok >= 0) {
        const Vec2 v = mid[static_cast<size_t>(i)] - mid[static_cast<size_t>(lastok)];
        const double sp = norm(v);
        // A displacement well above the measurement noise (a few mm) votes by its direction.
        if (sp > 0.02 * L) vote_motion += dot(v, dir[static_cast<size_t>(i)]) / sp;
      }
      // Fins at b: the b end carries more signal than the a end.
      const double la = r.m.level_a, lb = r.m.level_b;
      if (la + lb > 0 && !r.m.cut_a && !r.m.cut_b) vote_fins += (lb - la) / (la + lb);
      lastok = i;
    }
    // b is the tip if the motion says so; fins at b say the tip is a.
    const double vote = vote_motion - 0.5 * vote_fins;
    if (vote < 0) {
      for (long i = r0; i <= r1; ++i) {
        auto& r = raw[static_cast<size_t>(i)];
        if (!r.ok) continue;
        std::swap(r.wa, r.wb);
        std::swap(r.m.end_a, r.m.end_b);
        std::swap(r.m.cut_a, r.m.cut_b);
        std::swap(r.m.level_a, r.m.level_b);
        dir[static_cast<size_t>(i)] = -1.0 * dir[static_cast<size_t>(i)];
      }
    }
  }
  // Place tip and centre of mass by geometry. After the swaps: b = tip end, a = tail end.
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
      const double rel = (f.length_m - L - blur_m) / L;
      q *= std::exp(-0.5 * (rel / 0.1) * (rel / 0.1));
    } else if (!r.m.cut_b) {
      tip = r.wb - (0.5 * blur_m) * e;  // tip end seen, tail cut by the border
      f.partial = true;
      q *= 0.3;
    } else {
      tip = r.wa + (L + 0.5 * blur_m) * e;  // tail end seen, tip cut by the border
      f.partial = true;
      q *= 0.3;
    }
    const Vec2 com = tip - o.javelin.com_from_tip_m * e;
    f.x_m = com.x;
    f.y_m = com.y;
    f.phi_rad = std::atan2(e.y, e.x);
    try {
      const Vec2 cp = to_pixel(cal.H, com), tp = to_pixel(cal.H, tip);
      f.u_px = cp.x;
      f.v_px = cp.y;
      f.tip_u_px = tp.x;
      f.tip_v_px = tp.y;
    } catch (const std::exception&) {
      f.u_px = f.v_px = f.tip_u_px = f.tip_v_px = kNaN;
    }
    // Quality is reported in (0, 1]: a found frame never reports 0.
    f.quality = std::clamp(q, 1e-3, 1.0);
    if (std::getenv("TURBOJAV_TRACK_DEBUG"))  // developer aid: per-frame measurement on stderr
      std::fprintf(stderr, "meas %ld snr %.2f len_m %.4f blur_m %.4f cut %d %d lev %.1f %.1f end_a %.2f %.2f end_b %.2f %.2f\n",
                   i, r.m.snr, f.length_m, blur_m, r.m.cut_a, r.m.cut_b, r.m.level_a, r.m.level_b,
                   r.m.end_a.x, r.m.end_a.y, r.m.end_b.x, r.m.end_b.y);
    if (f.partial) ++n_partial;
    ++res.n_found;
  }
  {
    std::vector<Ends> ends(static_cast<size_t>(nframes));
    for (long i = 0; i < nframes; ++i) {
      const auto& r = raw[static_cast<size_t>(i)];
      if (!r.ok || r.m.cut_a || r.m.cut_b) continue;
      ends[static_cast<size_t>(i)] = {true, r.wa, r.wb, dir[static_cast<size_t>(i)]};
    }
    combine_ends(res, ends, L, blur_m, o.javelin.com_from_tip_m, cal.H);
  }
  // A javelin that moves less than two of its lengths during the clip covers some pixels in
  // more than half the frames: the median background then holds part of it.
  {
    long first = -1, lastf = -1;
    for (long i = 0; i < nframes; ++i)
      if (res.frames[static_cast<size_t>(i)].quality > 0) {
        if (first < 0) first = i;
        lastf = i;
      }
    if (first >= 0 && lastf > first) {
      const auto& a = res.frames[static_cast<size_t>(first)];
      const auto& b = res.frames[static_cast<size_t>(lastf)];
      const double moved = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) / L;
      if (moved < 2.0) {
        std::ostringstream os;
        os.precision(2);
        os << "the javelin moves only " << moved << " of its lengths during the clip (need 2 for a"
           << " clean background from the clip itself): expect worse accuracy";
        res.warnings.push_back(os.str());
      }
    }
  }
  if (res.n_found == 0) {
    res.status = TrackStatus::kNotFound;
    res.message = "the javelin was not found in any of the " + std::to_string(nframes) + " frames";
  } else if (res.n_found < nframes || n_partial > 0) {
    res.status = TrackStatus::kPartial;
    std::ostringstream os;
    os << "javelin found in " << res.n_found << " of " << nframes << " frames";
    if (n_partial) os << " (" << n_partial << " with one end outside the image)";
    res.message = os.str();
  } else {
    res.status = TrackStatus::kOk;
    res.message = "javelin found in all " + std::to_string(nframes) + " frames";
  }

  // Pass 3 (optional): the checking video.
  if (!o.overlay_path.empty()) {
    cap.open(video_path, cv::CAP_FFMPEG);
    const double ofps = res.container_fps > 0 ? res.container_fps : 30.0;
    const std::string tmp = o.overlay_path + ".tmp.mp4";
    cv::VideoWriter wr(tmp, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), ofps,
                       cv::Size(res.width_px, res.height_px));
    if (!wr.isOpened()) throw DataError(o.overlay_path, 0, "cannot write the overlay video");
    for (long i = 0; i < nframes && cap.read(frame); ++i) {
      frame = to_bgr(frame);
      const auto& f = res.frames[static_cast<size_t>(i)];
      const auto& r = raw[static_cast<size_t>(i)];
      if (f.quality > 0) {
        constexpr int kShift = 4;  // fixed-point sub-pixel drawing
        auto P = [](double u, double v) {
          return cv::Point(static_cast<int>(std::lround(u * 16)), static_cast<int>(std::lround(v * 16)));
        };
        // Axis yellow; magenta for a flagged frame (partial or inconsistent) to look at first.
        const cv::Scalar axis = f.partial || f.inconsistent ? cv::Scalar(255, 0, 255) : cv::Scalar(0, 255, 255);
        cv::line(frame, P(r.m.end_a.x, r.m.end_a.y), P(r.m.end_b.x, r.m.end_b.y), axis, 1, cv::LINE_AA, kShift);
        cv::circle(frame, P(f.u_px, f.v_px), 4 * 16, {0, 255, 0}, 1, cv::LINE_AA, kShift);
        cv::drawMarker(frame, cv::Point(static_cast<int>(std::lround(f.tip_u_px)),
                                        static_cast<int>(std::lround(f.tip_v_px))),
                       {0, 0, 255}, cv::MARKER_TILTED_CROSS, 8, 1);
      }
      std::ostringstream os;
      os.precision(3);
      os << "frame " << i << "  t " << std::fixed << f.t_s << " s  q " << f.quality
         << (f.inconsistent ? "  inconsistent" : "") << (f.partial ? "  partial" : "");
      cv::putText(frame, os.str(), {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 255}, 1, cv::LINE_AA);
      wr.write(frame);
      if (o.progress && (i + 1) % 10 == 0) o.progress(i + 1, nframes);
    }
    wr.release();
    if (std::rename(tmp.c_str(), o.overlay_path.c_str()) != 0)
      throw DataError(o.overlay_path, 0, "cannot move the overlay video into place");
  }
  return res;
}

Track TrackResult::to_track(const std::string& source, bool complete_only) const {
  Track t;
  t.source = source;
  double prev = 0;
  bool first = true;
  for (const auto& f : frames) {
    if (!(f.quality > 0) || (complete_only && (f.partial || f.inconsistent))) continue;
    double phi = f.phi_rad;
    if (!first) phi = prev + wrap_pi(phi - prev);
    t.t_s.push_back(f.t_s);
    t.x_m.push_back(f.x_m);
    t.y_m.push_back(f.y_m);
    t.phi_rad.push_back(phi);
    prev = phi;
    first = false;
  }
  if (t.size() == 0)
    throw DataError(source, 0, complete_only ? "no frame with the whole javelin in view"
                                             : "no frame with the javelin found");
  return t;
}

std::string TrackResult::csv() const {
  std::ostringstream os;
  os << "frame,t_s,x_m,y_m,phi_deg,u_px,v_px,quality\n";
  for (const auto& f : frames) {
    if (f.quality > 0)
      os << f.frame << "," << format_double(f.t_s) << "," << format_double(f.x_m) << ","
         << format_double(f.y_m) << "," << format_double(rad_to_deg(f.phi_rad)) << ","
         << format_double(f.u_px) << "," << format_double(f.v_px) << ","
         << format_double(f.quality) << "\n";
    else  // not found: listed as a comment line that CSV readers skip; never interpolated
      os << "# not found: " << f.frame << "," << format_double(f.t_s) << ",,,,,,0\n";
  }
  return os.str();
}

std::string TrackResult::brief_report() const {
  std::ostringstream os;
  os << message << "; " << width_px << " x " << height_px << " px, noise sigma "
     << noise_sigma << " (colour distance)";
  for (const auto& w : warnings) os << "\nwarning: " << w;
  return os.str();
}

std::array<double, 2> fit_gravity(const Track& tr, double max_time_s) {
  std::vector<double> t, y;
  for (size_t i = 0; i < tr.size(); ++i)
    if (tr.t_s[i] <= tr.t_s[0] + max_time_s) {
      t.push_back(tr.t_s[i]);
      y.push_back(tr.y_m[i]);
    }
  if (t.size() < 5)
    throw DataError(tr.source, 0, "fit_gravity: " + std::to_string(t.size()) +
                                      " samples within max_time_s, need at least 5");
  // Least squares y = a + b tau + c tau^2 with tau = t - mean(t) (conditioning); g = -2c.
  const double tm = std::accumulate(t.begin(), t.end(), 0.0) / static_cast<double>(t.size());
  double S[5] = {0, 0, 0, 0, 0}, R[3] = {0, 0, 0};
  for (size_t i = 0; i < t.size(); ++i) {
    const double u = t[i] - tm;
    double p = 1;
    for (double& s : S) {
      s += p;
      p *= u;
    }
    R[0] += y[i];
    R[1] += y[i] * u;
    R[2] += y[i] * u * u;
  }
  // Normal equations (3x3) by Cramer's rule.
  const double A[3][3] = {{S[0], S[1], S[2]}, {S[1], S[2], S[3]}, {S[2], S[3], S[4]}};
  auto det3 = [](const double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
           M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  const double dA = det3(A);
  if (!(std::fabs(dA) > 0)) throw DataError(tr.source, 0, "fit_gravity: degenerate sample times");
  double coef[3];
  for (int c = 0; c < 3; ++c) {
    double M[3][3];
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) M[r][q] = q == c ? R[r] : A[r][q];
    coef[c] = det3(M) / dA;
  }
  double ss = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const double u = t[i] - tm;
    const double e = y[i] - (coef[0] + coef[1] * u + coef[2] * u * u);
    ss += e * e;
  }
  const double s2 = ss / static_cast<double>(t.size() - 3);
  // Variance of c: s2 * (A^-1)_22 = s2 * cofactor_22 / det.
  const double cof22 = S[0] * S[2] - S[1] * S[1];
  const double var_c = s2 * cof22 / dA;
  return {-2.0 * coef[2], 2.0 * std::sqrt(std::max(0.0, var_c))};
}

}  // namespace turbojav
