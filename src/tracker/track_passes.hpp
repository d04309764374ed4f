#pragma once
// The passes of track_video() (private to src/tracker/; OpenCV types allowed here, never in a
// public header). One file per pass, in the order track_video() runs them:
//   background.cpp   pass 1: decode, keep evenly spread samples, per-pixel median background;
//                    later rounds leave out the javelin found in each sample (inpainting where
//                    it covers a pixel in every sample)
//   detection.cpp    pass 2: colour distance, hysteresis threshold, candidates; static ones
//                    dropped; frames the chain skipped searched again where it predicts them
//   linking.cpp      one chain of candidates across frames, whose motion a thrown body can
//                    have (it falls with gravity), joined by the segments on its trajectory
//   measurement.cpp  the picked candidate's axis and two ends on a strip along it (sub-pixel)
//   orientation.cpp  tip vs tail: a continuous direction, one sign per run of frames
//   placement.cpp    the centre of mass by geometry from the ends, the two ends' estimates
//                    combined by their scatter, inconsistent frames flagged, 1-sigma per frame
//   overlay.cpp      pass 3 (optional): the checking video
// No pass formats text or writes files except overlay.cpp (its purpose) and the debug printer.
#include <opencv2/core.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "run_check.hpp"
#include "turbojav/tracker.hpp"

namespace turbojav::track_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Vec2 {
  double x = 0, y = 0;
};
inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double norm(Vec2 a) { return std::hypot(a.x, a.y); }

/// Pixel -> world and back through the calibration (lens distortion, then the homography).
Vec2 to_world(const Calibration& cal, Vec2 p);
Vec2 to_pixel(const Calibration& cal, Vec2 w);

/// The upper of the two middle values for an even count (not stats.hpp's mean of the two:
/// the tracker's thresholds were measured with this one); NaN for an empty set.
double upper_median(std::vector<double> v);

// ---- background.cpp -------------------------------------------------------------------------

/// Robust location and scale (median, 1.4826 MAD floored at 1) of a float image.
std::pair<double, double> robust_stats(const cv::Mat& S);
/// Per-pixel, per-channel median of the samples (see background.cpp for masks, prev, unknown).
cv::Mat median_background(const std::vector<cv::Mat>& samples,
                          const std::vector<cv::Mat>& masks = {}, const cv::Mat& prev = cv::Mat(),
                          cv::Mat* unknown = nullptr);
/// Colour distance |frame - bg| in `roi`, into `out` (CV_32F, roi size, buffer reused).
void colour_distance(const cv::Mat& frame, const cv::Mat& bg, cv::Rect roi, cv::Mat& out);
/// |Y(frame) - Y(bg)| (Rec. 601 luma) in `rect`.
cv::Mat luma_distance(const cv::Mat& frame, const cv::Mat& bg, cv::Rect rect);
cv::Mat to_bgr(const cv::Mat& f);

/// Pass 1 over the video: frame count, size, evenly spread background samples.
struct BackgroundSamples {
  std::vector<cv::Mat> samples;
  std::vector<long> sample_frame;  ///< frame index of each sample
  long nframes = 0;
};
/// @throws DataError (cannot open, no frames, changing or wrong size); fills res's size, rate
/// and warnings
BackgroundSamples read_background_samples(const std::string& video_path, const Calibration& cal,
                                          const TrackOptions& o, TrackResult& res);

// ---- detection.cpp ---------------------------------------------------------------------------

/// A candidate silhouette in one frame, with the crop of the difference image around it.
struct Candidate {
  Vec2 c_px;                    // weighted centroid
  Vec2 d_px;                    // unit principal direction (sign arbitrary)
  double s_min = 0, s_max = 0;  // extent along d from c [px]
  Vec2 c_w;                     // centroid in the world
  double length_m = 0, elongation = 0, mass = 0, score = 0;
  cv::Mat crop;      // D (float) around the candidate
  cv::Mat crop_y;    // |luma difference| (float) over the same pixels (see luma_distance)
  cv::Point origin;  // crop offset in the frame
  bool assembled = false;  // several regions taken together (fill_gaps()' union candidate)
  // Found by fill_gaps() only: kept where the silhouette fit confirms it (drop_unconfirmed()).
  bool guided = false;
  /// The javelin's length in pixels at this candidate (its extent scaled by the world length).
  double length_px(double L) const { return (s_max - s_min) * L / std::max(length_m, 1e-9); }
};

