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

// Candidates of one frame, or of the region `roi` of it (D is then that region's difference
// image; `stats` the whole frame's, from an earlier search). Positions are in frame pixels.
FrameData detect(const cv::Mat& D, cv::Rect roi, const cv::Mat& frame, const cv::Mat& bg,
                 const Calibration& cal, const TrackOptions& o, DiffStats* fstats,
                 double min_elongation = kMinElongation) {
  const cv::Size frame_size = frame.size();
  FrameData fd;
  // Pass: smoothing and the noise statistics (of the whole frame only; a roi reuses them).
  cv::Mat S;
  cv::GaussianBlur(D, S, cv::Size(0, 0), 1.0);
  if (roi.size() == frame_size) {
    std::tie(fstats->s_med, fstats->s_sig) = robust_stats(S);
    fstats->s_sig = std::max(fstats->s_sig, tail_scale(S, fstats->s_med));
    std::tie(fstats->d_med, fstats->d_sig) = robust_stats(D);
  }
  const double med = fstats->s_med, sig = fstats->s_sig;
  fd.level = fstats->d_med;
  fd.sigma = fstats->d_sig;
  // Pass: hysteresis regions, the low threshold's components seeded by the high threshold.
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
  // Pass: each seeded region of a plausible size as a candidate.
  RegionScan scan{S,   D,          hi,     frame,  bg,       cal,           o,
                  roi, frame_size, thr_lo, thr_hi, fd.cands, min_elongation};
  for (int i = 1; i < n; ++i) {
    if (!seeded[static_cast<size_t>(i)] || stats.at<int>(i, cv::CC_STAT_AREA) < 4) continue;
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    // A region larger than the image's half diagonal is background change, not a javelin.
    if (std::hypot(box.width, box.height) > 0.5 * std::hypot(frame_size.width, frame_size.height))
      continue;
    scan.consider(labels, cv::Point(0, 0), i, box, true);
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
// the javelin's length in pixels at the nearest pick. False where it cannot.
bool predict_pick(const std::vector<FrameData>& fr, const std::vector<int>& pick, long k,
                  Vec2& c_w, double& length_px, double L) {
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
  c_w = {coef(0, 0), coef(0, 1)};
  length_px = picked(nearest).length_px(L);
  return std::isfinite(c_w.x) && std::isfinite(c_w.y);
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
      Vec2 c_w;
      double l_px = 0;
      any = pick[static_cast<size_t>(k)] < 0 && !tried[static_cast<size_t>(k)] &&
            predict_pick(fr, pick, k, c_w, l_px, L);
    }
    if (!any) break;
    cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
    if (!cap.isOpened()) throw DataError(video_path, 0, "cannot re-open the video");
    long filled_now = 0;
    cv::Mat frame, D;
    for (long k = 0; k < n && cap.grab(); ++k) {
      if (pick[static_cast<size_t>(k)] >= 0 || tried[static_cast<size_t>(k)]) continue;
      Vec2 c_w, c_px;
      double l_px = 0;
      if (!predict_pick(fr, pick, k, c_w, l_px, L)) continue;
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
      FrameData got = detect(D, r, frame, bg, cal, o, &dstats[static_cast<size_t>(k)],
                             kGuidedMinElongation);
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
