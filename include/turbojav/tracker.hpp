#pragma once
/// @file tracker.hpp
/// @brief The video tracker: camera calibration (plane homography from marker points), the
/// per-frame javelin measurement (tip, axis, centre of mass placed by geometry) and the
/// options/results of track_video(). OpenCV stays inside src/tracker/.
///
/// Geometry. The camera sees the throwing plane (world x downrange, y up, metres) through a
/// homography H: s [u v 1]^T = H [x y 1]^T, pixels with integer coordinates at pixel centres,
/// v down. The tracker finds the two ends of the javelin's silhouette along its axis, maps them
/// to the world, and uses the known length l: with the ends E_tip, E_tail (world), the axis unit
/// vector is e = (E_tip - E_tail) / |E_tip - E_tail|, the middle M = (E_tip + E_tail) / 2 (motion
/// blur over the exposure lengthens the silhouette symmetrically, so M is the middle at
/// mid-exposure), the tip is T = M + (l / 2) e and the centre of mass C = T - com_from_tip_m e.
/// phi = atan2(e_y, e_x). The silhouette centroid is never used for C (the fins shift it).
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "turbojav/javelin.hpp"
#include "turbojav/status.hpp"
#include "turbojav/track.hpp"

namespace turbojav {

/// One calibration marker: its image position and its position in the throwing plane.
struct CalibPoint {
  double u_px = 0, v_px = 0;  ///< image column, row (integer = pixel centre)
  double x_m = 0, y_m = 0;    ///< world position in the throwing plane
};

/// Plane-to-image homography, row-major 3x3, normalised so that H[8] = 1 when possible.
class Homography {
 public:
  Homography() = default;
  explicit Homography(const std::array<double, 9>& h) : h_(h) {}
  /// @brief Fit from >= 4 points (normalised DLT, then Gauss-Newton on the image residuals).
  /// @throws InvalidInput if fewer than 4 points, the world or image points are (nearly)
  /// collinear, or the fit is degenerate
  static Homography fit(const std::vector<CalibPoint>& points);
  /// World (x_m, y_m) -> pixel (u_px, v_px). @throws InvalidInput if the point maps to infinity
  std::array<double, 2> to_pixel(double x_m, double y_m) const;
  /// Pixel (u_px, v_px) -> world (x_m, y_m) through the inverse homography.
  std::array<double, 2> to_world(double u_px, double v_px) const;
  /// Local scale at a world point: pixels per metre along direction (cos a, sin a).
  double px_per_m(double x_m, double y_m, double a_rad = 0.0) const;
  const std::array<double, 9>& matrix() const { return h_; }

