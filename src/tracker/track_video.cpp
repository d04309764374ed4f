// track_video(): the passes in order (each in its own file, see track_passes.hpp), the
// status of the result and its CSV; the timebase check fit_gravity().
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
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>

#include "common/track_sigmas.hpp"
#include "track_passes.hpp"
#include "turbojav/errors.hpp"
#include "turbojav/io.hpp"
#include "turbojav/tracker.hpp"
#include "turbojav/units.hpp"

namespace turbojav {

void TrackOptions::validate() const {
  javelin.validate();
  detail::require(
      std::isfinite(threshold_sigma) && threshold_sigma >= 2.0 && threshold_sigma <= 50.0,
      "TrackOptions::threshold_sigma", threshold_sigma, "2 <= threshold_sigma <= 50");
  detail::require(std::isfinite(end_fraction) && end_fraction > 0.05 && end_fraction < 0.9,
                  "TrackOptions::end_fraction", end_fraction, "0.05 < end_fraction < 0.9");
  detail::require(background_samples >= 5 && background_samples <= 501,
                  "TrackOptions::background_samples", background_samples, "5 ... 501");
  detail::require(background_rounds >= 1 && background_rounds <= 5,
                  "TrackOptions::background_rounds", background_rounds, "1 ... 5");
  detail::require(std::isfinite(max_speed_mps) && max_speed_mps > 0, "TrackOptions::max_speed_mps",
                  max_speed_mps, "> 0");
  detail::require(min_length_fraction > 0 && min_length_fraction < 1,
                  "TrackOptions::min_length_fraction", min_length_fraction, "0 < f < 1");
  detail::require(max_length_fraction > 1 && max_length_fraction < 20,
                  "TrackOptions::max_length_fraction", max_length_fraction, "1 < f < 20");
}

namespace {

using namespace track_detail;

void check_readable(const std::string& video_path) {
  std::ifstream probe(video_path, std::ios::binary);
  if (!probe) throw DataError(video_path, 0, "cannot open the file (missing or unreadable)");
  if (probe.peek() == std::ifstream::traits_type::eof())
    throw DataError(video_path, 0, "the file is empty: no frames");
}

// A javelin that moves less than two of its lengths during the clip covers some pixels in
// more than half the frames: the median background then holds part of it. Returns the lengths
// moved between the first and last found frames (NaN with fewer than two).
double lengths_moved(const TrackResult& res, double L) {
  long first = -1, lastf = -1;
  for (size_t i = 0; i < res.frames.size(); ++i)
    if (res.frames[i].quality > 0) {
      if (first < 0) first = static_cast<long>(i);
      lastf = static_cast<long>(i);
    }
  if (!(first >= 0 && lastf > first)) return kNaN;
  const auto& a = res.frames[static_cast<size_t>(first)];
  const auto& b = res.frames[static_cast<size_t>(lastf)];
  return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) / L;
}

// n_unconfirmed: frames only the guided search found, left out for want of the fit's
// confirmation (drop_unconfirmed()): said, so that a user reads the gap as a decision.
void set_status(TrackResult& res, long n_partial, long n_unconfirmed) {
  const long nframes = static_cast<long>(res.frames.size());
  if (res.n_found == 0) {
    res.status = TrackStatus::kNotFound;
    res.message = "the javelin was not found in any of the " + std::to_string(nframes) + " frames";
  } else if (res.n_found < nframes || n_partial > 0) {
    res.status = TrackStatus::kPartial;
    std::ostringstream os;
    os << "javelin found in " << res.n_found << " of " << nframes << " frames";
    if (n_partial || n_unconfirmed) {
      os << " (";
      if (n_partial) os << n_partial << " with one end outside the image";
      if (n_partial && n_unconfirmed) os << "; ";
      if (n_unconfirmed)
        os << n_unconfirmed << " seen only by the second search and left out, not confirmed by "
           << "the silhouette fit";
      os << ")";
    }
    res.message = os.str();
  } else {
    res.status = TrackStatus::kOk;
    res.message = "javelin found in all " + std::to_string(nframes) + " frames";
  }
}

}  // namespace