struct FrameData {
  std::vector<Candidate> cands;
  double level = 0, sigma = 1;  // robust stats of D
};

/// Robust statistics of a frame's difference image (kept for a later search in a region).
struct DiffStats {
  double s_med = 0, s_sig = 1;  // of the smoothed difference S
  double d_med = 0, d_sig = 1;  // of D itself
};

/// Pass 2 over the video with background `bg`: candidates in every frame, or in `roi[k]` of
/// frame k (whole frames when roi is empty). Returns the candidates; sets the noise level.
std::vector<FrameData> detect_all(const std::string& video_path, long nframes, const cv::Mat& bg,
                                  const std::vector<cv::Rect>& roi, std::vector<DiffStats>& dstats,
                                  const Calibration& cal, const TrackOptions& o,
                                  double* noise_sigma);
/// Birds and leaves have axis ratios <= 3; the javelin's region >= 3.5 at >= 30 px, except
/// where block noise or broad fins widen it (RegionScan::consider).
constexpr double kMinElongation = 3.2;
/// Where the chain predicts the javelin (within a quarter length), a region of its length needs
/// only this axis ratio: alt_render's javelin at 33 px with its fins seen broadside, joined to
/// the H.264 block noise around it, measures 2.0-3.1 (bluesky seed 61: 24 of 123 frames).
constexpr double kGuidedMinElongation = 2.0;
/// Frames without a pick where the chain predicts the javelin (a polynomial in time through
/// the picks within 8 frames, on both sides or <= 3 frames past them; the axis from a line in
/// time through theirs): searched again in the band the predicted javelin can cover (+-0.9 of
/// its length along, +-(0.2 l + 4 px) across, nothing beside it can join its region), with the
/// frame's thresholds and kGuidedMinElongation; where no region qualifies, the regions within
/// the nearest pick's extent taken together (a tip and fins whose tube has the sky's colour).
/// The candidate nearest the prediction, within 0.25 L, becomes the pick. Up to 4 passes over
/// the video (a filled frame predicts the next). Returns the number of frames filled.
long fill_gaps(const std::string& video_path, const cv::Mat& bg, std::vector<DiffStats>& dstats,
               const Calibration& cal, const TrackOptions& o, std::vector<FrameData>& fr,
               std::vector<int>& pick);
/// Candidates linked per frame at most (detect() keeps twice as many for the next step).
constexpr size_t kMaxLinked = 30;
/// Drop the candidates that stay in place (another candidate within 0.15 L in the world
/// 0.045 s before and after), then keep the kMaxLinked best of each frame. Returns the number
/// dropped.
long drop_static_candidates(std::vector<FrameData>& fr, const Calibration& cal, double L);
/// The search regions of the next round: each picked candidate's crop widened (whole frame
/// where nothing was picked).
std::vector<cv::Rect> search_regions(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                                     cv::Size frame_size, double L);
/// Developer aid (TURBOJAV_TRACK_DEBUG): the candidates of every frame on stderr.
void debug_candidates(int round, const std::vector<FrameData>& fr, const std::vector<int>& pick);
/// The background again, leaving out in each sample the javelin picked there; pixels it covers
/// in every sample are inpainted from around them. Returns the number of those pixels, or -1
/// when no sample had a pick (bg unchanged).
int refine_background(const BackgroundSamples& bs, const std::vector<FrameData>& fr,
                      const std::vector<int>& pick, double L, const cv::Mat& bg0, cv::Mat& bg);

// ---- linking.cpp -----------------------------------------------------------------------------