 private:
  std::array<double, 9> h_{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// Lens distortion in OpenCV's model (Brown-Conrady with k1, k2, p1, p2, k3): a point of the
/// ideal pinhole image x' = (u - cx) / fx, y' = (v - cy) / fy with r^2 = x'^2 + y'^2 is recorded at
/// x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x' y' + p2 (r^2 + 2 x'^2),
/// y'' = y' (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y'^2) + 2 p2 x' y',
/// u = fx x'' + cx, v = fy y'' + cy (pixels as everywhere: integer = pixel centre).
struct LensDistortion {
  bool enabled = false;  ///< false: pixels are used as recorded
  std::array<double, 9> camera_matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< K row-major [px]
  std::array<double, 5> dist_coeffs{0, 0, 0, 0, 0};                ///< k1, k2, p1, p2, k3
  /// Ideal (undistorted) pixel -> recorded pixel (the model above).
  std::array<double, 2> distort(double u_px, double v_px) const;
  /// Recorded pixel -> ideal pixel (cv::undistortPoints with P = K).
  std::array<double, 2> undistort(double u_px, double v_px) const;
};

/// A camera calibration file (see data/footage/README.md).
struct Calibration {
  std::string source;               ///< file it came from
  std::string camera;               ///< "release", "field" or other text
  double fps = 0;                   ///< capture rate [frames per second]
  double t0_s = 0;                  ///< time since release of the middle of frame 0's exposure
  int width_px = 0, height_px = 0;  ///< image_size (0 = not given)
  std::vector<CalibPoint> points;   ///< markers as recorded (distorted pixels)
  LensDistortion lens;              ///< camera_matrix + dist_coeffs when given
  Homography H;                     ///< world -> ideal (undistorted) pixel, fitted from the points
  double reprojection_rms_px = 0;   ///< rms of the markers' image residuals under H (+ lens)
  /// Time of frame n [s]: t0_s + n / fps.
  double frame_time_s(long n) const { return t0_s + static_cast<double>(n) / fps; }
  /// Recorded pixel -> world: undistort, then the inverse homography.
  std::array<double, 2> to_world(double u_px, double v_px) const;
  /// World -> recorded pixel: the homography, then the lens distortion.
  /// @throws InvalidInput if the point maps to infinity
  std::array<double, 2> to_pixel(double x_m, double y_m) const;
};

/// @brief Read and check a calibration JSON: {"camera", "fps", "t0_s", "image_size", "points":
/// [{"pixel": [u, v], "world": [x, y]}, ...], optional "camera_matrix": [[fx, 0, cx], [0, fy,
/// cy], [0, 0, 1]] with "dist_coeffs": [k1, k2, p1, p2, k3] (OpenCV's; 4 values = k3 of 0; both or
/// neither)}; other keys ignored; t0_s defaults to 0. With a lens model the marker pixels are
/// undistorted before the homography is fitted.
/// @throws DataError naming the file and the field (missing, not a number, fps <= 0, fewer than
/// 4 points, collinear points, a camera_matrix not 3 x 3 or with fx, fy <= 0, dist_coeffs of
/// another size, non-finite values, only one of the two lens fields)
Calibration read_calibration_json(const std::string& path);

/// The calibration beside a video: "clip.mp4" -> "clip.calib.json". Empty if it does not exist.
std::string default_calibration_path(const std::string& video_path);

/// Options of track_video().
struct TrackOptions {
  JavelinModel javelin;               ///< length_m and com_from_tip_m are used
  double threshold_sigma = 5.0;       ///< detection threshold on the background difference, in
                                      ///< robust noise standard deviations
  double end_fraction = 0.3;          ///< an end of the silhouette is where the along-axis profile
                                      ///< falls to this fraction of the body's level
  int background_samples = 41;        ///< frames sampled for the per-pixel median background
  int background_rounds = 2;          ///< detect, then re-estimate the background leaving out the
                                      ///< javelin found in each sample; this many times in all
  double max_speed_mps = 60.0;        ///< gate for frame-to-frame motion of the centre of mass
  double min_length_fraction = 0.45;  ///< a candidate's silhouette must be at least this
                                      ///< fraction of length_m in the world ...
  double max_length_fraction = 2.5;   ///< ... and at most this (motion blur lengthens it)
  std::string overlay_path;           ///< non-empty: write a checking video here
  /// Place the ends by the joint fit of the blurred outline to each frame's along-axis profile,
  /// the known length a prior (false: each end from its own flank, the tracker before #15's
  /// silhouette fit; kept for comparison)
  bool silhouette_fit = true;
  /// Progress callback (frames done, frames expected or -1); called every few frames.
  std::function<void(long, long)> progress;
  /// @throws InvalidInput naming the field
  void validate() const;
};

/// One frame of the result. quality = 0: not found (the numbers are then NaN and never
/// interpolated); 0 < quality <= 1 otherwise (1 = complete silhouette with good contrast).
struct TrackedFrame {
  long frame = 0;
  double t_s = 0;
  double x_m = 0, y_m = 0, phi_rad = 0;  ///< centre of mass and attitude
  double u_px = 0, v_px = 0;             ///< centre of mass in the image
  double tip_u_px = 0, tip_v_px = 0;     ///< tip at mid-exposure in the image
  double length_m = 0;                   ///< measured silhouette length (blur included)
  double quality = 0;
  /// 1-sigma uncertainty of the centre of mass along the body axis and across it [m], and of
  /// phi [rad] (NaN when not found): the frame's scatter about the clip's own smooth motion plus
  /// a systematic part per pixel of the end measurement (see README, tracker section).
  double sigma_along_m = 0, sigma_cross_m = 0, sigma_phi_rad = 0;
  bool partial = false;  ///< one end outside the image: placed from the other
  /// Length or position disagrees with the track's own smooth motion (one end mis-measured, a
  /// distractor touching): placed from the end that agrees with a local quadratic through the
  /// neighbouring frames, or kept as measured if neither does; quality x 0.3 either way.
  bool inconsistent = false;
};

/// How a tracking run ended, in the one status family (status.hpp): kOk, kPartial (some frames
/// lost or an end placed from the other), kNotFound (no target in any frame).
using TrackStatus = Status;

struct TrackResult {
  TrackStatus status = TrackStatus::kNotFound;
  std::string message;
  std::vector<std::string> warnings;  ///< e.g. container rate != capture rate
  std::vector<TrackedFrame> frames;   ///< one per decoded frame
  long n_found = 0;
  double container_fps = 0;  ///< playback rate stored in the video file
  int width_px = 0, height_px = 0;
  double noise_sigma = 0;  ///< robust noise level of the background difference
  /// Found frames as a Track (phi unwrapped to be continuous, with the per-frame sigmas);
  /// complete_only leaves out the partial frames (one end outside the image) and the
  /// inconsistent ones.
  /// @throws DataError if no frame is left
  Track to_track(const std::string& source, bool complete_only = false) const;
  /// CSV frame,t_s,x_m,y_m,phi_deg,u_px,v_px,quality,sigma_along_m,sigma_cross_m,sigma_phi_deg
  /// for the found frames; each frame not found is listed in place as a comment line
  /// "# not found: frame,t_s,,,,,,0" (CSV readers skip it).
  std::string csv() const;
  std::string brief_report() const;
};

/// @brief Track the javelin in every frame of a video.
/// @throws DataError if the video cannot be opened or has no frames; InvalidInput for bad options
TrackResult track_video(const std::string& video_path, const Calibration& calib,
                        const TrackOptions& options = {});

/// @brief Timebase check: fit y(t) = a + b t - (g/2) t^2 to the first samples of a free flight
/// (least squares, weighted by 1 / sigma_y^2 from the track's sigma_along_m and sigma_cross_m
/// when it has both, else ordinary) and return the fitted g [m/s^2] with its standard error.
/// @param max_time_s use samples with t_s <= t_s[0] + max_time_s
/// @throws DataError with fewer than 5 samples
std::array<double, 2> fit_gravity(const Track& track, double max_time_s = 0.1);

}  // namespace turbojav