TrackResult track_video(const std::string& video_path, const Calibration& cal,
                        const TrackOptions& o) {
  o.validate();
  if (!(cal.fps > 0))
    throw InvalidInput("Calibration::fps = " + std::to_string(cal.fps) + ", need > 0");
  TrackResult res;
  const double L = o.javelin.length_m;
  const bool debug = std::getenv("TURBOJAV_TRACK_DEBUG") != nullptr;
  check_readable(video_path);
  // Pass 1: count frames and keep evenly spread samples for the background.
  BackgroundSamples bs = read_background_samples(video_path, cal, o, res);
  const long nframes = bs.nframes;
  const cv::Mat bg0 = median_background(bs.samples);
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
  for (int round = 0; round < o.background_rounds; ++round) {
    const std::vector<cv::Rect> roi =
        round > 0 ? search_regions(fr, pick, fsize, L) : std::vector<cv::Rect>{};
    fr = detect_all(video_path, nframes, bg, roi, dstats, cal, o, &res.noise_sigma);
    drop_static_candidates(fr, cal, L);
    pick = link(fr, cal, o);
    if (debug) debug_candidates(round, fr, pick);
    if (round + 1 == o.background_rounds || bs.samples.size() < 3) break;
    const int n_unknown = refine_background(bs, fr, pick, L, bg0, bg);
    if (n_unknown < 0) break;
    if (n_unknown > 0 && round == 0)
      res.warnings.push_back(
          "the javelin covers " + std::to_string(n_unknown) +
          " pixels in every background sample: background filled in from around them");
  }
  bs.samples.clear();
  // Frames the chain skipped where it predicts the javelin: searched again there.
  const long n_filled = fill_gaps(video_path, bg, dstats, cal, o, fr, pick);
  if (debug) std::fprintf(stderr, "fill_gaps: %ld frames\n", n_filled);

  // Measurement of the picked candidates, tip vs tail, placement by geometry.
  std::vector<Raw> raw = measure_picked(fr, pick, cal, L, res.width_px, res.height_px);
  // Blur estimate: median excess length of complete silhouettes (used for cut ones).
  const double blur_m = median_excess_length(raw, L);
  const std::vector<Vec2> dir = orient(raw, L);
  // Both ends jointly: the blurred outline fitted to each frame's profile, the length a prior.
  if (o.silhouette_fit) refit_ends(raw, cal, o.javelin);
  if (debug) debug_measurements(raw, blur_m);
  const long n_unconfirmed = drop_unconfirmed(raw);
  if (debug) std::fprintf(stderr, "guided picks not confirmed by the fit: %ld\n", n_unconfirmed);
  // The known length: how the clip's median excess over it is shared between the two ends.
  const EndExtensions ext = end_extensions(raw, L);
  if (debug) debug_extensions(ext);
  const long n_partial = place_frames(raw, dir, ext, cal, o, res);
  const EndsSummary ends =
      combine_ends(res, complete_ends(raw, dir), L, ext, o.javelin.com_from_tip_m, cal);
  if (debug) debug_ends(ends);
  std::vector<std::string> run_notes;
  const RunCheck runs = flag_runs(res, debug ? &run_notes : nullptr);
  for (const auto& line : run_notes) std::fprintf(stderr, "%s\n", line.c_str());
  std::vector<SystematicPx> sys(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) sys[i] = raw[i].m.sys;
  assign_sigmas(res, cal, L, ext.tip_m + ext.tail_m, runs, sys);
  const double moved = lengths_moved(res, L);
  if (moved < 2.0) {
    std::ostringstream os;
    os.precision(2);
    os << "the javelin moves only " << moved << " of its lengths during the clip (need 2 for a"
       << " clean background from the clip itself): expect worse accuracy";
    res.warnings.push_back(os.str());
  }
  set_status(res, n_partial, n_unconfirmed);

  // Pass 3 (optional): the checking video.
  write_overlay(video_path, res, raw, o);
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
    t.sigma_along_m.push_back(f.sigma_along_m);
    t.sigma_cross_m.push_back(f.sigma_cross_m);
    t.sigma_phi_rad.push_back(f.sigma_phi_rad);
    prev = phi;
    first = false;
  }
  if (t.size() == 0)
    throw DataError(source, 0,
                    complete_only ? "no frame with the whole javelin in view"
                                  : "no frame with the javelin found");
  return t;
}

