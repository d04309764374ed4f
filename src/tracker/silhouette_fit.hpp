#pragma once
// The joint silhouette fit of one frame's along-axis profile (no OpenCV types: the tests call it
// on synthetic profiles). Private to src/tracker/.
//
// The profile P(s) is the difference image summed across a strip along the javelin's axis,
// sampled every `step_px` along it (s in pixels). Its model is the known outline's width w(a)
// (javelin_outline.hpp; a = distance from the tip, a = (s_tip - s) * sigma / k, k = l_px / l the
// image scale along the axis, sigma = +1 when the tip is at the high-s end) convolved with the
// motion blur, a box of length b_px along the axis, and a fixed point spread, a box of psf_px:
//   m(s) = C + A_tip B_tip(s) + (A_body + A_trend (a(s) / l - 1/2)) B_body(s),
//   B_part = w_part (*) box(b) (*) box(psf)   (closed form: second differences of the width's
//                                               second antiderivative, exact for the outline)
// with the tip (ogive) and the body (tube and fins) each of its own contrast, a linear contrast
// trend along the body (a background that changes along the javelin) and an offset C. The
// parameters s_tip, l_px, b_px are fitted by Levenberg-Marquardt (the four contrasts by linear
// least squares inside every evaluation: variable projection) with the length as a prior,
// (l_px - l_prior_px) / sigma_l_px, optionally the blur as one, and robust weights (Tukey's biweight on the residuals, two
// rounds after the plain fit). The uncertainty is the fit's curvature: cov = (J^T J)^-1 of the
// normalised residuals (sample noise from the residuals themselves, inflated by `kappa` for the
// correlation of half-pixel samples).
#include <vector>

#include "javelin_outline.hpp"

namespace turbojav::track_detail {

struct SilhouetteFitInput {
  std::vector<double> profile;  ///< P(s_i), s_i = s0_px + step_px * i
  std::vector<char> valid;      ///< sample i usable (its axis point inside the image)
  double s0_px = 0, step_px = 0.5;
  bool tip_at_high_s = true;    ///< the tip is the +s end
  double s_tip0_px = 0;         ///< starting tip position
  double blur0_px = 1;          ///< starting blur length
  double length_prior_px = 0;   ///< the known length at this frame's image scale
  double sigma_length_px = 1;   ///< the prior's 1-sigma
  double psf_px = 1.5;          ///< fixed point spread (pixel footprint, interpolation, codec)
  double window_margin_px = 0;  ///< samples used: the javelin's extent at the start +- this
  /// Optional prior on the blur length, (b_px - blur_prior_px) / sigma_blur_px (the clip's
  /// exposure times this frame's motion along the axis); sigma_blur_px <= 0: the blur is free.
  double blur_prior_px = 0, sigma_blur_px = 0;
  int robust_rounds = 2;  ///< reweighting rounds after the plain fit
  /// The fins' flare has a contrast of its own (true) or the tube's (false: where an end is cut
  /// by the border the flare is not all in view and its contrast not determined).
  bool free_fin_contrast = true;
};

struct SilhouetteFitResult {
  bool ok = false;
  double s_tip_px = 0, length_px = 0, blur_px = 0;
  double amp_tip = 0, amp_body = 0, amp_trend = 0, amp_fin = 0, offset = 0;
  double sd_tip_px = 0, sd_length_px = 0, sd_blur_px = 0;
  double sd_com_px = 0;  ///< sd of the centre of mass along the axis (from the covariance)
  double rms = 0;        ///< rms residual of the weighted samples
  double misfit = 0;     ///< rms residual of all valid samples / the model's peak above its offset
  int iterations = 0;
  long n_samples = 0;
};

/// Fit the blurred outline to one profile. @param com_from_tip_m places the centre of mass for
/// sd_com_px. ok = false when the fit cannot be made (too few samples, singular, non-finite,
/// non-positive body contrast, or the result outside the plausible range: length within 30 % of
/// the prior, blur below 80 % of the length).
SilhouetteFitResult fit_silhouette(const SilhouetteFitInput& in, const JavelinOutline& outline,
                                   double com_from_tip_m);

/// The model profile m(s_i) of the fitted (or any) parameters, for tests and the debug printer.
std::vector<double> silhouette_model(const SilhouetteFitInput& in, const JavelinOutline& outline,
                                     const SilhouetteFitResult& p);

}  // namespace turbojav::track_detail
