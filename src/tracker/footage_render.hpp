#pragma once
// Footage renderer (internal to turbojav_track; used by jav_render and the tracker tests): draws
// the turbo-jav's side-view silhouette along a trajectory through a plane homography camera with
// anti-aliasing (4x4 supersampling), motion blur over the exposure, sensor noise, JPEG
// compression, textured background, marker poles and moving distractors; writes the video, its
// calibration JSON and the per-frame truth CSV (format of data/footage/*.truth.csv).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "turbojav/javelin.hpp"
#include "turbojav/tracker.hpp"

namespace turbojav::render {

/// Pose of the javelin at time t_s: centre of mass and attitude.
struct Pose {
  double x_m = 0, y_m = 0, phi_rad = 0;
};
using PoseAt = std::function<Pose(double t_s)>;

/// A pinhole camera looking roughly square at the throwing plane from `distance_m`.
struct Camera {
  std::string name = "release";
  int width_px = 640, height_px = 512;
  double fps = 500, t0_s = 0.001;
  double centre_x_m = 0.9, centre_y_m = 2.4;  ///< world point seen at the image centre (no tilt)
  double px_per_m = 215;                      ///< scale at the image centre
  double distance_m = 12;                     ///< camera to plane (sets the perspective)
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
  /// Time of frame n at mid-exposure [s].
  double frame_time(long n) const { return t0_s + static_cast<double>(n) / fps; }
  /// Homography world -> pixel of this camera.
  Homography homography() const;
};

/// The look of the footage.
struct Look {
  std::string name = "clean";
  double sky_top[3] = {215, 180, 150}, sky_bottom[3] = {235, 215, 195};  ///< BGR
  double ground[3] = {60, 130, 70};                       ///< BGR below y = 0 (world)
  double body[3] = {45, 30, 30}, tip[3] = {40, 40, 210};  ///< BGR of body/fins and tip
  double cloud_amp = 6;        ///< smooth sky texture amplitude [grey levels]
  double clutter_amp = 0;      ///< fine texture (foliage) amplitude, lower half [grey levels]
  double noise_sigma = 2;      ///< sensor noise per channel [grey levels]
  int jpeg_quality = 90;       ///< 0 = no JPEG round trip
  double exposure_s = 0.0005;  ///< motion blur: the shutter is open this long around t
  double exposure_frames = 0;  ///< > 0: the exposure is this fraction of the frame period instead
  int distractors = 0;         ///< birds and leaves moving across the view
  bool poles = true;           ///< draw the marker poles and targets
  double fin_span_m = 0.13;    ///< fin tip to fin tip at the trailing edge (side view)
  /// Tree line: foliage below an irregular top edge at this fraction of the image height from
  /// the top (0 = none), crossing the javelin's path; its BGR colour and texture amplitude.
  double treeline_v = 0;
  double treeline[3] = {45, 85, 55};
  double treeline_amp = 30;
  /// Sun glare: a bright halo (peak added level, radius as a fraction of the image width) at
  /// (glare_u, glare_v) (fractions of width and height); the sensor clips at 255.
  double glare_amp = 0, glare_radius = 0.25, glare_u = 0.55, glare_v = 0.3;
  bool bayer = false;  ///< Bayer (BGGR) sensor: noise per photosite, bilinear demosaicing
  /// Barrel distortion: the radial shrink at the half-width of the image (0.03 = 3 %):
  /// k1 = -barrel / r_edge^2 plus a little tangential p1, p2 (see lens_for()); written to the
  /// calibration JSON as camera_matrix and dist_coeffs.
  double barrel = 0;
  /// Named looks (clean, textured, lowcontrast, distractors, harsh, dusk, bayer, treeline, bright,
  /// glare, barrel), combined with '+': "dusk+bayer" is dusk with a Bayer sensor (later names
  /// set only what they change). @throws InvalidInput
  static Look named(const std::string& name);
};

struct RenderOptions {
  JavelinModel javelin;
  long n_frames = 60;
  uint64_t seed = 1;
  double container_fps = 0;  ///< playback rate stored in the file; 0 = camera fps
  bool with_javelin = true;  ///< false: background and distractors only (bad-input tests)
};

/// Camera presets "release" (640 x 512, 500 fps) and "field" (1920 x 1080, 60 fps), scaled
/// in resolution by `scale`. @throws InvalidInput for other names
Camera preset_camera(const std::string& name, double scale = 1.0);

/// The lens of a camera with a barrel look (disabled when look.barrel == 0): camera_matrix from
/// the camera's focal length and image centre, k1 from the shrink at the half-width.
LensDistortion lens_for(const Camera& cam, const Look& look);

/// Render and write video_path (mp4v), calib_path (JSON; with camera_matrix and dist_coeffs for
/// a barrel look) and truth_path (CSV; pixels as recorded, i.e. distorted).
/// @throws DataError if a file cannot be written
void render_footage(const Camera& cam, const Look& look, const PoseAt& pose,
                    const RenderOptions& options, const std::string& video_path,
                    const std::string& calib_path, const std::string& truth_path);

/// A pose function from a simulated flight (linear interpolation of a 5 kHz sampling).
PoseAt pose_from_simulation(double V0_mps, double theta0_deg, double alpha0_deg,
                            double phidot0_rad_s, double y0_m);
/// A pose function from a track CSV (t_s, x_m, y_m, phi_deg), linearly interpolated.
PoseAt pose_from_track(const Track& track);

}  // namespace turbojav::render