std::string TrackResult::csv() const {
  std::ostringstream os;
  os << "frame,t_s,x_m,y_m,phi_deg,u_px,v_px,quality,sigma_along_m,sigma_cross_m,sigma_phi_deg\n";
  for (const auto& f : frames) {
    if (f.quality > 0)
      os << f.frame << "," << format_double(f.t_s) << "," << format_double(f.x_m) << ","
         << format_double(f.y_m) << "," << format_double(rad_to_deg(f.phi_rad)) << ","
         << format_double(f.u_px) << "," << format_double(f.v_px) << "," << format_double(f.quality)
         << "," << format_double(f.sigma_along_m) << "," << format_double(f.sigma_cross_m) << ","
         << format_double(rad_to_deg(f.sigma_phi_rad)) << "\n";
    else  // not found: listed as a comment line that CSV readers skip; never interpolated
      os << "# not found: " << f.frame << "," << format_double(f.t_s) << ",,,,,,0\n";
  }
  return os.str();
}

std::string TrackResult::brief_report() const {
  std::ostringstream os;
  os << message << "; " << width_px << " x " << height_px << " px, noise sigma " << noise_sigma
     << " (colour distance)";
  for (const auto& w : warnings) os << "\nwarning: " << w;
  return os.str();
}

std::array<double, 2> fit_gravity(const Track& tr, double max_time_s) {
  // Weights: the inverse variance of y from the track's sigmas where it has them (a frame the
  // tracker knows to be off by its whole tail, sigma ~0.2 m, no longer pulls the parabola: alt
  // release evening seed 97 read +23 m/s^2 unweighted), else equal.
  const bool weighted = !tr.sigma_along_m.empty() && !tr.sigma_cross_m.empty();
  std::vector<double> t, y, w;
  for (size_t i = 0; i < tr.size(); ++i)
    if (tr.t_s[i] <= tr.t_s[0] + max_time_s) {
      t.push_back(tr.t_s[i]);
      y.push_back(tr.y_m[i]);
      const double sy = weighted ? detail::sigma_y_m(tr, i) : 1.0;
      w.push_back(1.0 / (sy * sy));
    }
  if (t.size() < 5)
    throw DataError(
        tr.source, 0,
        "fit_gravity: " + std::to_string(t.size()) + " samples within max_time_s, need at least 5");
  // Weighted least squares y = a + b tau + c tau^2 with tau = t - mean(t) (conditioning);
  // g = -2c; its standard error from the weighted residuals (the sigmas' scale not trusted).
  const double tm = std::accumulate(t.begin(), t.end(), 0.0) / static_cast<double>(t.size());
  double S[5] = {0, 0, 0, 0, 0}, R[3] = {0, 0, 0};
  for (size_t i = 0; i < t.size(); ++i) {
    const double u = t[i] - tm;
    double p = w[i];
    for (double& s : S) {
      s += p;
      p *= u;
    }
    R[0] += w[i] * y[i];
    R[1] += w[i] * y[i] * u;
    R[2] += w[i] * y[i] * u * u;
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
    ss += w[i] * e * e;
  }
  const double s2 = ss / static_cast<double>(t.size() - 3);
  // Variance of c: s2 * (A^-1)_22 = s2 * cofactor_22 / det.
  const double cof22 = S[0] * S[2] - S[1] * S[1];
  const double var_c = s2 * cof22 / dA;
  return {-2.0 * coef[2], 2.0 * std::sqrt(std::max(0.0, var_c))};
}

}  // namespace turbojav