/// The vertical acceleration of a chain's world centroids (robust quadratic in time); known
/// only with >= kMinMotionFrames picks over >= kMinMotionSpan_s and an sd <= g / 3.
struct ChainMotion {
  bool known = false;
  long n = 0;                 ///< frames picked
  double accel_y_mps2 = kNaN;  ///< fitted vertical acceleration (world y up)
  double sd_mps2 = kNaN;       ///< its sd from the fit's robust residual scale
  double speed_mps = kNaN;     ///< speed at the chain's mid time
};
constexpr long kMinMotionFrames = 8;
constexpr double kMinMotionSpan_s = 0.1;
/// A thrown javelin's aerodynamic force over its weight at the speeds of a throw (<= 30 m/s:
/// 0.5 rho V^2 S (|Cl| + Cd) / m ~ 2 m/s^2 for the turbo-jav, 1.09e-3 m^2, 0.307 kg, Cl + Cd
/// ~ 1.5): the vertical acceleration of its centroid is -g within this (plus 3 sd of the fit).
constexpr double kMaxAeroAccel_mps2 = 3.0;
/// A javelin in flight moves at >= ~5 m/s (drop_static_candidates() assumes it too); a chain
/// slower than this is a person walking, a bird sitting, foliage.
constexpr double kMinFlightSpeed_mps = 4.0;
ChainMotion chain_motion(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                         double fps, double L);
/// True when the chain's centroids fall with gravity at a flight's speed (or its motion is too
/// short to judge).
bool motion_plausible(const ChainMotion& m);
/// One candidate (or none, -1) per frame: the best-scoring chain linked across frames among
/// those whose motion is plausible (the best of all if none is), joined by the chains of the
/// frames it leaves free that lie on its trajectory (a javelin lost for a while mid-flight).
std::vector<int> link(const std::vector<FrameData>& fr, const Calibration& cal,
                      const TrackOptions& o);

// ---- measurement.cpp -------------------------------------------------------------------------

/// A frame's measured systematic parts of its sigmas [px] (NaN: not measured): along the axis,
/// across it, and over the length (attitude). See assign_sigmas() in placement.cpp.
struct SystematicPx {
  double along_px = kNaN, cross_px = kNaN, phi_px = kNaN;
};

/// Result of the sub-pixel measurement of one candidate.
struct Measure {
  bool ok = false;
  Vec2 end_a, end_b;                  // ends along +d (b) and -d (a), pixels
  bool cut_a = false, cut_b = false;  // end outside the image / crop
  double level_a = 0, level_b = 0;    // the ends' own profile levels
  double snr = 0;
  Vec2 d_px;
  double flank_a_px = 0, flank_b_px = 0;  // width of each end's flank (blur, taper) [px]
  // The along-axis profile the ends were measured on (for the silhouette fit): sample i at
  // prof_origin + (prof_s0 + 0.5 i) d_px in the frame's pixels.
  std::vector<double> profile;
  std::vector<char> prof_valid;
  double prof_s0 = 0;
  Vec2 prof_origin;
  // The silhouette fit (refit_ends): whether it placed the ends, its blur length and the sd of
  // the centre of mass along the axis from its curvature [px].
  bool fitted = false;
  double fit_blur_px = kNaN, fit_sd_com_px = kNaN, fit_length_px = kNaN, fit_misfit = kNaN;
  SystematicPx sys;  // across and attitude from measure(), along from refit_ends()
};

/// The measured silhouette of one frame: pixels and world ends.
struct Raw {
  bool ok = false;
  bool guided = false;  // Candidate::guided
  Measure m;
  Vec2 wa, wb;  // ends in the world
  void swap_ends() {
    std::swap(wa, wb);
    std::swap(m.end_a, m.end_b);
    std::swap(m.cut_a, m.cut_b);
    std::swap(m.level_a, m.level_b);
    std::swap(m.flank_a_px, m.flank_b_px);
  }
};

/// Measure the picked candidate of every frame.
std::vector<Raw> measure_picked(const std::vector<FrameData>& fr, const std::vector<int>& pick,
                                const Calibration& cal, double L, int width_px, int height_px);
