// Pass 3 of track_video() (optional): the checking video, with the axis (magenta on flagged
// frames), the centre of mass and the tip drawn on every frame.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "track_passes.hpp"
#include "turbojav/errors.hpp"

namespace turbojav::track_detail {

void write_overlay(const std::string& video_path, const TrackResult& res,
                   const std::vector<Raw>& raw, const TrackOptions& o) {
  if (o.overlay_path.empty()) return;
  cv::VideoCapture cap(video_path, cv::CAP_FFMPEG);
  const long nframes = static_cast<long>(res.frames.size());
  cv::Mat frame;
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
        return cv::Point(static_cast<int>(std::lround(u * 16)),
                         static_cast<int>(std::lround(v * 16)));
      };
      // Axis yellow; magenta for a flagged frame (partial or inconsistent) to look at first.
      const cv::Scalar axis =
          f.partial || f.inconsistent ? cv::Scalar(255, 0, 255) : cv::Scalar(0, 255, 255);
      cv::line(frame, P(r.m.end_a.x, r.m.end_a.y), P(r.m.end_b.x, r.m.end_b.y), axis, 1,
               cv::LINE_AA, kShift);
      cv::circle(frame, P(f.u_px, f.v_px), 4 * 16, {0, 255, 0}, 1, cv::LINE_AA, kShift);
      cv::drawMarker(frame,
                     cv::Point(static_cast<int>(std::lround(f.tip_u_px)),
                               static_cast<int>(std::lround(f.tip_v_px))),
                     {0, 0, 255}, cv::MARKER_TILTED_CROSS, 8, 1);
    }
    std::ostringstream os;
    os.precision(3);
    os << "frame " << i << "  t " << std::fixed << f.t_s << " s  q " << f.quality
       << (f.inconsistent ? "  inconsistent" : "") << (f.partial ? "  partial" : "");
    cv::putText(frame, os.str(), {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 255}, 1,
                cv::LINE_AA);
    wr.write(frame);
    if (o.progress && (i + 1) % 10 == 0) o.progress(i + 1, nframes);
  }
  wr.release();
  if (std::rename(tmp.c_str(), o.overlay_path.c_str()) != 0)
    throw DataError(o.overlay_path, 0, "cannot move the overlay video into place");
}

}  // namespace turbojav::track_detail
