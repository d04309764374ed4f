// Pass 1 of track_video(): background samples and the per-pixel median background; the
// colour and luma distances to it.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "track_passes.hpp"
#include "turbojav/errors.hpp"

namespace turbojav::track_detail {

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

// Per-pixel, per-channel median of the sample frames.
// With masks (CV_8U, same size, non-zero = the javelin was seen there; may be empty), a
// sample's pixel under its mask is left out; a pixel masked in every sample uses them all.
// With `prev` (the median of the same samples without masks), only the pixels masked in some
// sample are recomputed: elsewhere the result is the same median.
// `unknown` (if given) gets the pixels masked in every sample: no sample shows the background
// there (a javelin that moves less than its length between the first and last sample).
cv::Mat median_background(const std::vector<cv::Mat>& samples, const std::vector<cv::Mat>& masks,
                          const cv::Mat& prev, cv::Mat* unknown) {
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

namespace {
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
}  // namespace

// Colour distance |frame - bg| (Euclidean over the channels) in `roi`, into `out` (CV_32F, roi
// size; its buffer is reused from frame to frame). 8-bit BGR goes through a table of square
// roots of the integer sum of squares (the same float values as the general path below).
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
      o[c] = std::fabs(0.114f * static_cast<float>(f[0] - b[0]) +
                       0.587f * static_cast<float>(f[1] - b[1]) +
                       0.299f * static_cast<float>(f[2] - b[2]));
  }
  return out;
}

cv::Mat to_bgr(const cv::Mat& f) {
  if (f.channels() == 3) return f;
  cv::Mat out;
  if (f.channels() == 1)
    cv::cvtColor(f, out, cv::COLOR_GRAY2BGR);
  else
    cv::cvtColor(f, out, cv::COLOR_BGRA2BGR);
  return out;
}

BackgroundSamples read_background_samples(const std::string& video_path, const Calibration& cal,
                                          const TrackOptions& o, TrackResult& res) {
  // Pass 1: count frames and keep evenly spread samples for the background.
  BackgroundSamples bs;
  auto& samples = bs.samples;
  auto& sample_frame = bs.sample_frame;
  long& nframes = bs.nframes;
  cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
  if (!cap.isOpened())
    throw DataError(video_path, 0, "cannot open as a video (unreadable or not a video file)");
  res.container_fps = cap.get(cv::CAP_PROP_FPS);
  const double count_hint = cap.get(cv::CAP_PROP_FRAME_COUNT);
  // Samples stay in memory for the second background: at most about 160 MB of them.
  const double frame_bytes = 3.0 * std::max(1.0, cap.get(cv::CAP_PROP_FRAME_WIDTH)) *
                             std::max(1.0, cap.get(cv::CAP_PROP_FRAME_HEIGHT));
  const size_t want = static_cast<size_t>(std::clamp<double>(
      std::min<double>(o.background_samples, 160e6 / frame_bytes), 5.0, o.background_samples));
  long stride =
      count_hint > 0 ? std::max(1L, static_cast<long>(count_hint / static_cast<double>(want))) : 1;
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
    if (o.progress && nframes % 50 == 0)
      o.progress(nframes, count_hint > 0 ? static_cast<long>(count_hint) : -1);
  }
  cap.release();
  if (nframes == 0)
    throw DataError(video_path, 0, "the video has no frames (or cannot be decoded)");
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
    res.warnings.push_back(
        "only " + std::to_string(samples.size()) +
        " frames for the background: a javelin that does not move cannot be told from it");
  return bs;
}

int refine_background(const BackgroundSamples& bs, const std::vector<FrameData>& fr,
                      const std::vector<int>& pick, double L, const cv::Mat& bg0, cv::Mat& bg) {
  const auto& samples = bs.samples;
  const auto& sample_frame = bs.sample_frame;
  const long nframes = bs.nframes;
  std::vector<cv::Mat> masks(samples.size());
  bool any = false;
  for (size_t j = 0; j < samples.size(); ++j) {
    const long f = sample_frame[j];
    if (f >= nframes || pick[static_cast<size_t>(f)] < 0) continue;
    const Candidate& cd =
        fr[static_cast<size_t>(f)].cands[static_cast<size_t>(pick[static_cast<size_t>(f)])];
    const double L_px = cd.length_px(L);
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
  if (!any) return -1;
  cv::Mat unknown;
  bg = median_background(samples, masks, bg0, &unknown);
  // Pixels the javelin covers in every sample: the median there would hold the javelin itself
  // (a ghost that joins the silhouette in the frames where it has moved on). Fill them from the
  // background around them instead (Telea inpainting, exact for a smooth sky, an
  // approximation for a textured one).
  const int n_unknown = cv::countNonZero(unknown);
  if (n_unknown > 0) cv::inpaint(bg, unknown, bg, 3.0, cv::INPAINT_TELEA);
  return n_unknown;
}

}  // namespace turbojav::track_detail