/// The joint silhouette fit (silhouette_fit.hpp) of every measured frame, after orient() (b =
/// tip): the ends, not cut by the border, are replaced by those of the blurred outline fitted
/// to the frame's profile with the known length as a prior (then mapped to the world again).
/// A frame whose fit fails keeps its flank ends. Returns the number of frames fitted.
long refit_ends(std::vector<Raw>& raw, const Calibration& cal, const JavelinModel& jm);
/// A candidate only the guided search found (fill_gaps(): in the predicted band, an axis ratio
/// down to 2, or several regions taken together) is a hypothesis: its frame is kept where the
/// silhouette fit confirmed it (the outline describes its profile, refit_ends()), else dropped
/// as not found. Returns the number dropped.
long drop_unconfirmed(std::vector<Raw>& raw);
/// How far each end, as measured, lies beyond the true end along the axis [m] (call after
/// orient(): b = tip). The known length: the complete silhouettes' median excess over L (blur,
/// and an end found short, e.g. a tapered tip of low contrast, makes it negative) is shared
/// between the ends in proportion to the widths of the flanks they were located on (an end on a
/// wide flank, the ogive's taper, is the uncertain one; the fins' sharp trailing edge is not).
/// Fewer than 8 complete silhouettes: half of the excess, floored at 0, to each.
struct EndExtensions {
  double tip_m = 0, tail_m = 0;                ///< extension of the tip and tail ends
  double excess_m = 0;                         ///< median measured length - L
  double flank_tip_px = 0, flank_tail_px = 0;  ///< median flank widths
  double tip_share = 0.5;                      ///< the tip's share of the excess
};
EndExtensions end_extensions(const std::vector<Raw>& raw, double L);
/// Median excess length (blur) of the complete silhouettes, >= 0.
double median_excess_length(const std::vector<Raw>& raw, double L);
/// Developer aid (TURBOJAV_TRACK_DEBUG): the ends' extensions on stderr.
void debug_extensions(const EndExtensions& x);
/// Developer aid (TURBOJAV_TRACK_DEBUG): the measurement of every frame on stderr.
void debug_measurements(const std::vector<Raw>& raw, double blur_m);

// ---- orientation.cpp -------------------------------------------------------------------------

/// Tip vs tail: after this, b is the tip end of every ok frame; returns the world unit axis
/// (tail to tip) per frame.
std::vector<Vec2> orient(std::vector<Raw>& raw, double L);

// ---- placement.cpp ---------------------------------------------------------------------------

/// The two ends of a complete silhouette in the world (b = tip end), for the consistency check.
struct Ends {
  bool complete = false;
  Vec2 tail, tip, e;
};

/// Least-squares quadratic in time through val[j] (j != i, |j - i| <= half_window, use[j]),
/// evaluated at frame i. False when it cannot (fewer than 5 samples, one-sided if two_sided).
bool predict_quadratic(const std::vector<TrackedFrame>& frames, const std::vector<Vec2>& val,
                       const std::vector<char>& use, long i, long half_window, Vec2& out,
                       bool two_sided = true);

/// What combine_ends found (for the 1-sigma per frame and the debug printer).
struct EndsSummary {
  bool combined = false;                   ///< false: too few complete frames, the midpoint is kept
  double s_tip_m = kNaN, s_tail_m = kNaN;  ///< robust along-axis scatter of each end's estimate
  double w_tip = 0.5;                      ///< weight of the tip's estimate
  double s_combined_m = kNaN;              ///< along-axis sd of the combined estimate
  double s_phi_rad = kNaN;                 ///< robust scatter of the attitude about its neighbours
  std::vector<std::string> notes;          ///< one line per flagged frame (debug)
};

/// Place tip and centre of mass of every frame from its ends (b = tip end); returns the number
/// of partial frames. Sets quality, partial, length_m, positions; n_found.
long place_frames(const std::vector<Raw>& raw, const std::vector<Vec2>& dir,
                  const EndExtensions& ext, const Calibration& cal, const TrackOptions& o,
                  TrackResult& res);
/// Combine the ends by their scatter and flag the inconsistent frames (see placement.cpp).
EndsSummary combine_ends(TrackResult& res, const std::vector<Ends>& ends, double L,
                         const EndExtensions& ext, double com_from_tip_m, const Calibration& cal);
/// The 1-sigma uncertainty of every found frame (see placement.cpp); sys[k] the frame's
/// measured systematic parts (empty, or NaN: the floors).
void assign_sigmas(TrackResult& res, const Calibration& cal, double L, double ext_m,
                   const RunCheck& runs, const std::vector<SystematicPx>& sys = {});
/// The complete silhouettes' ends (b = tip end) for combine_ends.
std::vector<Ends> complete_ends(const std::vector<Raw>& raw, const std::vector<Vec2>& dir);
/// Developer aid (TURBOJAV_TRACK_DEBUG): the ends' scatter and the flagged frames on stderr.
void debug_ends(const EndsSummary& s);

// ---- overlay.cpp -----------------------------------------------------------------------------

/// Pass 3: the checking video (axis, centre of mass, tip drawn on every frame).
/// @throws DataError if it cannot be written
void write_overlay(const std::string& video_path, const TrackResult& res,
                   const std::vector<Raw>& raw, const TrackOptions& o);

}  // namespace turbojav::track_detail
